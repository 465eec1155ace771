"""rosbag2's bag metadata: QoS profiles as it writes them, ``BagMetadata`` (version 9), ``metadata.yaml``.

Hand-written because no kept library writes them: ``mcap`` only stores metadata records and
channel metadata as given strings, and ``mcap_ros2`` writes neither QoS profiles nor rosbag2's
``BagMetadata`` (rosbag2's own C++ ``MetadataIo`` and ``qos`` YAML converters are not on these
machines). The dicts below follow rosbag2 Jazzy's YAML field for field.

Topics are dicts with at least ``topic``, ``type``, ``offered_qos_profiles``, ``type_hash`` and
``count`` (the entries of :func:`ctr_policy.bags.reader.bag_summary`'s ``topics``).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Iterable, Sequence

import yaml

METADATA_VERSION = 9  # rosbag2 BagMetadata version written by Jazzy
ROSBAG2_METADATA_NAME = "rosbag2"  # name of the MCAP metadata record holding BagMetadata


def _duration(value) -> dict:
    """rclpy Duration / nanoseconds / {sec, nsec} -> {sec, nsec}."""
    if isinstance(value, dict):
        return {"sec": int(value["sec"]), "nsec": int(value["nsec"])}
    ns = int(getattr(value, "nanoseconds", value))
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def _policy(value) -> str:
    return str(getattr(value, "name", value)).lower()


def qos_profile_dict(qos) -> dict:
    """A QoS profile (rclpy QoSProfile, or a dict with the same keys) as rosbag2 (metadata v9) writes it."""
    get = qos.get if isinstance(qos, dict) else lambda key, default=None: getattr(qos, key, default)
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


def parse_qos_profiles(text: str) -> list:
    """``offered_qos_profiles`` channel metadata back as a list; ``[]`` when empty or not a YAML list."""
    try:
        profiles = yaml.safe_load(text) if text else []
    except yaml.YAMLError:
        return []
    return profiles if isinstance(profiles, list) else []


def default_ros_distro() -> str:
    return os.environ.get("ROS_DISTRO") or "jazzy"


def rosbag2_metadata(topics: Sequence[dict], start_ns: int | None, end_ns: int, file_names: Sequence[str],
                     ros_distro: str | None = None, file_stats: Sequence[tuple] | None = None) -> dict:
    """rosbag2's ``BagMetadata`` (version 9) as a dict.

    ``topics``: topic dicts (see the module docstring); ``start_ns`` None when no message was
    written; ``file_stats``: ``(start_ns or None, end_ns, count)`` per file (default: one file
    holding everything)."""
    total = sum(int(t["count"]) for t in topics)
    if file_stats is None:
        file_stats = [(start_ns, end_ns, total)] * len(file_names)

    def span(start, end) -> tuple[dict, dict]:
        return ({"nanoseconds_since_epoch": start or 0},
                {"nanoseconds": max(end - start, 0) if start is not None else 0})

    starting_time, duration = span(start_ns, end_ns)
    files = []
    for name, (f_start, f_end, f_count) in zip(file_names, file_stats):
        f_starting, f_duration = span(f_start, f_end)
        files.append({"path": name, "starting_time": f_starting, "duration": f_duration, "message_count": int(f_count)})
    return {
        "version": METADATA_VERSION,
        "storage_identifier": "mcap",
        "duration": duration,
        "starting_time": starting_time,
        "message_count": total,
        "topics_with_message_count": [
            {
                "topic_metadata": {
                    "name": t["topic"],
                    "type": t["type"],
                    "serialization_format": "cdr",
                    "offered_qos_profiles": list(t["offered_qos_profiles"]),
                    "type_description_hash": t["type_hash"],
                },
                "message_count": int(t["count"]),
            }
            for t in topics
        ],
        "compression_format": "",
        "compression_mode": "",
        "relative_file_paths": list(file_names),
        "files": files,
        "custom_data": {},
        "ros_distro": ros_distro or default_ros_distro(),
    }


def metadata_record(meta: dict) -> dict[str, str]:
    """The fields of the ``rosbag2`` MCAP metadata record that rosbag2_storage_mcap writes on close."""
    return {"serialized_metadata": yaml.safe_dump(meta, sort_keys=False), "ROS_DISTRO": meta["ros_distro"]}


def write_metadata_yaml(folder: str | Path, meta: dict) -> Path:
    """Write (atomically) a bag folder's ``metadata.yaml``, the file ``ros2 bag info <folder>`` opens."""
    path = Path(folder) / "metadata.yaml"
    tmp = path.with_name("metadata.yaml.tmp")
    tmp.write_text(yaml.safe_dump({"rosbag2_bagfile_information": meta}, sort_keys=False))
    os.replace(tmp, path)
    return path
