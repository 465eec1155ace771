"""Record topics of the ROS graph to an MCAP bag (``ros2 bag record -s mcap`` for a machine without rosbag2).

:class:`BagRecorder` attaches to any running node: raw subscriptions (the CDR bytes go to the bag
as received, nothing is re-encoded), QoS adapted to the publishers as rosbag2 does (reliable only
if every publisher is, transient local only if every publisher is), the offered QoS profiles and
the receive time (``received_timestamp``, ns since the epoch) recorded with each message. A topic
whose type is not given is subscribed once a publisher appears on the graph. Use it in-process::

    recorder = BagRecorder(node, "runs/demo/bag", ["/joint_states", "/tip_pose"])
    ...spin...
    recorder.close()   # metadata record, summary, footer, metadata.yaml

``recorder_node`` (``ros2 run ctr_policy recorder_node --ros-args -p output:=bags/run1
-p topics:="['/joint_states', '/tip_pose']"``) is the same as a node that only listens; it closes the
bag on SIGINT/SIGTERM.

Bag layout (:func:`bag_file_for`): ``output`` is a bag folder ``<dir>/<name>/`` holding
``<name>_0.mcap`` and ``metadata.yaml`` (what ``ros2 bag info <dir>/<name>`` opens); an ``output``
ending in ``.mcap`` is written as that single file.
"""

from __future__ import annotations

import importlib
import math
import signal
import sys
import threading
import time
from pathlib import Path
from typing import Callable, Iterable

import rclpy
from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message, serialize_message
from rclpy.signals import SignalHandlerOptions

from ctr_policy.bags import BagError, BagWriter, normalize_type_name, type_name_of


def bag_file_for(output: str | Path) -> tuple[Path, bool]:
    """``(mcap_path, write_metadata_yaml)`` for an output folder (rosbag2 layout) or ``.mcap`` file."""
    output = Path(output)
    if output.suffix == ".mcap":
        return output, False
    return output / f"{output.name}_0.mcap", True


def message_class(type_name: str):
    """The rclpy class of ``pkg/msg/Type`` (imported from the installed interface package)."""
    package, kind, name = normalize_type_name(type_name).split("/")
    try:
        return getattr(importlib.import_module(f"{package}.{kind}"), name)
    except (ImportError, AttributeError) as exc:
        raise BagError(f"type {type_name!r}: cannot import {package}.{kind}.{name} ({exc})") from exc


class BagRecorder:
    """Record ``topics`` of ``node``'s graph into one MCAP bag; thread-safe; only listens.

    ``topics`` is an iterable of names (types discovered from the graph) or a mapping of name to
    message class or ``pkg/msg/Type``. :meth:`add_topic` adds one later, optionally with a
    ``callback`` that also gets each message deserialised (so a node can record and use a topic
    with one subscription). :meth:`publish` publishes a message of the node's own and records it.
    The bag is flushed every ``flush_interval_s`` (what was flushed survives a crash).
    """

    def __init__(self, node: Node, output: str | Path, topics: Iterable[str] | dict = (), depth: int = 1000,
                 flush_interval_s: float = 1.0, compression: str = "zstd"):
        self.node = node
        path, metadata_yaml = bag_file_for(output)
        self.writer = BagWriter(path, compression=compression, metadata_yaml=metadata_yaml)
        self.path = path
        self.depth = int(depth)
        self._lock = threading.Lock()
        self._subscriptions: dict[str, object] = {}
        self._pending: set[str] = set()
        self._types: dict[str, str] = {}
        self._closed = False
        self.dropped_after_close = 0
        items = topics.items() if isinstance(topics, dict) else ((t, None) for t in topics)
        for topic, msg_type in items:
            self.add_topic(topic, msg_type)
        self._discovery_timer = node.create_timer(0.2, self._discover)
        self._flush_timer = node.create_timer(flush_interval_s, self._timed_flush) if flush_interval_s > 0 else None
        self.dropped_after_failure = 0

    # -- topics
    def _name(self, topic: str) -> str:
        return self.node.resolve_topic_name(topic)

    def add_topic(self, topic: str, msg_type=None, qos: QoSProfile | None = None,
                  callback: Callable | None = None) -> None:
        """Record ``topic``; ``msg_type`` a class, ``pkg/msg/Type`` or None (discover from the graph)."""
        name = self._name(topic)
        with self._lock:
            if name in self._subscriptions:
                return
            if msg_type is None:
                self._pending.add(name)
                return
        cls = message_class(msg_type) if isinstance(msg_type, str) else msg_type
        self._subscribe(name, cls, qos, callback)

    def _adapted_qos(self, topic: str) -> QoSProfile:
        infos = self.node.get_publishers_info_by_topic(topic)
        reliable = all(i.qos_profile.reliability == ReliabilityPolicy.RELIABLE for i in infos)
        latched = bool(infos) and all(i.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for i in infos)
        return QoSProfile(
            history=HistoryPolicy.KEEP_LAST, depth=self.depth,
            reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
            durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
        )

    def _subscribe(self, topic: str, cls, qos: QoSProfile | None, callback: Callable | None) -> None:
        type_name = type_name_of(cls)

        def on_message(data: bytes, info) -> None:
            # Only what went into the bag reaches the callback: a node that counts what it used
            # (trainer_node) then agrees with the bag even for a message in flight at close().
            if self._record(topic, type_name, data, info) and callback is not None:
                callback(deserialize_message(data, cls))

        subscription = self.node.create_subscription(cls, topic, on_message, qos or self._adapted_qos(topic), raw=True)
        with self._lock:
            self._subscriptions[topic] = subscription
            self._types[topic] = type_name
            self._pending.discard(topic)

    def _discover(self) -> None:
        if not self._pending or self._closed:
            return
        for name, types in self.node.get_topic_names_and_types():
            if name in self._pending and types and self.node.get_publishers_info_by_topic(name):
                try:
                    self._subscribe(name, message_class(types[0]), None, None)
                except BagError as exc:
                    self.node.get_logger().error(f"recorder: {exc}")
                    self._pending.discard(name)
                else:
                    self.node.get_logger().info(f"recording {name} ({types[0]})")

    def _register(self, topic: str, type_name: str, offered=None) -> None:
        if not self.writer.has_topic(topic):
            if offered is None:
                offered = [i.qos_profile for i in self.node.get_publishers_info_by_topic(topic)]
            self.writer.add_topic(topic, type_name, offered)

    def _record(self, topic: str, type_name: str, data: bytes, info) -> bool:
        """Write one received message; False if the bag was already closed (the message is dropped)."""
        if self._closed:
            self.dropped_after_close += 1
            return False
        info = info or {}
        log_ns = int(info.get("received_timestamp") or 0) or time.time_ns()
        try:
            self._register(topic, type_name)
            self.writer.write(topic, data, log_ns, int(info.get("source_timestamp") or 0) or None,
                              int(info.get("publication_sequence_number") or 0))
        except BagError:
            if self.writer.failed is not None:  # the disk is full: said once, in the node's log (and by close())
                self._report_failure()
                self.dropped_after_failure += 1
                return False
            if not self.writer.closed:
                raise
            self.dropped_after_close += 1
            return False
        return True

    def _report_failure(self) -> None:
        self.node.get_logger().error(f"recorder: {self.writer.failed}; no more messages are recorded",
                                     throttle_duration_sec=3600.0)

    def _timed_flush(self) -> None:
        """The flush timer: a failed flush (full disk) is logged once, not raised in the executor."""
        try:
            self.flush()
        except BagError:
            if self.writer.failed is None:
                raise
            self._report_failure()

    def add_publisher(self, publisher) -> None:
        """Register the topic of one of the node's own publishers (its QoS as the offered profile)."""
        self._register(publisher.topic_name, type_name_of(publisher.msg_type), [publisher.qos_profile])

    def publish(self, publisher, msg) -> None:
        """Publish ``msg`` on ``publisher`` (serialised once) and record it, stamped with the time of sending."""
        data = serialize_message(msg)
        topic = publisher.topic_name
        self._register(topic, type_name_of(msg), [publisher.qos_profile])
        stamp = time.time_ns()
        publisher.publish(data)
        self.writer.write(topic, data, stamp, stamp)

    # -- state and lifetime
    @property
    def counts(self) -> dict[str, int]:
        """Messages recorded per topic (fully qualified names)."""
        return self.writer.counts

    @property
    def topics(self) -> list[str]:
        """Topics subscribed so far."""
        with self._lock:
            return sorted(self._subscriptions)

    def flush(self) -> None:
        self.writer.flush()

    def close(self) -> None:
        """Stop listening and close the bag (every subscribed topic appears, with zero messages if none came). Idempotent."""
        if self._closed:
            return
        self._closed = True
        for timer in (self._discovery_timer, self._flush_timer):
            if timer is not None:
                self.node.destroy_timer(timer)
        with self._lock:
            subscriptions, self._subscriptions = dict(self._subscriptions), {}
        for subscription in subscriptions.values():
            self.node.destroy_subscription(subscription)
        for topic, type_name in self._types.items():
            try:
                self._register(topic, type_name, offered=[])
            except BagError:
                pass
        self.writer.close()


# ------------------------------------------------------------------------------- the node
class RecorderNode(Node):
    """Records the topics of parameter ``topics`` into the bag ``output``; only listens."""

    def __init__(self, **kwargs):
        super().__init__("recorder_node", **kwargs)
        self.add_on_set_parameters_callback(self._validate)
        self.declare_parameter("output", "", ParameterDescriptor(
            description="bag folder (rosbag2 layout: <output>/<name>_0.mcap + metadata.yaml) or a .mcap file; "
                        "empty = bags/recording_<YYYYmmdd_HHMMSS>", read_only=True))
        self.declare_parameter("topics", ["/joint_states", "/tip_pose"], ParameterDescriptor(
            description="topics to record (types discovered from the graph)", read_only=True))
        self.declare_parameter("flush_interval_s", 1.0, ParameterDescriptor(
            description="seconds between flushes of the bag: a kill -9 loses about the messages of the last "
                        "flush_interval_s (plus the executor's lag; at most one 1 MiB chunk); 0 = flush only when a chunk is full",
            read_only=True))
        output = self.get_parameter("output").value or time.strftime("bags/recording_%Y%m%d_%H%M%S")
        self.recorder = BagRecorder(self, output, list(self.get_parameter("topics").value),
                                    flush_interval_s=float(self.get_parameter("flush_interval_s").value))
        self.get_logger().info(f"recording {list(self.get_parameter('topics').value)} to {self.recorder.path}")

    @staticmethod
    def _validate(params) -> SetParametersResult:
        for p in params:
            if p.name == "topics" and (not isinstance(p.value, (list, tuple)) or not p.value or not all(isinstance(t, str) and t for t in p.value)):
                return SetParametersResult(successful=False, reason="topics: must be a non-empty list of topic names")
            if p.name == "flush_interval_s" and not (isinstance(p.value, (int, float)) and not isinstance(p.value, bool)
                                                     and math.isfinite(p.value) and p.value >= 0):
                return SetParametersResult(successful=False, reason=f"flush_interval_s: must be >= 0 s, got {p.value!r}")
            if p.name == "output" and not isinstance(p.value, str):
                return SetParametersResult(successful=False, reason="output: must be a string path")
        return SetParametersResult(successful=True)


def main(args=None) -> None:
    from ctr_sim.ros_common.node_help import exit_if_help

    exit_if_help("recorder_node", __doc__, [("output", "", "bag folder or .mcap file; empty = bags/recording_<time>"),
                 ("topics", ["/joint_states", "/tip_pose"], "topics to record"), ("flush_interval_s", 1.0, "seconds between flushes")], args)
    from ctr_sim.ros_common.dds_defaults import apply_dds_defaults

    apply_dds_defaults()
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    node = None
    executor = SingleThreadedExecutor()
    stop = threading.Event()

    def request_stop(signum, frame):  # noqa: ARG001 - signal handler signature
        stop.set()

    signal.signal(signal.SIGINT, request_stop)
    signal.signal(signal.SIGTERM, request_stop)
    try:
        node = RecorderNode()
        executor.add_node(node)
        while not stop.is_set() and rclpy.ok() and node.recorder.writer.failed is None:  # a full disk ends the recording
            executor.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception as exc:  # noqa: BLE001 - invalid parameters surface as rclpy exceptions
        if node is None:
            print(f"recorder_node: invalid configuration: {exc}", flush=True)
            raise SystemExit(2)
        raise
    finally:
        failed = None
        if node is not None:
            try:
                node.recorder.close()
            except BagError as exc:  # a full disk: one line naming the file, exit code 1, no traceback
                failed = exc
            counts = node.recorder.counts
            print(f"recorder_node: wrote {sum(counts.values())} messages to {node.recorder.path}: {counts}", flush=True)
            node.destroy_node()
        rclpy.try_shutdown()
    if failed is not None:
        print(f"recorder_node: {failed}", file=sys.stderr, flush=True)
        raise SystemExit(1)


if __name__ == "__main__":
    main()
