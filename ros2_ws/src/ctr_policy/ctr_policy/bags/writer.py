"""BagWriter: ROS 2 messages (CDR bytes) into one MCAP file in the layout rosbag2_storage_mcap (Jazzy) writes.

Built on ``mcap.writer.Writer`` (records, zstd/lz4 chunks, summary, footer). Not on
``mcap_ros2.writer.Writer``: that one encodes Python objects with its own CDR encoder and
registers channels without metadata, while this project writes the CDR bytes rclpy already sent
(raw subscriptions; ``rclpy.serialization.serialize_message`` in :meth:`BagWriter.write_message`,
the only use of rclpy here) and needs rosbag2's channel metadata ``offered_qos_profiles`` and
``topic_type_hash``.
"""

from __future__ import annotations

import threading
import time
from pathlib import Path
from typing import Sequence

from ctr_policy.bags.errors import BagError
from ctr_policy.bags.metadata import (ROSBAG2_METADATA_NAME, default_ros_distro, metadata_record, qos_profile_dict,
                                      qos_profiles_yaml, rosbag2_metadata, write_metadata_yaml)
from ctr_policy.bags.msgdefs import message_definition, normalize_type_name, type_hash, type_name_of


class BagWriter:
    """Write ROS 2 messages (CDR bytes) to one MCAP file in rosbag2's layout (see :mod:`ctr_policy.bags`); thread-safe.

    ``path`` is the ``.mcap`` file; its folder is created. With ``metadata_yaml=True`` the folder
    is a rosbag2 bag folder and :meth:`close` writes ``metadata.yaml`` there too. Chunks are zstd
    compressed (rosbag2 reads them); :meth:`flush` ends the chunk in progress so that what was
    written survives a crash. :meth:`flush` and :meth:`close` may be called any number of times.

    A write that fails (a full disk) raises :class:`BagError` naming the file and the free space
    (:func:`ctr_policy.storage.storage_error`), kept in :attr:`failed`: later writes raise it again,
    and :meth:`close` still closes the file (no summary or footer can be written then; what was
    flushed reads back after ``ctr bag reindex``) and raises it once more.
    """

    def __init__(self, path: str | Path, compression: str = "zstd", chunk_size: int = 1 << 20,
                 metadata_yaml: bool = False, ros_distro: str | None = None):
        from mcap.well_known import Profile
        from mcap.writer import CompressionType, Writer

        self.path = Path(path)
        kinds = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4, "none": CompressionType.NONE}
        if compression not in kinds:
            raise BagError(f"compression: must be one of {sorted(kinds)}, got {compression!r}")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.compression = compression
        self.metadata_yaml = metadata_yaml
        self.ros_distro = ros_distro or default_ros_distro()
        self._lock = threading.RLock()
        self._file = open(self.path, "wb")
        self._writer = Writer(self._file, chunk_size=chunk_size, compression=kinds[compression])
        self._writer.start(profile=Profile.ROS2, library="ctr_policy.bags (mcap python)")
        self._schemas: dict[str, int] = {}
        self._topics: dict[str, dict] = {}  # topic dicts of ctr_policy.bags.metadata, plus channel_id
        self._start_ns: int | None = None
        self._end_ns = 0
        self.closed = False
        self.failed: BagError | None = None

    # -- registration
    def add_topic(self, topic: str, type_name: str, qos_profiles: Sequence = ()) -> int:
        """Register ``topic`` (type ``pkg/msg/Type``); the schema is written once per type. Idempotent."""
        from mcap.well_known import MessageEncoding, SchemaEncoding

        type_name = normalize_type_name(type_name)
        with self._lock:
            self._check_open()
            existing = self._topics.get(topic)
            if existing is not None:
                if existing["type"] != type_name:
                    raise BagError(f"topic {topic!r}: registered as {existing['type']}, not {type_name}")
                return existing["channel_id"]
            if type_name not in self._schemas:
                self._schemas[type_name] = self._writer.register_schema(
                    type_name, SchemaEncoding.ROS2, message_definition(type_name).encode())
            profiles = [qos_profile_dict(p) for p in qos_profiles]
            digest = type_hash(type_name)
            metadata = {"offered_qos_profiles": qos_profiles_yaml(profiles) if profiles else ""}
            if digest:
                metadata["topic_type_hash"] = digest
            channel_id = self._writer.register_channel(topic, MessageEncoding.CDR, self._schemas[type_name], metadata)
            self._topics[topic] = {"topic": topic, "type": type_name, "offered_qos_profiles": profiles,
                                   "type_hash": digest, "count": 0, "channel_id": channel_id}
            return channel_id

    def has_topic(self, topic: str) -> bool:
        return topic in self._topics

    @property
    def counts(self) -> dict[str, int]:
        """Messages written per topic."""
        with self._lock:
            return {t["topic"]: t["count"] for t in self._topics.values()}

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
            try:
                self._writer.add_message(entry["channel_id"], log_time_ns, bytes(data), publish_time_ns, sequence & 0xFFFFFFFF)
            except OSError as exc:  # a chunk that did not fit on the disk
                raise self._fail(exc) from None
            entry["count"] += 1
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
        if self.failed is not None:
            raise self.failed
        if self.closed:
            raise BagError(f"bag {str(self.path)!r}: already closed")

    def _fail(self, exc: OSError) -> BagError:
        """Record the first failed write (the bag takes no more messages) and return its error."""
        from ctr_policy.storage import storage_error

        if self.failed is None:
            folder = self.path.parent if self.metadata_yaml else self.path
            self.failed = BagError(f"bag: {storage_error(self.path, exc)}; what was flushed before reads back after "
                                   f"`ctr bag reindex {folder}`")
        return self.failed

    def flush(self) -> None:
        """End the chunk in progress and flush it to the file (no-op once closed)."""
        with self._lock:
            if not self.closed:
                self._check_open()
                try:
                    self._writer.flush()
                except OSError as exc:
                    raise self._fail(exc) from None

    def bag_metadata(self) -> dict:
        """rosbag2's ``BagMetadata`` (version 9) of what was written so far, as a dict."""
        with self._lock:
            return rosbag2_metadata(list(self._topics.values()), self._start_ns, self._end_ns, [self.path.name],
                                    self.ros_distro)

    def close(self) -> None:
        """Write the rosbag2 metadata record, the summary and the footer; close the file. Idempotent."""
        with self._lock:
            if self.closed:
                return
            try:
                if self.failed is None:
                    self._writer.add_metadata(ROSBAG2_METADATA_NAME, metadata_record(self.bag_metadata()))
                    self._writer.finish()
            except OSError as exc:
                self._fail(exc)
            finally:
                self.closed = True
                try:
                    self._file.close()  # closes the descriptor even when its last flush fails
                except OSError as exc:
                    self._fail(exc)
            if self.failed is not None:
                raise self.failed
            if self.metadata_yaml:
                try:
                    write_metadata_yaml(self.path.parent, self.bag_metadata())
                except OSError as exc:
                    raise self._fail(exc) from None

    def __enter__(self) -> "BagWriter":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
