"""Drop a path goal's request once its waypoints are read: memory stays bounded under oversized goals.

rclpy deserialises an action goal into Python objects before any callback can look at it, and its
server goal handle keeps that request until the result expires (policy_node's ``RESULT_KEEP_S``,
60 s). A refused ``follow_path`` goal of 130 000 poses (10 MB on the wire) thus held about 80 MB of
policy_node each, for a minute: six of them added 444 MB (+280 MB still held 10 s later; issue #34,
``benchmarks/oversized_goal_memory.py``). The pose limit did not bound memory.

policy_node reads what it needs from the request at once (the waypoints into one NumPy array, the
tolerance and time limit), and :func:`release_request` then swaps the handle's request for a copy
without the poses. What remains is the transient cost of one goal being deserialised (the
single-threaded executor takes one at a time), freed when the callback returns.
"""

from __future__ import annotations


def release_request(goal_handle) -> None:
    """Replace ``goal_handle``'s request by a copy of it with an empty ``path.poses`` (the poses dropped).

    rclpy has no public way to let go of a goal's request; its ``ServerGoalHandle`` keeps it in
    ``_goal_request`` (rclpy 7.x, Jazzy), which is what is replaced. A handle without that attribute
    is left alone (the memory test, test_goal_memory.py, would then show the growth again)."""
    request = getattr(goal_handle, "_goal_request", None)
    if request is None or not hasattr(request, "path"):
        return
    light = type(request)()
    for name in request.get_fields_and_field_types():
        if name != "path":
            setattr(light, name, getattr(request, name))
    light.path.header = request.path.header
    goal_handle._goal_request = light
