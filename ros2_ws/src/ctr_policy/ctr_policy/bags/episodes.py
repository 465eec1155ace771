"""Episodes for the replay buffer from bags recorded by ``trainer_node``, every message validated.

Hand-written: this is the project's own rule for what an episode is (trainer_node's order of
events) and what a valid one holds; reading and decoding are :func:`ctr_policy.bags.reader.read_messages`
(mcap + mcap_ros2), joint parsing is :func:`ctr_sim.ros_common.ros_conversions.joints_from_joint_state`
(shared with the nodes; needs the ROS message packages, so :func:`episodes_from_bags` runs in a
sourced ROS environment).
"""

from __future__ import annotations

from pathlib import Path
from typing import Iterable, Sequence

import numpy as np

from ctr_policy.bags.errors import BagError
from ctr_policy.bags.msgdefs import normalize_type_name
from ctr_policy.bags.reader import bag_summary, read_messages

TRAINER_TOPICS = ("/joint_states", "/tip_pose", "/trainer/goal", "/goal", "/joint_delta", "/training_step")
GOAL_TOPICS = ("/trainer/goal", "/goal")  # trainer_node's goal topic; /goal in bags recorded before it moved
TRAINER_TYPES = {"/joint_states": "sensor_msgs/msg/JointState", "/tip_pose": "geometry_msgs/msg/PoseStamped",
                 "/trainer/goal": "geometry_msgs/msg/PointStamped", "/goal": "geometry_msgs/msg/PointStamped",
                 "/joint_delta": "ctr_interfaces/msg/JointDelta", "/training_step": "ctr_interfaces/msg/TrainingStep"}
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
    from ctr_sim.ros_common.ros_conversions import joints_from_joint_state

    try:
        alpha, beta = joints_from_joint_state(msg, n_tubes)
    except ValueError as exc:  # "name: joint ... missing ..." or "position: ... entries for ... names"
        field = str(exc).partition(":")[0]
        robot = f" (not a {n_tubes}-tube robot)" if field == "name" else ""
        raise _Bad(f"joint_states.{field}", f"joint_states.{exc}{robot}") from None
    _finite(np.concatenate([alpha, beta]), "joint_states.position")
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
    resulted. Observations are :func:`ctr_sim.core.mdp.joint_observation` of those states (Eq. 2); actions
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
    from ctr_sim.core.mdp import joint_observation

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
        reasons = format_skipped({"skipped": skipped, "examples": examples}) or "no episode recorded"
        raise BagError(f"no usable episode of {episode_steps} steps in {files} bag file(s): {reasons}")
    return tuple(np.stack(out[k]).astype(np.float32) for k in ("obs", "ach", "goal", "act"))  # type: ignore[return-value]


def format_skipped(report: dict) -> str:
    """One line per skip reason of an :func:`episodes_from_bags` report: count and the first example."""
    return "; ".join(f"{count} x {report['examples'][key]}" for key, count in report.get("skipped", {}).items())

