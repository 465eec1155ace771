"""Read MCAP bags: their files, decoded messages and what ``ros2 bag info`` reports.

All of it is ``mcap``'s readers: ``mcap.reader.make_reader`` (seeking, log-time order) with
``mcap_ros2.decoder.DecoderFactory`` (decodes CDR from the schema text alone, no ROS needed),
``get_summary`` / ``get_header`` / ``iter_metadata`` for summaries, and for a file whose writer was
killed (no summary section, cut-off tail) ``mcap.reader.NonSeekingReader`` or
``mcap.stream_reader.StreamReader`` in file order. What is hand-written is the policy around them:
hostile bytes make mcap and the schema parser raise almost anything (their own exception classes,
``OSError`` from a seek, ``ValueError``, ...), which becomes :class:`BagError` naming the file; a
file without summary is read up to its last complete record; several files of a bag folder are
merged. (``mcap_ros2.reader.read_ros2_messages`` is deprecated and reads neither.)
"""

from __future__ import annotations

from pathlib import Path
from typing import Iterator, NamedTuple, Sequence

import yaml

from ctr_policy.bags.errors import BagError
from ctr_policy.bags.metadata import ROSBAG2_METADATA_NAME, parse_qos_profiles

MAGIC = b"\x89MCAP0\r\n"


class BagMessage(NamedTuple):
    """One decoded message: topic, log (receive) time in ns since the epoch, decoded message."""

    topic: str
    stamp_ns: int
    message: object


def mcap_files(path: str | Path) -> list[Path]:
    """The ``.mcap`` files of a bag: the file itself, or a bag folder's files in name order."""
    path = Path(path)
    if path.is_dir():
        files = sorted(path.glob("*.mcap"))
        if not files:
            raise BagError(f"bag {str(path)!r}: folder holds no .mcap file")
        return files
    if not path.exists():
        raise BagError(f"bag {str(path)!r}: no such file or folder")
    return [path]


def check_magic(stream, path: Path) -> None:
    """Raise :class:`BagError` unless ``stream`` (rewound after) starts with the MCAP magic bytes."""
    head = stream.read(len(MAGIC))
    stream.seek(0)
    if head != MAGIC:
        raise BagError(f"bag {str(path)!r}: not an MCAP file (bad magic bytes {head!r})")


def summary_or_none(reader):
    """``reader.get_summary()``, or None when the file has none or it cannot be read (cut off, damaged)."""
    try:
        return reader.get_summary()
    except Exception:  # noqa: BLE001 - hostile bytes raise almost anything: no summary to trust
        return None


class CompleteRecords:
    """Every complete record of an MCAP file in file order (chunks broken up), read with mcap's
    non-seeking ``StreamReader``. Iteration ends without raising at the first record that is cut
    off or damaged (the chunk being written when the writer died); :attr:`stopped` then says why."""

    def __init__(self, path: Path, validate_crcs: bool = False):
        self.path, self.validate_crcs, self.stopped = path, validate_crcs, ""

    def __iter__(self):
        from mcap.stream_reader import StreamReader

        with open(self.path, "rb") as stream:
            try:
                yield from StreamReader(stream, validate_crcs=self.validate_crcs).records
            except Exception as exc:  # noqa: BLE001 - the cut-off tail: everything complete before it was yielded
                self.stopped = f"{type(exc).__name__}: {str(exc)[:120]}"


def topic_info(channel, schema, count: int = 0) -> dict:
    """One entry of :func:`bag_summary`'s ``topics`` from mcap Channel and Schema records."""
    return {
        "topic": channel.topic,
        "type": schema.name if schema else "",
        "count": int(count),
        "message_encoding": channel.message_encoding,
        "schema_encoding": schema.encoding if schema else "",
        "offered_qos_profiles": parse_qos_profiles(channel.metadata.get("offered_qos_profiles", "")),
        "type_hash": channel.metadata.get("topic_type_hash", ""),
    }


def _read_file(path: Path, topics: list[str] | None, allow_truncated: bool, log_time_order: bool) -> Iterator[BagMessage]:
    from mcap.reader import NonSeekingReader, make_reader
    from mcap_ros2.decoder import DecoderFactory

    with open(path, "rb") as stream:
        check_magic(stream, path)
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        summary = summary_or_none(reader)
        if summary is None:
            if not allow_truncated:
                raise BagError(f"bag {str(path)!r}: no summary section (the writer was not closed, or the file is "
                               "truncated); read it with allow_truncated=True to get the complete records")
            stream.seek(0)
            reader = NonSeekingReader(stream, decoder_factories=[DecoderFactory()])
        try:
            ordered = log_time_order and summary is not None  # without summary: file (write) order
            for _, channel, message, decoded in reader.iter_decoded_messages(topics=topics, log_time_order=ordered):
                yield BagMessage(channel.topic, message.log_time, decoded)
        except Exception as exc:  # noqa: BLE001 - hostile bytes raise almost anything
            if summary is None:
                return  # truncated tail: the complete records before it were yielded
            raise BagError(f"bag {str(path)!r}: unreadable ({type(exc).__name__}: {exc})") from exc


def read_messages(path: str | Path, topics: Sequence[str] | None = None, allow_truncated: bool = False,
                  log_time_order: bool = True) -> Iterator[BagMessage]:
    """Decoded messages of a bag file or folder, optionally only ``topics``.

    In log-time order per file, or with ``log_time_order=False`` in file order (the order in which
    :class:`~ctr_policy.bags.writer.BagWriter` wrote them, which is the order of events in the
    writing process). A file without summary section (its writer was killed) raises
    :class:`BagError` unless ``allow_truncated``; then its complete records are read in file order.
    """
    for file in mcap_files(path):
        yield from _read_file(file, list(topics) if topics is not None else None, allow_truncated, log_time_order)


def _from_summary(summary) -> dict:
    stats = summary.statistics
    topics = {c.topic: topic_info(c, summary.schemas.get(c.schema_id), stats.channel_message_counts.get(cid, 0))
              for cid, c in summary.channels.items()}
    return {"topics": topics, "message_count": stats.message_count,
            "start_ns": stats.message_start_time, "end_ns": stats.message_end_time}


def _scan(file: Path) -> dict:
    """Statistics of a file without summary (not closed): every complete record, up to a truncated tail."""
    from mcap.records import Channel, Message, Schema

    schemas, channels, counts = {}, {}, {}
    start, end = None, 0
    for record in CompleteRecords(file):
        if isinstance(record, Schema):
            schemas[record.id] = record
        elif isinstance(record, Channel):
            channels[record.id] = record
        elif isinstance(record, Message):
            counts[record.channel_id] = counts.get(record.channel_id, 0) + 1
            start = record.log_time if start is None else min(start, record.log_time)
            end = max(end, record.log_time)
    topics = {c.topic: topic_info(c, schemas.get(c.schema_id), counts.get(cid, 0)) for cid, c in channels.items()}
    return {"topics": topics, "message_count": sum(counts.values()), "start_ns": start or 0, "end_ns": end}


def _file_summary(file: Path, want_rosbag2: bool) -> tuple[dict, str, bool, dict | None]:
    """(statistics, profile, summary present, parsed rosbag2 metadata record or None) of one file."""
    from mcap.reader import make_reader

    with open(file, "rb") as stream:
        check_magic(stream, file)
        reader = make_reader(stream)
        try:
            profile = reader.get_header().profile
            summary = summary_or_none(reader)  # none or damaged: count by scanning instead
            present = summary is not None and summary.statistics is not None
            rosbag2 = None
            if want_rosbag2 and summary is not None:
                record = next((m.metadata for m in reader.iter_metadata() if m.name == ROSBAG2_METADATA_NAME), None)
                if record is not None:
                    text = record.get("serialized_metadata", "")
                    rosbag2 = yaml.safe_load(text) if text else {}
            return (_from_summary(summary) if present else _scan(file)), profile, present, rosbag2
        except Exception as exc:  # noqa: BLE001 - hostile bytes raise almost anything
            raise BagError(f"bag {str(file)!r}: unreadable ({type(exc).__name__}: {str(exc)[:200]})") from None


def bag_summary(path: str | Path) -> dict:
    """What ``ros2 bag info`` reports, from the summary section (a linear scan for an unclosed file).

    Keys: ``path``, ``files``, ``size_bytes``, ``profile``, ``message_count``, ``start_ns``, ``end_ns``,
    ``start_s``, ``end_s``, ``duration_s``, ``summary_present`` (false if a file was never closed),
    ``rosbag2_metadata`` (the metadata record, parsed, of the first file with one, or None) and
    ``topics``: a list of dicts ``topic``, ``type``, ``count``, ``message_encoding``,
    ``schema_encoding``, ``offered_qos_profiles`` (parsed), ``type_hash``.
    """
    files = mcap_files(path)
    topics: dict[str, dict] = {}
    start = end = None
    total, profile, summary_present, rosbag2 = 0, "", True, None
    for file in files:
        stats, file_profile, present, file_rosbag2 = _file_summary(file, rosbag2 is None)
        profile = file_profile or profile
        summary_present &= present
        rosbag2 = file_rosbag2 if rosbag2 is None else rosbag2
        for name, info in stats["topics"].items():
            topics.setdefault(name, {**info, "count": 0})["count"] += info["count"]
        total += stats["message_count"]
        if stats["message_count"]:
            start = stats["start_ns"] if start is None else min(start, stats["start_ns"])
            end = stats["end_ns"] if end is None else max(end, stats["end_ns"])
    start, end = start or 0, end or 0
    return {
        "path": str(path),
        "files": [str(f) for f in files],
        "size_bytes": sum(f.stat().st_size for f in files),
        "profile": profile,
        "message_count": total,
        "start_ns": start,
        "end_ns": end,
        "start_s": start * 1e-9,
        "end_s": end * 1e-9,
        "duration_s": (end - start) * 1e-9,
        "summary_present": summary_present,
        "rosbag2_metadata": rosbag2,
        "topics": sorted(topics.values(), key=lambda t: t["topic"]),
    }
