"""TF frame names of the robot (the one home of them): the base, the tip and the RViz goal plane.

Several robots on one graph: every node takes a ``frame_prefix`` parameter (default empty), the
``robot_state_publisher`` convention: the frames become ``<prefix>ctr_base``, ``<prefix>ctr_tip``,
``<prefix>ctr_goal_plane`` (e.g. ``robot1/ctr_base`` with ``frame_prefix:=robot1/``), so two robots
on one ``/tf`` keep their trees apart under one shared ``world``.
"""

BASE_FRAME = "ctr_base"  # z along the insertion axis, origin at the tube exit
TIP_FRAME = "ctr_tip"  # the innermost tube's tip
GOAL_PLANE_FRAME = "ctr_goal_plane"  # base frame shifted along z to the goal height: RViz's fixed frame for 2-D goal tools


def frame_prefix_problem(prefix: str) -> str | None:
    """Why ``prefix`` cannot prefix frame names (``frame_prefix`` parameter), or None."""
    if prefix and (prefix.startswith("/") or any(c.isspace() for c in prefix)):
        return f"frame_prefix: must not start with '/' or contain white space (tf2 frame ids), got {prefix!r}"
    return None


def prefixed(prefix: str, frame: str) -> str:
    """``frame`` with the robot's ``frame_prefix`` (``robot1/`` + ``ctr_base``)."""
    return f"{prefix}{frame}"


ACCEPTED_FRAMES = (BASE_FRAME, "")
"""The frames a goal or path may be given in (the one list of them): ``ctr_base``, or empty, which
means ``ctr_base``. policy_node transforms other frames into ``ctr_base`` before it checks them."""


def is_base_frame(frame_id: str, prefixed: bool = False) -> bool:
    """Whether ``frame_id`` is one of :data:`ACCEPTED_FRAMES`; with ``prefixed`` also a robot's
    prefixed base frame (``<frame_prefix>ctr_base``, as the driver of one robot of several names
    its goals; trainer_node's check of ``sample_goal`` answers)."""
    return frame_id in ACCEPTED_FRAMES or (prefixed and frame_id.endswith(BASE_FRAME))
