"""``ctr bag reindex PATH``: repair a bag whose writer was killed (``ros2 bag reindex`` for MCAP bags).

A writer killed with SIGKILL leaves an ``.mcap`` file without summary section and footer and
its bag folder without ``metadata.yaml``: mcap's default (seeking, log-time ordered) reader then
yields no message at all, ``ros2 bag info`` cannot open the folder. :func:`reindex_bag` reads
every complete record of such a file with mcap's own non-seeking :class:`mcap.stream_reader.
StreamReader` (chunk CRCs checked; the read stops at the first record cut off or damaged: the
chunk that was being written when the process died), writes them again with
:class:`mcap.writer.Writer` (same profile, schemas, channels and their metadata, messages with
their log and publish times and sequence numbers, metadata records and attachments) into a
temporary file, adds rosbag2's ``rosbag2`` metadata record, then renames it over the original
(kept as ``<file>.mcap.orig`` unless ``keep_original=False``). Files that already have a summary
are left as they are. Last, ``metadata.yaml`` of the bag folder is rewritten from the files'
contents, as ``ros2 bag reindex`` does. mcap 1.6.0 (Python) has no recover command of its own
(the Go ``mcap recover`` does the same); this is built from its reader and writer.

What is lost: only what the writer had not flushed (see ``flush_interval_s`` of
:class:`ctr_policy.bag_recorder.BagRecorder`).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import yaml

from ctr_policy.bag_io import ROSBAG2_METADATA_NAME, BagError, mcap_files, rosbag2_metadata

MAGIC = b"\x89MCAP0\r\n"


def _has_summary(path: Path) -> bool:
    from mcap.reader import make_reader

    with open(path, "rb") as stream:
        try:
            summary = make_reader(stream).get_summary()
        except Exception:  # noqa: BLE001 - any failure to read a summary means there is none to trust
            return False
    return summary is not None and summary.statistics is not None


def _recover_file(path: Path, keep_original: bool) -> dict:
    """Rewrite ``path`` from its complete records; returns what was recovered."""
    from mcap.records import Attachment, Channel, Header, Message, Metadata, Schema
    from mcap.stream_reader import StreamReader

    header = None
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    records: list = []  # messages, metadata and attachments in file order
    stopped = ""
    with open(path, "rb") as stream:
        if stream.read(8) != MAGIC:
            raise BagError(f"bag {str(path)!r}: not an MCAP file (bad magic bytes)")
        stream.seek(0)
        try:
            for record in StreamReader(stream, validate_crcs=True).records:
                if isinstance(record, Header):
                    header = record
                elif isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel):
                    channels[record.id] = record
                elif isinstance(record, (Message, Metadata, Attachment)):
                    records.append(record)
        except Exception as exc:  # noqa: BLE001 - the cut-off tail: keep everything complete before it
            stopped = f"{type(exc).__name__}: {str(exc)[:120]}"
    tmp = path.with_name(path.name + ".reindex.tmp")
    try:
        counts, start, end = _rewrite(tmp, header, schemas, channels, records, path.name)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    if keep_original:
        os.replace(path, path.with_name(path.name + ".orig"))
    os.replace(tmp, path)
    return {"file": str(path), "recovered": True, "messages": sum(counts.values()), "stopped_at": stopped}


def _rewrite(tmp: Path, header, schemas: dict, channels: dict, records: list, file_name: str):
    from mcap.records import Message, Metadata
    from mcap.writer import CompressionType, Writer

    counts: dict[str, int] = {}
    start = end = None
    with open(tmp, "wb") as out:
        writer = Writer(out, compression=CompressionType.ZSTD)
        writer.start(profile=header.profile if header else "ros2", library=(header.library if header else "") + " + ctr bag reindex")
        schema_ids = {sid: writer.register_schema(s.name, s.encoding, s.data) for sid, s in sorted(schemas.items())}
        channel_ids = {}
        for cid, c in sorted(channels.items()):
            channel_ids[cid] = writer.register_channel(c.topic, c.message_encoding, schema_ids.get(c.schema_id, 0), dict(c.metadata))
        has_rosbag2 = False
        for record in records:
            if isinstance(record, Message):
                if record.channel_id not in channel_ids:
                    continue  # a message of a channel whose record was lost: cannot be decoded
                writer.add_message(channel_ids[record.channel_id], record.log_time, record.data, record.publish_time, record.sequence)
                topic = channels[record.channel_id].topic
                counts[topic] = counts.get(topic, 0) + 1
                start = record.log_time if start is None else min(start, record.log_time)
                end = record.log_time if end is None else max(end, record.log_time)
            elif isinstance(record, Metadata):
                has_rosbag2 |= record.name == ROSBAG2_METADATA_NAME
                writer.add_metadata(record.name, dict(record.metadata))
            else:
                writer.add_attachment(record.create_time, record.log_time, record.name, record.media_type, record.data)
        topics = _topics(channels, schemas, counts)
        if not has_rosbag2:
            meta = rosbag2_metadata(topics, start, end or 0, [file_name], os.environ.get("ROS_DISTRO") or "jazzy")
            writer.add_metadata(ROSBAG2_METADATA_NAME, {"serialized_metadata": yaml.safe_dump(meta, sort_keys=False),
                                                        "ROS_DISTRO": meta["ros_distro"]})
        writer.finish()
        out.flush()
        os.fsync(out.fileno())
    return counts, start, end


def _topics(channels: dict, schemas: dict, counts: dict[str, int]) -> list[tuple]:
    topics = []
    for c in sorted(channels.values(), key=lambda c: c.id):
        schema = schemas.get(c.schema_id)
        qos_text = c.metadata.get("offered_qos_profiles", "")
        try:
            qos = yaml.safe_load(qos_text) if qos_text else []
        except yaml.YAMLError:
            qos = []
        topics.append((c.topic, schema.name if schema else "", qos if isinstance(qos, list) else [],
                       c.metadata.get("topic_type_hash", ""), counts.get(c.topic, 0)))
    return topics


def _file_contents(path: Path) -> tuple[list[tuple], tuple]:
    """Topics (as :func:`rosbag2_metadata` takes them) and ``(start, end, count)`` of a file with summary."""
    from mcap.reader import make_reader

    with open(path, "rb") as stream:
        summary = make_reader(stream).get_summary()
    stats = summary.statistics
    counts = {c.topic: int(stats.channel_message_counts.get(cid, 0)) for cid, c in summary.channels.items()}
    start = stats.message_start_time if stats.message_count else None
    return _topics(summary.channels, summary.schemas, counts), (start, stats.message_end_time, stats.message_count)


def reindex_bag(path: str | Path, keep_original: bool = True) -> dict:
    """Make every ``.mcap`` file of a bag folder (or one file) readable by mcap's default reader and
    rewrite the folder's ``metadata.yaml``. Returns a report: per file whether it was recovered and
    how many messages it holds, and the total."""
    path = Path(path)
    files = mcap_files(path)
    report = {"path": str(path), "files": []}
    all_topics: dict[str, list] = {}
    stats = []
    for file in files:
        entry = _recover_file(file, keep_original) if not _has_summary(file) else {"file": str(file), "recovered": False}
        topics, file_stats = _file_contents(file)
        entry["messages"] = file_stats[2]
        report["files"].append(entry)
        stats.append(file_stats)
        for name, type_name, qos, digest, count in topics:
            merged = all_topics.setdefault(name, [name, type_name, qos, digest, 0])
            merged[4] += count
    starts = [s for s, _, n in stats if s is not None and n]
    start = min(starts) if starts else None
    end = max((e for s, e, n in stats if n), default=0)
    report["message_count"] = sum(n for _, _, n in stats)
    if path.is_dir():
        meta = rosbag2_metadata([tuple(t) for t in all_topics.values()], start, end, [f.name for f in files],
                                os.environ.get("ROS_DISTRO") or "jazzy", stats)
        tmp = path / "metadata.yaml.tmp"
        tmp.write_text(yaml.safe_dump({"rosbag2_bagfile_information": meta}, sort_keys=False))
        os.replace(tmp, path / "metadata.yaml")
        report["metadata_yaml"] = str(path / "metadata.yaml")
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
