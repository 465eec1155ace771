"""DDS discovery kept on this machine unless the user asks otherwise (the node executables' default).

Fast DDS multicasts discovery on every interface when ``ROS_AUTOMATIC_DISCOVERY_RANGE`` is unset
(ROS 2 Jazzy's default range is SUBNET). The nodes of this project call
:func:`apply_local_discovery_default` before ``rclpy.init``: with neither
``ROS_AUTOMATIC_DISCOVERY_RANGE`` nor the older ``ROS_LOCALHOST_ONLY`` set, the range becomes
``LOCALHOST``. Any explicit value (``SUBNET``, ``SYSTEM_DEFAULT``, ``OFF``, or
``ROS_LOCALHOST_ONLY=0``) is left as it is, so a multi-machine setup only has to say so
(see docs/security.md).
"""

from __future__ import annotations

import os

RANGE_VARIABLE = "ROS_AUTOMATIC_DISCOVERY_RANGE"
LEGACY_VARIABLE = "ROS_LOCALHOST_ONLY"


def apply_local_discovery_default(environ=None) -> str:
    """Set ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` in ``environ`` (default ``os.environ``)
    unless the user chose a range; returns the range in effect as a short description."""
    env = os.environ if environ is None else environ
    if env.get(RANGE_VARIABLE, "").strip():
        return f"{env[RANGE_VARIABLE]} (from {RANGE_VARIABLE})"
    if env.get(LEGACY_VARIABLE, "").strip():
        return f"{LEGACY_VARIABLE}={env[LEGACY_VARIABLE]} (user setting)"
    env[RANGE_VARIABLE] = "LOCALHOST"
    return f"LOCALHOST (default; set {RANGE_VARIABLE} to change)"
