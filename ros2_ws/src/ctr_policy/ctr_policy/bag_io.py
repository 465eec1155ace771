"""MCAP bags of ROS 2 messages that rosbag2 reads, written and read without rosbag2.

The machines of this project have rclpy from wheels but no rosbag2, so bags are written with the
``mcap`` library in the layout that ``rosbag2_storage_mcap`` (Jazzy) writes:

* profile ``ros2``; one schema per message type, encoding ``ros2msg``, named ``pkg/msg/Type``,
  holding the ``.msg`` text followed by each dependency's text after a line of 80 ``=`` and
  ``MSG: pkg/Type`` (found in ``share/<pkg>/msg`` of the ament prefixes, the way rosbag2 does);
* one channel per topic, message encoding ``cdr``, channel metadata ``offered_qos_profiles``
  (the YAML sequence rosbag2 writes, metadata version 9) and ``topic_type_hash`` (``RIHS01_...``
  from the installed type description ``.json`` where one exists);
* on close a metadata record named ``rosbag2`` whose ``serialized_metadata`` is the bag's
  ``BagMetadata`` YAML (what ``ros2 bag info`` shows), then the summary section and footer.
  :class:`BagWriter` also writes ``metadata.yaml`` next to the ``.mcap`` file when asked, so a bag
  folder opens with ``ros2 bag info <folder>`` like one that ``ros2 bag record -s mcap`` made.

Messages are the CDR bytes rclpy sends (``rclpy.serialization.serialize_message`` or a raw
subscription), so nothing is re-encoded. Reading decodes with ``mcap_ros2``'s decoder from the
schema text alone (no ROS installation needed): :func:`read_messages`, :func:`bag_summary`.
:func:`episodes_from_bags` turns bags recorded by ``trainer_node`` back into episode arrays for the
replay buffer. ``python -m ctr_policy.bag_io info PATH`` prints what ``ros2 bag info PATH`` would.

Everything here but :meth:`BagWriter.write_message` (which serialises with rclpy) imports without
rclpy.
"""

from __future__ import annotations

import argparse
import functools
import json
import os
import re
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Iterator, NamedTuple, Sequence

import numpy as np
import yaml

SEPARATOR = "=" * 80 + "\n"
METADATA_VERSION = 9  # rosbag2 BagMetadata version written by Jazzy
ROSBAG2_METADATA_NAME = "rosbag2"
PRIMITIVE_TYPES = frozenset(
    "bool byte char float32 float64 int8 uint8 int16 uint16 int32 uint32 int64 uint64 string wstring".split()
)
_FIELD_TYPE = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+")
_TYPE_NAME = re.compile(r"^([a-zA-Z][a-zA-Z0-9_]*)/(?:(msg|srv|action)/)?([a-zA-Z][a-zA-Z0-9_]*)$")
# rmw's RMW_DURATION_INFINITE as rosbag2 writes it (sec, nsec).
INFINITE_DURATION = {"sec": 9223372036, "nsec": 854775807}


class BagError(ValueError):
    """A bag that cannot be written or read; the message names the file and the problem."""


# ------------------------------------------------------------------------------ type names
def type_name_of(msg_or_class) -> str:
    """``pkg/msg/Type`` of a generated rclpy message class or instance."""
    cls = msg_or_class if isinstance(msg_or_class, type) else type(msg_or_class)
    module = cls.__module__.split(".")
    if len(module) < 2 or module[1] not in ("msg", "srv", "action"):
        raise BagError(f"type: {cls!r} is not a generated ROS 2 interface class")
    return f"{module[0]}/{module[1]}/{cls.__name__}"


def _split_type(type_name: str) -> tuple[str, str, str]:
    match = _TYPE_NAME.match(type_name)
    if not match:
        raise BagError(f"type: {type_name!r} is not of the form pkg/msg/Type or pkg/Type")
    return match.group(1), match.group(2) or "msg", match.group(3)


def normalize_type_name(type_name: str) -> str:
    """``pkg/Type`` or ``pkg/msg/Type`` -> ``pkg/msg/Type``."""
    package, kind, name = _split_type(type_name)
    return f"{package}/{kind}/{name}"


def _share_dirs(package: str) -> list[Path]:
    prefixes = [p for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    return [Path(p) / "share" / package for p in prefixes if (Path(p) / "share" / package).is_dir()]


def interface_file(type_name: str, extension: str = ".msg") -> Path:
    """The installed ``share/<pkg>/msg/<Type><extension>`` of ``type_name`` (first ament prefix that has it)."""
    package, kind, name = _split_type(type_name)
    for share in _share_dirs(package):
        candidate = share / kind / f"{name}{extension}"
        if candidate.is_file():
            return candidate
    raise BagError(
        f"type {type_name!r}: no {kind}/{name}{extension} in share/{package} of AMENT_PREFIX_PATH "
        f"({os.environ.get('AMENT_PREFIX_PATH', '<unset>')!r}); source scripts/env.sh"
    )


def _dependencies(text: str, package: str) -> list[str]:
    deps = set()
    for match in _FIELD_TYPE.finditer(text):
        field_type = match.group(1)
        if field_type in PRIMITIVE_TYPES:
            continue
        deps.add(field_type if "/" in field_type else f"{package}/{field_type}")
    return sorted(deps)


@functools.lru_cache(maxsize=None)
def message_definition(type_name: str) -> str:
    """The full ``ros2msg`` text of ``type_name`` as rosbag2_storage_mcap builds it.

    The type's own ``.msg`` text, then, depth first in sorted order, each dependency not seen yet
    as ``"\\n" + "=" * 80 + "\\nMSG: pkg/Type\\n" + text``.
    """
    seen: set[str] = set()

    def append(name: str, depth: int) -> str:
        if depth <= 0:
            raise BagError(f"type {type_name!r}: dependency recursion too deep at {name!r}")
        package, _, _ = _split_type(name)
        text = interface_file(name).read_text()
        for dep in _dependencies(text, package):
            if dep not in seen:
                seen.add(dep)
                text += "\n" + SEPARATOR + f"MSG: {dep}\n" + append(dep, depth - 1)
        return text

    return append(normalize_type_name(type_name), 50)


@functools.lru_cache(maxsize=None)
def type_hash(type_name: str) -> str:
    """``RIHS01_<sha256>`` of ``type_name`` from its installed type description, or ``""``."""
    full = normalize_type_name(type_name)
    try:
        data = json.loads(interface_file(full, ".json").read_text())
    except (BagError, ValueError, OSError):
        return ""
    for entry in data.get("type_hashes", []):
        if entry.get("type_name") == full:
            return str(entry.get("hash_string", ""))
    return ""


# ------------------------------------------------------------------------------------- QoS
def _duration(value) -> dict:
    """rclpy Duration / nanoseconds / {sec, nsec} -> {sec, nsec}."""
    if isinstance(value, dict):
        return {"sec": int(value["sec"]), "nsec": int(value["nsec"])}
    ns = int(getattr(value, "nanoseconds", value))
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def _policy(value) -> str:
    name = getattr(value, "name", value)
    return str(name).lower()


def qos_profile_dict(qos) -> dict:
    """A QoS profile (rclpy QoSProfile, or a dict with the same keys) as rosbag2 (metadata v9) writes it."""
    if isinstance(qos, dict):
        get = qos.get
    else:
        def get(key, default=None):
            return getattr(qos, key, default)
    return {
        "history": _policy(get("history", "keep_last")),
        "depth": int(get("depth", 10)),
        "reliability": _policy(get("reliability", "reliable")),
        "durability": _policy(get("durability", "volatile")),
        "deadline": _duration(get("deadline", 0)),
        "lifespan": _duration(get("lifespan", 0)),
        "liveliness": _policy(get("liveliness", "automatic")),
        "liveliness_lease_duration": _duration(get("liveliness_lease_duration", 0)),
        "avoid_ros_namespace_conventions": bool(get("avoid_ros_namespace_conventions", False)),
    }


def qos_profiles_yaml(profiles: Iterable) -> str:
    """The ``offered_qos_profiles`` channel metadata: a YAML sequence of :func:`qos_profile_dict`."""
    return yaml.safe_dump([qos_profile_dict(p) for p in profiles], sort_keys=False, default_flow_style=False)


def rosbag2_metadata(topics: Sequence[tuple], start_ns: int | None, end_ns: int, file_names: Sequence[str],
                     ros_distro: str, file_stats: Sequence[tuple] | None = None) -> dict:
    """rosbag2's ``BagMetadata`` (version 9) as a dict.

    ``topics``: ``(name, type, offered_qos_profiles, type_hash, count)`` tuples; ``start_ns`` None
    when no message was written; ``file_stats``: ``(start_ns, end_ns, count)`` per file (default:
    one file holding everything)."""
    start = start_ns or 0
    duration = max(end_ns - start, 0) if start_ns is not None else 0
    total = sum(int(t[4]) for t in topics)
    if file_stats is None:
        file_stats = [(start_ns, end_ns, total)] * len(file_names)
    files = []
    for name, (f_start, f_end, f_count) in zip(file_names, file_stats):
        files.append({
            "path": name,
            "starting_time": {"nanoseconds_since_epoch": f_start or 0},
            "duration": {"nanoseconds": max(f_end - (f_start or 0), 0) if f_start is not None else 0},
            "message_count": int(f_count),
        })
    return {
        "version": METADATA_VERSION,
        "storage_identifier": "mcap",
        "duration": {"nanoseconds": duration},
        "starting_time": {"nanoseconds_since_epoch": start},
        "message_count": total,
        "topics_with_message_count": [
            {
                "topic_metadata": {
                    "name": name,
                    "type": type_name,
                    "serialization_format": "cdr",
                    "offered_qos_profiles": list(qos),
                    "type_description_hash": digest,
                },
                "message_count": int(count),
            }
            for name, type_name, qos, digest, count in topics
        ],
        "compression_format": "",
        "compression_mode": "",
        "relative_file_paths": list(file_names),
        "files": files,
        "custom_data": {},
        "ros_distro": ros_distro,
    }


# ---------------------------------------------------------------------------------- writer
@dataclass
class _Topic:
    name: str
    type_name: str
    channel_id: int
    qos_profiles: list
    type_hash: str
    count: int = 0


class BagWriter:
    """Write ROS 2 messages (CDR bytes) to one MCAP file in rosbag2's layout; thread-safe.

    ``path`` is the ``.mcap`` file; its folder is created. With ``metadata_yaml=True`` the folder
    is a rosbag2 bag folder and :meth:`close` writes ``metadata.yaml`` there too. Chunks are zstd
    compressed (rosbag2 reads them); :meth:`flush` ends the chunk in progress so that what was
    written survives a crash. :meth:`flush` and :meth:`close` may be called any number of times.
    """

    def __init__(self, path: str | Path, compression: str = "zstd", chunk_size: int = 1 << 20,
                 metadata_yaml: bool = False, ros_distro: str | None = None):
        from mcap.writer import CompressionType, Writer

        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        kinds = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4, "none": CompressionType.NONE}
        if compression not in kinds:
            raise BagError(f"compression: must be one of {sorted(kinds)}, got {compression!r}")
        self.compression = compression
        self.metadata_yaml = metadata_yaml
        self.ros_distro = ros_distro or os.environ.get("ROS_DISTRO") or "jazzy"
        self._lock = threading.RLock()
        self._file = open(self.path, "wb")
        self._writer = Writer(self._file, chunk_size=chunk_size, compression=kinds[compression])
        self._writer.start(profile="ros2", library="ctr_policy.bag_io (mcap python)")
        self._schemas: dict[str, int] = {}
        self._topics: dict[str, _Topic] = {}
        self._start_ns: int | None = None
        self._end_ns = 0
        self.closed = False

    # -- registration
    def add_topic(self, topic: str, type_name: str, qos_profiles: Sequence = ()) -> int:
        """Register ``topic`` (type ``pkg/msg/Type``); the schema is written once per type. Idempotent."""
        type_name = normalize_type_name(type_name)
        with self._lock:
            self._check_open()
            existing = self._topics.get(topic)
            if existing is not None:
                if existing.type_name != type_name:
                    raise BagError(f"topic {topic!r}: registered as {existing.type_name}, not {type_name}")
                return existing.channel_id
            schema_id = self._schemas.get(type_name)
            if schema_id is None:
                schema_id = self._writer.register_schema(type_name, "ros2msg", message_definition(type_name).encode())
                self._schemas[type_name] = schema_id
            profiles = [qos_profile_dict(p) for p in qos_profiles]
            digest = type_hash(type_name)
            metadata = {"offered_qos_profiles": qos_profiles_yaml(profiles) if profiles else ""}
            if digest:
                metadata["topic_type_hash"] = digest
            channel_id = self._writer.register_channel(topic, "cdr", schema_id, metadata)
            self._topics[topic] = _Topic(topic, type_name, channel_id, profiles, digest)
            return channel_id

    def has_topic(self, topic: str) -> bool:
        return topic in self._topics

    @property
    def counts(self) -> dict[str, int]:
        """Messages written per topic."""
        with self._lock:
            return {t.name: t.count for t in self._topics.values()}

    # -- messages
    def write(self, topic: str, data: bytes, log_time_ns: int | None = None, publish_time_ns: int | None = None,
              sequence: int = 0) -> None:
        """Write one serialised (CDR) message on a registered topic; times in ns since the epoch."""
        log_time_ns = time.time_ns() if log_time_ns is None else int(log_time_ns)
        publish_time_ns = log_time_ns if not publish_time_ns else int(publish_time_ns)
        with self._lock:
            self._check_open()
            entry = self._topics.get(topic)
            if entry is None:
                raise BagError(f"topic {topic!r}: not registered (call add_topic first)")
            self._writer.add_message(entry.channel_id, log_time_ns, bytes(data), publish_time_ns, sequence & 0xFFFFFFFF)
            entry.count += 1
            self._start_ns = log_time_ns if self._start_ns is None else min(self._start_ns, log_time_ns)
            self._end_ns = max(self._end_ns, log_time_ns)

    def write_message(self, topic: str, msg, log_time_ns: int | None = None, publish_time_ns: int | None = None,
                      qos_profiles: Sequence = ()) -> None:
        """Serialise an rclpy message with rclpy and write it (registering the topic on first use)."""
        from rclpy.serialization import serialize_message

        if topic not in self._topics:
            self.add_topic(topic, type_name_of(msg), qos_profiles)
        self.write(topic, serialize_message(msg), log_time_ns, publish_time_ns)

    # -- lifetime
    def _check_open(self) -> None:
        if self.closed:
            raise BagError(f"bag {str(self.path)!r}: already closed")

    def flush(self) -> None:
        """End the chunk in progress and flush it to the file (no-op once closed)."""
        with self._lock:
            if not self.closed:
                self._writer.flush()

    def bag_metadata(self) -> dict:
        """rosbag2's ``BagMetadata`` (version 9) of what was written so far, as a dict."""
        with self._lock:
            topics = [(t.name, t.type_name, t.qos_profiles, t.type_hash, t.count) for t in self._topics.values()]
            return rosbag2_metadata(topics, self._start_ns, self._end_ns, [self.path.name], self.ros_distro)

    def close(self) -> None:
        """Write the rosbag2 metadata record, the summary and the footer; close the file. Idempotent."""
        with self._lock:
            if self.closed:
                return
            try:
                serialized = yaml.safe_dump(self.bag_metadata(), sort_keys=False)
                self._writer.add_metadata(ROSBAG2_METADATA_NAME, {"serialized_metadata": serialized, "ROS_DISTRO": self.ros_distro})
                self._writer.finish()
            finally:
                self.closed = True
                self._file.close()
            if self.metadata_yaml:
                text = yaml.safe_dump({"rosbag2_bagfile_information": self.bag_metadata()}, sort_keys=False)
                tmp = self.path.parent / "metadata.yaml.tmp"
                tmp.write_text(text)
                os.replace(tmp, self.path.parent / "metadata.yaml")

    def __enter__(self) -> "BagWriter":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


# ---------------------------------------------------------------------------------- reader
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


def _open_reader(stream, path: Path):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    head = stream.read(8)
    stream.seek(0)
    if head != b"\x89MCAP0\r\n":
        raise BagError(f"bag {str(path)!r}: not an MCAP file (bad magic bytes {head!r})")
    return make_reader(stream, decoder_factories=[DecoderFactory()])


def _read_file(path: Path, topics: Sequence[str] | None, allow_truncated: bool, log_time_order: bool) -> Iterator[BagMessage]:
    from mcap.reader import NonSeekingReader
    from mcap_ros2.decoder import DecoderFactory

    # hostile bytes make mcap and the schema parser raise almost anything (their own exception classes,
    # OSError from a seek, ValueError, ...): every Exception is a bad file here
    errors = (Exception,)
    with open(path, "rb") as stream:
        reader = _open_reader(stream, path)
        try:
            summary = reader.get_summary()
        except errors:
            summary = None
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
        except errors as exc:
            if isinstance(exc, BagError):
                raise
            if summary is None:
                return  # truncated tail: the complete records before it were yielded
            raise BagError(f"bag {str(path)!r}: unreadable ({type(exc).__name__}: {exc})") from exc


def read_messages(path: str | Path, topics: Sequence[str] | None = None, allow_truncated: bool = False,
                  log_time_order: bool = True) -> Iterator[BagMessage]:
    """Decoded messages of a bag file or folder, optionally only ``topics``.

    In log-time order per file, or with ``log_time_order=False`` in file order (the order in which
    :class:`BagWriter` wrote them, which is the order of events in the writing process). A file without summary section (its writer was
    killed) raises :class:`BagError` unless ``allow_truncated``; then its complete records are read
    in file order.
    """
    for file in mcap_files(path):
        yield from _read_file(file, list(topics) if topics is not None else None, allow_truncated, log_time_order)


def bag_summary(path: str | Path) -> dict:
    """What ``ros2 bag info`` reports, from the summary section (a linear scan for an unclosed file).

    Keys: ``path``, ``files``, ``size_bytes``, ``profile``, ``message_count``, ``start_ns``, ``end_ns``,
    ``start_s``, ``end_s``, ``duration_s``, ``summary_present`` (false if a file was never closed),
    ``rosbag2_metadata`` (the metadata record, parsed, of the first file with one, or None) and
    ``topics``: a list of dicts ``topic``, ``type``, ``count``, ``message_encoding``,
    ``schema_encoding``, ``offered_qos_profiles`` (parsed).
    """

    files = mcap_files(path)
    topics: dict[str, dict] = {}
    start = end = None
    total = 0
    profile = ""
    summary_present = True
    rosbag2 = None
    for file in files:
        with open(file, "rb") as stream:
            reader = _open_reader(stream, file)
            try:
                profile = reader.get_header().profile or profile
                try:
                    summary = reader.get_summary()
                except Exception:  # noqa: BLE001 - a damaged summary: count by scanning instead
                    summary = None
                if summary is None or summary.statistics is None:
                    summary_present = False
                    file_stats = _scan(file)
                else:
                    file_stats = _from_summary(summary)
                if rosbag2 is None and summary is not None:
                    for record in reader.iter_metadata():
                        if record.name == ROSBAG2_METADATA_NAME:
                            text = record.metadata.get("serialized_metadata", "")
                            rosbag2 = yaml.safe_load(text) if text else {}
                            break
            except Exception as exc:  # noqa: BLE001 - hostile bytes raise almost anything
                if isinstance(exc, BagError):
                    raise
                raise BagError(f"bag {str(file)!r}: unreadable ({type(exc).__name__}: {str(exc)[:200]})") from None
        for name, info in file_stats["topics"].items():
            entry = topics.setdefault(name, {**info, "count": 0})
            entry["count"] += info["count"]
        total += file_stats["message_count"]
        if file_stats["message_count"]:
            start = file_stats["start_ns"] if start is None else min(start, file_stats["start_ns"])
            end = file_stats["end_ns"] if end is None else max(end, file_stats["end_ns"])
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


def _topic_info(channel, schema) -> dict:
    qos_text = channel.metadata.get("offered_qos_profiles", "")
    return {
        "topic": channel.topic,
        "type": schema.name if schema else "",
        "message_encoding": channel.message_encoding,
        "schema_encoding": schema.encoding if schema else "",
        "offered_qos_profiles": yaml.safe_load(qos_text) if qos_text else [],
    }


def _from_summary(summary) -> dict:
    stats = summary.statistics
    topics = {}
    for channel_id, channel in summary.channels.items():
        info = _topic_info(channel, summary.schemas.get(channel.schema_id))
        info["count"] = int(stats.channel_message_counts.get(channel_id, 0))
        topics[channel.topic] = info
    return {"topics": topics, "message_count": stats.message_count,
            "start_ns": stats.message_start_time, "end_ns": stats.message_end_time}


def _scan(file: Path) -> dict:
    """Statistics of a file without summary (not closed): every complete record, up to a truncated tail."""
    from mcap.records import Channel, Message, Schema
    from mcap.stream_reader import StreamReader

    schemas, channels, counts = {}, {}, {}
    start, end, total = None, 0, 0
    with open(file, "rb") as stream:
        try:
            for record in StreamReader(stream, skip_magic=False, emit_chunks=False).records:
                if isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel):
                    channels[record.id] = record
                elif isinstance(record, Message):
                    counts[record.channel_id] = counts.get(record.channel_id, 0) + 1
                    total += 1
                    start = record.log_time if start is None else min(start, record.log_time)
                    end = max(end, record.log_time)
        except Exception:  # noqa: BLE001 - a truncated tail ends the scan; what came before counts
            pass
    topics = {}
    for channel_id, channel in channels.items():
        info = _topic_info(channel, schemas.get(channel.schema_id))
        info["count"] = counts.get(channel_id, 0)
        topics[channel.topic] = info
    return {"topics": topics, "message_count": total, "start_ns": start or 0, "end_ns": end}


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


# ------------------------------------------------------------------------- replay pre-fill
TRAINER_TOPICS = ("/joint_states", "/tip_pose", "/trainer/goal", "/goal", "/joint_delta", "/training_step")
GOAL_TOPICS = ("/trainer/goal", "/goal")  # trainer_node's goal topic; /goal in bags recorded before it moved


TRAINER_TYPES = {"/joint_states": "sensor_msgs/msg/JointState", "/tip_pose": "geometry_msgs/msg/PoseStamped",
                 "/trainer/goal": "geometry_msgs/msg/PointStamped", "/goal": "geometry_msgs/msg/PointStamped", "/joint_delta": "ctr_interfaces/msg/JointDelta",
                 "/training_step": "ctr_interfaces/msg/TrainingStep"}
ROTATION_SLACK_RAD = 1e-6  # recorded angles are wrapped to (-pi, pi]; float32/64 round-off around it
LIMIT_SLACK = 1e-6  # relative slack on the step limits and lengths (float round-off of recorded values)


class _Bad(Exception):
    """One message fails validation; ``key`` groups the count, the text names the field and value."""

    def __init__(self, key: str, text: str):
        super().__init__(text)
        self.key = key


def _finite(values, field: str) -> np.ndarray:
    try:
        array = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise _Bad(field, f"{field}: not numbers") from None
    if not np.isfinite(array).all():
        raise _Bad(f"{field} non-finite", f"{field}: non-finite value {array[~np.isfinite(array)][0]!r}")
    return array


def _joints(msg, n_tubes: int, lengths_m: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    index = {name: i for i, name in enumerate(msg.name)}
    names = [f"tube_{i + 1}_rotation" for i in range(n_tubes)] + [f"tube_{i + 1}_extension" for i in range(n_tubes)]
    missing = [n for n in names if n not in index]
    if missing:
        raise _Bad("joint_states.name", f"joint_states.name: joint {missing[0]!r} missing (not a {n_tubes}-tube robot)")
    if len(msg.position) != len(msg.name):
        raise _Bad("joint_states.position size", f"joint_states.position: {len(msg.position)} values for {len(msg.name)} names")
    values = _finite([msg.position[index[n]] for n in names], "joint_states.position")
    alpha, beta = values[:n_tubes], values[n_tubes:]
    if np.abs(alpha).max(initial=0.0) > np.pi + ROTATION_SLACK_RAD:
        raise _Bad("joint_states.position rotation range", f"joint_states.position: rotation {alpha[np.argmax(np.abs(alpha))]!r} rad "
                   "outside (-pi, pi]")
    if lengths_m is not None:
        slack = LIMIT_SLACK * lengths_m
        if (beta > slack).any() or (beta < -lengths_m - slack).any():
            raise _Bad("joint_states.position extension range", f"joint_states.position: extensions {beta.tolist()} m outside "
                       f"[-L_i, 0] for tube lengths {lengths_m.tolist()} m")
    return alpha, beta


def _point(p, field: str, reach_m: float | None) -> np.ndarray:
    xyz = _finite([p.x, p.y, p.z], field)
    if reach_m is not None and np.linalg.norm(xyz) > reach_m:
        raise _Bad(f"{field} range", f"{field}: {xyz.tolist()} m is farther than {reach_m:.3f} m (the tubes' total length) "
                   "from the base")
    return xyz


def _bag_types(path: Path) -> dict[str, str]:
    return {t["topic"]: normalize_type_name(t["type"]) if t["type"] else "" for t in bag_summary(path)["topics"]}


def episodes_from_bags(paths: Iterable[str | Path], n_tubes: int, rotation_step_rad: float, extension_step_m: float,
                       episode_steps: int, lengths_m: Sequence[float] | None = None,
                       report: dict | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Complete, valid episodes recorded by ``trainer_node`` as ``(obs, achieved, goal, action)`` arrays.

    Shapes (E, T+1, 3n+3), (E, T+1, 3), (E, T, 3), (E, T, 2n), float32, as
    :meth:`HerReplayBuffer.add_episodes` takes them. The trainer's order of events defines the
    episode: a ``goal`` starts it; each ``joint_delta`` is one action, taken in the state of the latest
    ``joint_states`` and ``tip_pose`` before it; each ``training_step`` follows the state that
    resulted. Observations are :func:`ctr_sim.env.joint_observation` of those states (Eq. 2); actions
    are the increments divided by the step limits (interleaved rotation/extension as Eq. 7), so they
    are the clipped actions the robot executed. ``paths`` are read in the order given and the latest
    state carries over from one file to the next, so give the bags of one run in recording order.

    Every message is validated: topic types, finite values, sizes (n tubes), rotations in
    (-pi, pi], extensions in [-L_i, 0] and tip / goal within the tubes' total length of the base
    (when ``lengths_m`` is given), increments within the step limits (so a bag of other step
    limits is not mistaken for this one). An episode with any invalid message, of another length
    or cut short is skipped and counted; a file that cannot be read, or whose topics have other
    types, is skipped whole. ``report`` (a dict, if given) receives ``episodes``, ``files``,
    ``skipped`` (reason -> count) and ``examples`` (reason -> the first message naming the field
    and value). Raises :class:`BagError` naming the reasons when no usable episode remains.
    """
    from ctr_sim.env import joint_observation

    scale = np.array([rotation_step_rad, extension_step_m], dtype=float)
    limit = np.array([rotation_step_rad, extension_step_m]) * (1.0 + LIMIT_SLACK)
    lengths = np.asarray(lengths_m, dtype=float) if lengths_m is not None else None
    reach = float(lengths.sum()) * (1.0 + LIMIT_SLACK) if lengths is not None else None
    out = {"obs": [], "ach": [], "goal": [], "act": []}
    skipped: dict[str, int] = {}
    examples: dict[str, str] = {}
    files = 0

    def skip(key: str, text: str) -> None:
        skipped[key] = skipped.get(key, 0) + 1
        examples.setdefault(key, text)

    def commit() -> None:
        nonlocal pending
        if pending is not None:
            for key, value in zip(("obs", "ach", "goal", "act"), pending):
                out[key].append(value)
            pending = None

    joints = tip = None
    state_problem = ""  # why the latest joint_states / tip_pose was refused
    for path in paths:
        files += 1
        episode = pending = None  # pending: complete, kept until no further training_step shows it was longer
        try:
            types = _bag_types(Path(path))
            wrong = [(t, types[t]) for t in TRAINER_TOPICS if t in types and types[t] != TRAINER_TYPES[t]]
            if wrong:
                raise _Bad("topic type", f"bag {str(path)!r}: topic {wrong[0][0]} has type {wrong[0][1] or '<none>'}, "
                           f"expected {TRAINER_TYPES[wrong[0][0]]}")
            for topic, _, msg in read_messages(path, list(TRAINER_TOPICS), allow_truncated=True, log_time_order=False):
                try:
                    if topic == "/joint_states":
                        joints = None
                        joints = _joints(msg, n_tubes, lengths)
                    elif topic == "/tip_pose":
                        tip = None
                        tip = _point(msg.pose.position, "tip_pose.pose.position", reach)
                    elif topic in GOAL_TOPICS:
                        commit()
                        if episode is not None:
                            skip("incomplete", "an episode ended before its last training_step (a run stopped mid-episode)")
                        episode = {"goal": _point(msg.point, "goal.point", reach), "obs": [], "ach": [], "act": [], "steps": 0}
                    elif topic == "/joint_delta":
                        if episode is None:
                            continue
                        if joints is None or tip is None:
                            raise _Bad("no valid state", f"joint_delta: no valid joint_states and tip_pose before it {state_problem}")
                        rot = _finite(msg.rotation_delta_rad, "joint_delta.rotation_delta_rad")
                        ext = _finite(msg.extension_delta_m, "joint_delta.extension_delta_m")
                        if rot.size != n_tubes or ext.size != n_tubes:
                            raise _Bad("joint_delta size", f"joint_delta: {rot.size} rotations and {ext.size} extensions, "
                                       f"expected {n_tubes} each")
                        for values, field, bound in ((rot, "joint_delta.rotation_delta_rad", limit[0]),
                                                     (ext, "joint_delta.extension_delta_m", limit[1])):
                            if np.abs(values).max(initial=0.0) > bound:
                                raise _Bad(f"{field} range", f"{field}: {values.tolist()} exceeds the step limit {bound:.6g} "
                                           "(recorded with other step limits?)")
                        episode["obs"].append(joint_observation(joints[0], joints[1], tip))
                        episode["ach"].append(tip.astype(np.float32))
                        episode["act"].append((np.stack([rot, ext], axis=-1) / scale).reshape(-1))
                    elif topic == "/training_step":
                        if episode is None:
                            if pending is not None:
                                pending = None
                                skip("length", f"an episode longer than {episode_steps} steps (training_step.step {msg.step})")
                            continue
                        if msg.step != episode["steps"] or len(episode["act"]) != episode["steps"] + 1:
                            raise _Bad("out of order", f"training_step.step: {msg.step} does not follow step {episode['steps'] - 1} "
                                       "with one joint_delta per step")
                        _finite([msg.reward, msg.error_m, msg.tolerance_m], "training_step (reward, error_m, tolerance_m)")
                        if joints is None or tip is None:
                            raise _Bad("no valid state", f"training_step: no valid joint_states and tip_pose before it {state_problem}")
                        episode["steps"] += 1
                        if episode["steps"] == episode_steps:
                            episode["obs"].append(joint_observation(joints[0], joints[1], tip))
                            episode["ach"].append(tip.astype(np.float32))
                            pending = (np.stack(episode["obs"]), np.stack(episode["ach"]),
                                       np.tile(episode["goal"], (episode_steps, 1)), np.stack(episode["act"]))
                            episode = None
                except _Bad as bad:
                    if topic in ("/joint_states", "/tip_pose"):
                        state_problem = f"({bad})"
                    if episode is not None or topic in GOAL_TOPICS:
                        skip(bad.key, str(bad))
                    episode = None
                except (AttributeError, TypeError, IndexError) as exc:  # a message without the expected fields
                    if episode is not None or topic in GOAL_TOPICS:
                        skip(f"{topic} fields", f"{topic}: unexpected message content ({type(exc).__name__}: {exc})")
                    episode = None
            commit()
            if episode is not None:
                skip("incomplete", "an episode ended before its last training_step (a run stopped mid-episode)")
        except _Bad as bad:
            skip(bad.key, str(bad))
        except BagError as exc:
            skip("unreadable file", str(exc))
        except Exception as exc:  # noqa: BLE001 - any other failure of a hostile file: skip it, named
            skip("unreadable file", f"bag {str(path)!r}: unreadable ({type(exc).__name__}: {str(exc)[:200]})")
    if report is not None:
        report.update(episodes=len(out["obs"]), files=files, skipped=dict(skipped), examples=dict(examples))
    if not out["obs"]:
        reasons = "; ".join(f"{count} x {examples[key]}" for key, count in skipped.items()) or "no episode recorded"
        raise BagError(f"no usable episode of {episode_steps} steps in {files} bag file(s): {reasons}")
    return tuple(np.stack(out[k]).astype(np.float32) for k in ("obs", "ach", "goal", "act"))  # type: ignore[return-value]


def format_skipped(report: dict) -> str:
    """One line per skip reason of an :func:`episodes_from_bags` report: count and the first example."""
    return "; ".join(f"{count} x {report['examples'][key]}" for key, count in report.get("skipped", {}).items())


# -------------------------------------------------------------------------------------- CLI
def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m ctr_policy.bag_io", description="Inspect MCAP bags (ros2 bag info equivalent).")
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


if __name__ == "__main__":
    sys.exit(main())
