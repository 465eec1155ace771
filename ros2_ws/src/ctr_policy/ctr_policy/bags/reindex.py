"""``ctr bag reindex PATH``: repair a bag whose writer was killed (``ros2 bag reindex`` for MCAP bags).

A writer killed with SIGKILL leaves an ``.mcap`` file without summary section and footer and
its bag folder without ``metadata.yaml``: mcap's default (seeking, log-time ordered) reader then
yields no message at all, ``ros2 bag info`` cannot open the folder. :func:`reindex_bag` streams
every complete record of such a file (:class:`ctr_policy.bags.reader.CompleteRecords`: mcap's
non-seeking ``StreamReader``, chunk CRCs checked, stopping at the first record cut off or damaged:
the chunk that was being written when the process died) straight into ``mcap.writer.Writer``
(same profile, schemas, channels and their metadata, messages with their log and publish times
and sequence numbers, metadata records and attachments) in a temporary file, adds rosbag2's
``rosbag2`` metadata record, then renames it over the original (kept as ``<file>.mcap.orig``
unless ``keep_original=False``). Files that already have a summary are left as they are. Last,
``metadata.yaml`` of the bag folder is rewritten from the files' summaries, as ``ros2 bag
reindex`` does. mcap 1.6.0 (Python) has no recover command of its own (the Go ``mcap recover``
does the same); this loop over its reader into its writer is what remains hand-written.

What is lost: only what the writer had not flushed (see ``flush_interval_s`` of
:class:`ctr_policy.nodes.bag_recorder.BagRecorder`).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

from ctr_policy.bags.errors import BagError
from ctr_policy.bags.metadata import ROSBAG2_METADATA_NAME, metadata_record, rosbag2_metadata, write_metadata_yaml
from ctr_policy.bags.reader import CompleteRecords, bag_summary, check_magic, mcap_files, topic_info


def _has_summary(path: Path) -> bool:
    from mcap.reader import make_reader

    with open(path, "rb") as stream:
        try:
            summary = make_reader(stream).get_summary()
        except Exception:  # noqa: BLE001 - any failure to read a summary means there is none to trust
            return False
    return summary is not None and summary.statistics is not None


def _rewrite(path: Path, out) -> tuple[int, str]:
    """Write every complete record of ``path`` to ``out`` as a complete MCAP file; (messages, why the read stopped)."""
    from mcap.records import Attachment, Channel, Header, Message, Metadata, Schema
    from mcap.well_known import Profile
    from mcap.writer import CompressionType, Writer

    writer = Writer(out, compression=CompressionType.ZSTD)
    started = has_rosbag2 = False
    schemas, schema_ids, channels, channel_ids, counts = {}, {}, {}, {}, {}
    start = end = None
    records = CompleteRecords(path, validate_crcs=True)
    for record in records:
        if not started:  # the Header is the first record of every MCAP file
            header = record if isinstance(record, Header) else None
            writer.start(profile=header.profile if header else Profile.ROS2,
                         library=(header.library if header else "") + " + ctr bag reindex")
            started = True
        if isinstance(record, Schema) and record.id not in schema_ids:
            schemas[record.id] = record
            schema_ids[record.id] = writer.register_schema(record.name, record.encoding, record.data)
        elif isinstance(record, Channel) and record.id not in channel_ids:
            channels[record.id] = record
            channel_ids[record.id] = writer.register_channel(record.topic, record.message_encoding,
                                                             schema_ids.get(record.schema_id, 0), dict(record.metadata))
        elif isinstance(record, Message) and record.channel_id in channel_ids:  # else its channel record was lost
            writer.add_message(channel_ids[record.channel_id], record.log_time, record.data, record.publish_time, record.sequence)
            counts[record.channel_id] = counts.get(record.channel_id, 0) + 1
            start = record.log_time if start is None else min(start, record.log_time)
            end = record.log_time if end is None else max(end, record.log_time)
        elif isinstance(record, Metadata):
            has_rosbag2 |= record.name == ROSBAG2_METADATA_NAME
            writer.add_metadata(record.name, dict(record.metadata))
        elif isinstance(record, Attachment):
            writer.add_attachment(record.create_time, record.log_time, record.name, record.media_type, record.data)
    if not started:
        writer.start(profile=Profile.ROS2, library=" + ctr bag reindex")
    if not has_rosbag2:
        topics = [topic_info(c, schemas.get(c.schema_id), counts.get(cid, 0)) for cid, c in sorted(channels.items())]
        writer.add_metadata(ROSBAG2_METADATA_NAME, metadata_record(rosbag2_metadata(topics, start, end or 0, [path.name])))
    writer.finish()
    return sum(counts.values()), records.stopped


def _recover_file(path: Path, keep_original: bool) -> dict:
    """Rewrite ``path`` from its complete records; returns what was recovered."""
    with open(path, "rb") as stream:
        check_magic(stream, path)
    tmp = path.with_name(path.name + ".reindex.tmp")
    try:
        with open(tmp, "wb") as out:
            messages, stopped = _rewrite(path, out)
            out.flush()
            os.fsync(out.fileno())
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    if keep_original:
        os.replace(path, path.with_name(path.name + ".orig"))
    os.replace(tmp, path)
    return {"file": str(path), "recovered": True, "messages": messages, "stopped_at": stopped}


def reindex_bag(path: str | Path, keep_original: bool = True) -> dict:
    """Make every ``.mcap`` file of a bag folder (or one file) readable by mcap's default reader and
    rewrite the folder's ``metadata.yaml``. Returns a report: per file whether it was recovered and
    how many messages it holds, and the total."""
    path = Path(path)
    files = mcap_files(path)
    report = {"path": str(path), "files": []}
    stats = []  # (start or None, end, count) per file
    for file in files:
        entry = _recover_file(file, keep_original) if not _has_summary(file) else {"file": str(file), "recovered": False}
        summary = bag_summary(file)
        entry["messages"] = count = summary["message_count"]
        report["files"].append(entry)
        stats.append((summary["start_ns"] if count else None, summary["end_ns"], count))
    report["message_count"] = sum(n for _, _, n in stats)
    if path.is_dir():
        total = bag_summary(path)
        start = total["start_ns"] if total["message_count"] else None
        meta = rosbag2_metadata(total["topics"], start, total["end_ns"], [f.name for f in files], file_stats=stats)
        report["metadata_yaml"] = str(write_metadata_yaml(path, meta))
    return report


def main(argv=None) -> int:
    import argparse
    import json

    parser = argparse.ArgumentParser(prog="ctr bag reindex", description=__doc__.splitlines()[0])
    parser.add_argument("path", help="bag folder (rosbag2 layout) or .mcap file")
    parser.add_argument("--discard-original", action="store_true", help="do not keep a rewritten file as <file>.mcap.orig")
    args = parser.parse_args(argv)
    try:
        report = reindex_bag(args.path, keep_original=not args.discard_original)
    except (BagError, OSError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    print(json.dumps(report, indent=2))
    return 0
