"""``python -m ctr_policy.bags info|echo PATH``: what ``ros2 bag info`` / ``ros2 bag echo`` print, without rosbag2.

Hand-written (argparse and text): the readers are :mod:`ctr_policy.bags.reader`. The ``mcap``
CLI is a Go program, not part of the Python packages, and knows nothing of ROS types.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from ctr_policy.bags.errors import BagError
from ctr_policy.bags.reader import bag_summary, read_messages


def format_summary(summary: dict) -> str:
    """``ros2 bag info``-like text of :func:`bag_summary`."""
    lines = [
        f"Files:             {', '.join(Path(f).name for f in summary['files'])}",
        f"Bag size:          {summary['size_bytes'] / 1024:.1f} KiB",
        f"Storage id:        mcap (profile {summary['profile'] or '?'})",
        f"Duration:          {summary['duration_s']:.3f} s",
        f"Start:             {summary['start_s']:.6f}",
        f"End:               {summary['end_s']:.6f}",
        f"Messages:          {summary['message_count']}",
        f"rosbag2 metadata:  {'yes' if summary['rosbag2_metadata'] is not None else 'no'}"
        + ("" if summary["summary_present"] else "  (summary missing: file not closed; counted by scanning)"),
        "Topic information:",
    ]
    for t in summary["topics"]:
        lines.append(f"  Topic: {t['topic']} | Type: {t['type']} | Count: {t['count']} | "
                     f"Serialization Format: {t['message_encoding']} | Schema: {t['schema_encoding']}")
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m ctr_policy.bags", description="Inspect MCAP bags (ros2 bag info equivalent).")
    sub = parser.add_subparsers(dest="command", required=True)
    info = sub.add_parser("info", help="topics, types, counts, start/end time and duration of a bag file or folder")
    info.add_argument("path")
    info.add_argument("--json", action="store_true", help="print the summary as JSON")
    echo = sub.add_parser("echo", help="print the decoded messages of a bag")
    echo.add_argument("path")
    echo.add_argument("--topic", action="append", help="only this topic (repeatable)")
    echo.add_argument("--limit", type=int, default=20, help="at most this many messages (0 = all)")
    args = parser.parse_args(argv)
    try:
        if args.command == "info":
            summary = bag_summary(args.path)
            print(json.dumps(summary, indent=2, default=str) if args.json else format_summary(summary))
        else:
            for i, (topic, stamp_ns, msg) in enumerate(read_messages(args.path, args.topic)):
                if args.limit and i >= args.limit:
                    break
                print(f"{stamp_ns * 1e-9:.6f} {topic}: {msg}")
    except BagError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 0
