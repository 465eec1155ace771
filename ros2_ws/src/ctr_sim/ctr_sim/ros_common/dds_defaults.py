"""DDS defaults of the node executables: discovery kept on this machine, and Fast DDS's library
settings, unless the user asks otherwise.

Fast DDS multicasts discovery on every interface when ``ROS_AUTOMATIC_DISCOVERY_RANGE`` is unset
(ROS 2 Jazzy's default range is SUBNET). The nodes of this project call
:func:`apply_local_discovery_default` before ``rclpy.init``: with neither
``ROS_AUTOMATIC_DISCOVERY_RANGE`` nor the older ``ROS_LOCALHOST_ONLY`` set, the range becomes
``LOCALHOST``. Any explicit value (``SUBNET``, ``SYSTEM_DEFAULT``, ``OFF``, or
``ROS_LOCALHOST_ONLY=0``) is left as it is, so a multi-machine setup only has to say so
(see docs/security.md).

:func:`apply_fastdds_profile_default` points Fast DDS at ``fastdds_profile.xml`` beside this module
(intra-process delivery off) when the user names no profile file of their own. Within one process
Fast DDS's intra-process delivery has no flow control: a burst of 7000 requests to an in-process
service that keeps all (5000 samples of history) got 6400 answers, the rest lost without a word;
with the profile all 7000 were answered (docs/faults.md section 4). Processes that talk only to
other processes are not affected. :func:`apply_dds_defaults` applies both, before ``rclpy.init``.
"""

from __future__ import annotations

import os
from pathlib import Path

RANGE_VARIABLE = "ROS_AUTOMATIC_DISCOVERY_RANGE"
LEGACY_VARIABLE = "ROS_LOCALHOST_ONLY"
# Fast DDS 2.x (Jazzy's) reads the first; 3.x reads the second. Either set by the user is left alone.
PROFILE_VARIABLES = ("FASTRTPS_DEFAULT_PROFILES_FILE", "FASTDDS_DEFAULT_PROFILES_FILE")
WORKING_DIR_PROFILES = ("DEFAULT_FASTRTPS_PROFILES.xml", "DEFAULT_FASTDDS_PROFILES.xml")  # Fast DDS loads these unasked
PROFILE_FILE = Path(__file__).with_name("fastdds_profile.xml")
FASTDDS_RMWS = ("", "rmw_fastrtps_cpp", "rmw_fastrtps_dynamic_cpp")  # "": Jazzy's default RMW is Fast DDS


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


def apply_fastdds_profile_default(environ=None, working_dir: Path | None = None) -> str:
    """Set ``FASTRTPS_DEFAULT_PROFILES_FILE`` to :data:`PROFILE_FILE` in ``environ`` (default
    ``os.environ``) unless the RMW is not Fast DDS or the user has a profile file (named by either
    variable, or Fast DDS's default file in ``working_dir``, default the current directory); returns
    the profile in effect as a short description."""
    env = os.environ if environ is None else environ
    rmw = env.get("RMW_IMPLEMENTATION", "").strip()
    if rmw not in FASTDDS_RMWS:
        return f"none ({rmw} is not Fast DDS)"
    for variable in PROFILE_VARIABLES:
        if env.get(variable, "").strip():
            return f"{env[variable]} (from {variable})"
    folder = Path.cwd() if working_dir is None else Path(working_dir)
    for name in WORKING_DIR_PROFILES:
        if (folder / name).is_file():
            return f"{folder / name} (Fast DDS's default file in the working directory)"
    env[PROFILE_VARIABLES[0]] = str(PROFILE_FILE)
    return f"{PROFILE_FILE.name} (default: intra-process delivery off; set {PROFILE_VARIABLES[0]} to change)"


def apply_dds_defaults(environ=None) -> str:
    """Both defaults (:func:`apply_local_discovery_default`, :func:`apply_fastdds_profile_default`),
    before ``rclpy.init``; returns what is in effect, for the node's start-up log."""
    discovery = apply_local_discovery_default(environ)
    profile = apply_fastdds_profile_default(environ)
    return f"discovery range {discovery}; Fast DDS profile {profile}"
