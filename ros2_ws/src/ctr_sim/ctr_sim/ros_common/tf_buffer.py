"""A small tf2 buffer: transforms from ``/tf`` and ``/tf_static``, looked up between any two frames at a stamp.

tf2_ros (its ``Buffer`` and ``TransformListener``) has no wheel for this environment (only the
message package tf2_msgs, built from ``vendor/tf2_msgs``), so this module implements the part of
it the nodes need, with tf2's semantics:

- a tree of frames, each with one parent; a new parent for a frame replaces the old one;
- static transforms (``/tf_static``) hold at every time; dynamic ones (``/tf``) are kept for
  ``cache_s`` seconds and interpolated between the two samples around the stamp (linear in the
  translation, spherical in the rotation);
- a lookup at stamp 0 means "the latest time every edge of the chain has" (tf2's ``Time()``);
- a stamp outside a dynamic edge's samples is an extrapolation and refused, as tf2 does.

:class:`TransformBuffer` is ROS-free (4x4 NumPy matrices, seconds); :class:`TfListener` fills it
from a node's subscriptions. Every failure is a :class:`TransformError` whose message names the
frames and why (unknown frame, frames not connected, stamp outside the data).
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass, field

import numpy as np


class TransformError(LookupError):
    """No transform between two frames at the requested stamp; the message says why."""


def short_name(name: str, limit: int = 60) -> str:
    """``repr`` of a frame name, cut to ``limit`` characters (a huge or hostile name is not echoed in full)."""
    return repr(name) if len(name) <= limit else repr(name[:limit]) + f"... ({len(name)} characters)"


def _names(names, limit: int = 12) -> str:
    shown = ", ".join(n if len(n) <= 60 else short_name(n) for n in names[:limit])
    return (shown + f", ... ({len(names) - limit} more)") if len(names) > limit else (shown or "none")


def quaternion_matrix(xyzw) -> np.ndarray:
    """3x3 rotation matrix of a quaternion (x, y, z, w); normalised first (ValueError when zero)."""
    x, y, z, w = (float(v) for v in xyzw)
    n = math.sqrt(x * x + y * y + z * z + w * w)
    if not (n > 0.0 and math.isfinite(n)):
        raise ValueError(f"rotation: not a quaternion, got {(x, y, z, w)!r}")
    x, y, z, w = x / n, y / n, z / n, w / n
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def slerp(q0, q1, u: float) -> np.ndarray:
    """Spherical interpolation between unit quaternions (x, y, z, w) at fraction ``u`` in [0, 1]."""
    q0, q1 = np.asarray(q0, float), np.asarray(q1, float)
    dot = float(np.dot(q0, q1))
    if dot < 0.0:  # the shorter way round
        q1, dot = -q1, -dot
    if dot > 0.9995:
        q = q0 + u * (q1 - q0)
        return q / np.linalg.norm(q)
    theta = math.acos(min(1.0, dot))
    s = math.sin(theta)
    return (math.sin((1 - u) * theta) * q0 + math.sin(u * theta) * q1) / s


def matrix(translation, xyzw) -> np.ndarray:
    """4x4 transform from a translation (m) and a quaternion (x, y, z, w)."""
    t = np.eye(4)
    t[:3, :3] = quaternion_matrix(xyzw)
    t[:3, 3] = [float(v) for v in translation]
    return t


@dataclass
class _Edge:
    parent: str
    static: bool
    times: list = field(default_factory=list)  # s, ascending (dynamic edges)
    samples: list = field(default_factory=list)  # (translation (3,), quaternion (4,)) per time


class TransformBuffer:
    """The frame tree of ``/tf`` and ``/tf_static`` (see the module docstring)."""

    def __init__(self, cache_s: float = 10.0):
        self.cache_s = float(cache_s)
        self._edges: dict[str, _Edge] = {}

    def frames(self) -> list[str]:
        """Every frame heard of (children and parents), sorted."""
        names = set(self._edges)
        names.update(e.parent for e in self._edges.values())
        return sorted(names)

    def set_transform(self, parent: str, child: str, stamp_s: float, translation, xyzw, static: bool = False) -> None:
        """Store ``child`` expressed in ``parent`` at ``stamp_s`` (s). Raises ValueError for bad input."""
        if not parent or not child or parent == child:
            raise ValueError(f"frame ids: parent and child must be two non-empty names, got {parent!r} -> {child!r}")
        values = [float(v) for v in translation] + [float(v) for v in xyzw]
        if not all(math.isfinite(v) for v in values):
            raise ValueError(f"transform {parent} -> {child}: non-finite value in {values!r}")
        q = np.asarray(values[3:], float)
        q = q / np.linalg.norm(q) if np.linalg.norm(q) > 0 else None
        if q is None:
            raise ValueError(f"transform {parent} -> {child}: zero quaternion")
        sample = (np.asarray(values[:3], float), q)
        edge = self._edges.get(child)
        if edge is None or edge.parent != parent or edge.static != static:
            edge = self._edges[child] = _Edge(parent, static)
        if static:
            edge.times, edge.samples = [0.0], [sample]
            return
        stamp_s = float(stamp_s)
        i = bisect.bisect_right(edge.times, stamp_s)
        if i > 0 and edge.times[i - 1] == stamp_s:
            edge.samples[i - 1] = sample
        else:
            edge.times.insert(i, stamp_s)
            edge.samples.insert(i, sample)
        cut = bisect.bisect_left(edge.times, edge.times[-1] - self.cache_s)
        if cut:
            del edge.times[:cut], edge.samples[:cut]

    def _chain(self, frame: str) -> list[str]:
        chain = [frame]
        while chain[-1] in self._edges:
            parent = self._edges[chain[-1]].parent
            if parent in chain:  # a loop in the data: stop there
                break
            chain.append(parent)
        return chain

    def _edge_matrix(self, child: str, stamp_s: float, target: str, source: str) -> np.ndarray:
        edge = self._edges[child]
        if edge.static:
            translation, q = edge.samples[0]
            return matrix(translation, q)
        times = edge.times
        if stamp_s == 0.0 or (len(times) == 1 and stamp_s == times[0]):
            translation, q = edge.samples[-1] if stamp_s == 0.0 else edge.samples[0]
            return matrix(translation, q)
        if stamp_s < times[0] or stamp_s > times[-1]:
            side = "past" if stamp_s < times[0] else "future"
            raise TransformError(
                f"no transform from {short_name(source)} to {short_name(target)} at stamp {stamp_s:.6f} s: extrapolation into the {side} "
                f"(the edge {edge.parent} -> {child} has data from {times[0]:.6f} to {times[-1]:.6f} s; stamp 0 takes the latest)")
        i = bisect.bisect_left(times, stamp_s)
        if times[i] == stamp_s:
            translation, q = edge.samples[i]
            return matrix(translation, q)
        (t0, (p0, q0)), (t1, (p1, q1)) = (times[i - 1], edge.samples[i - 1]), (times[i], edge.samples[i])
        u = (stamp_s - t0) / (t1 - t0)
        return matrix(p0 + u * (p1 - p0), slerp(q0, q1, u))

    def lookup(self, target: str, source: str, stamp_s: float = 0.0) -> np.ndarray:
        """4x4 matrix taking coordinates in ``source`` to ``target`` at ``stamp_s`` (0: the latest).

        tf2's ``lookup_transform(target, source, time)``: ``p_target = M @ p_source``.
        """
        if target == source:
            return np.eye(4)
        known = set(self.frames())
        for name in (source, target):
            if name not in known:
                raise TransformError(f"no transform from {short_name(source)} to {short_name(target)}: frame {short_name(name)} "
                                     f"is unknown (frames heard: {_names(sorted(known))})")
        up_source, up_target = self._chain(source), self._chain(target)
        common = next((f for f in up_source if f in up_target), None)
        if common is None:
            raise TransformError(f"no transform from {short_name(source)} to {short_name(target)}: the frames are not connected "
                                 f"({short_name(source)} is under {short_name(up_source[-1])}, {short_name(target)} under "
                                 f"{short_name(up_target[-1])})")
        edges = up_source[:up_source.index(common)] + up_target[:up_target.index(common)]
        if stamp_s == 0.0:  # tf2's Time(): the latest time all dynamic edges of the chain have
            latest = [self._edges[c].times[-1] for c in edges if not self._edges[c].static]
            stamp_s = min(latest) if latest else 0.0

        def to_common(chain):
            m = np.eye(4)
            for child in chain[:chain.index(common)]:
                m = self._edge_matrix(child, stamp_s, target, source) @ m
            return m
        return np.linalg.inv(to_common(up_target)) @ to_common(up_source)

    def transform_points(self, target: str, source: str, points_m, stamp_s: float = 0.0) -> np.ndarray:
        """Points (k, 3) or (3,) in ``source`` expressed in ``target`` at ``stamp_s``."""
        m = self.lookup(target, source, stamp_s)
        p = np.asarray(points_m, dtype=float)
        return p @ m[:3, :3].T + m[:3, 3]


class TfListener:
    """Fills a :class:`TransformBuffer` from ``/tf`` and ``/tf_static`` (tf2_ros.TransformListener's QoS).

    A malformed transform is skipped and counted (``ignored``); the last reason is ``last_problem``.
    """

    def __init__(self, node, buffer: TransformBuffer | None = None):
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
        from tf2_msgs.msg import TFMessage

        self.buffer = buffer if buffer is not None else TransformBuffer()
        self.ignored, self.last_problem = 0, ""
        self.first_heard_s: float | None = None  # time.monotonic() of the first message (a young listener may lack latched ones)
        node.create_subscription(TFMessage, "/tf", lambda m: self._on_tf(m, False), QoSProfile(depth=100))
        static_qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
        node.create_subscription(TFMessage, "/tf_static", lambda m: self._on_tf(m, True), static_qos)

    def _on_tf(self, msg, static: bool) -> None:
        if self.first_heard_s is None:
            import time

            self.first_heard_s = time.monotonic()
        for tr in msg.transforms:
            t, r = tr.transform.translation, tr.transform.rotation
            try:
                self.buffer.set_transform(tr.header.frame_id, tr.child_frame_id, tr.header.stamp.sec + tr.header.stamp.nanosec * 1e-9,
                                          (t.x, t.y, t.z), (r.x, r.y, r.z, r.w), static=static)
            except ValueError as exc:
                self.ignored += 1
                self.last_problem = str(exc)
