"""ROS 2 type names, the ``ros2msg`` schema text and the type hash of a message type.

Hand-written because no kept library does it: ``mcap_ros2`` only *parses* a finished definition
(``mcap_ros2.writer.Writer.register_msgdef`` takes the text; its decoder reads it), and what builds
the text in ROS (rosbag2_storage_mcap's C++ ``MessageDefinitionCache``) is not on these machines.
:func:`message_definition` concatenates the installed ``share/<pkg>/msg/*.msg`` files the way that
cache does; :func:`type_hash` reads ``RIHS01_...`` from the installed type description ``.json``.
Imports without rclpy.
"""

from __future__ import annotations

import functools
import json
import os
import re
from pathlib import Path

from ctr_policy.bags.errors import BagError

SEPARATOR = "=" * 80 + "\n"
PRIMITIVE_TYPES = frozenset(
    "bool byte char float32 float64 int8 uint8 int16 uint16 int32 uint32 int64 uint64 string wstring".split()
)
_FIELD_TYPE = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+")
_TYPE_NAME = re.compile(r"^([a-zA-Z][a-zA-Z0-9_]*)/(?:(msg|srv|action)/)?([a-zA-Z][a-zA-Z0-9_]*)$")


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
    return "/".join(_split_type(type_name))


def interface_file(type_name: str, extension: str = ".msg") -> Path:
    """The installed ``share/<pkg>/msg/<Type><extension>`` of ``type_name`` (first ament prefix that has it)."""
    package, kind, name = _split_type(type_name)
    prefixes = [p for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    for prefix in prefixes:
        candidate = Path(prefix) / "share" / package / kind / f"{name}{extension}"
        if candidate.is_file():
            return candidate
    raise BagError(
        f"type {type_name!r}: no {kind}/{name}{extension} in share/{package} of AMENT_PREFIX_PATH "
        f"({os.environ.get('AMENT_PREFIX_PATH', '<unset>')!r}); source scripts/env.sh"
    )


def _dependencies(text: str, package: str) -> list[str]:
    types = {m.group(1) for m in _FIELD_TYPE.finditer(text)} - PRIMITIVE_TYPES
    return sorted(t if "/" in t else f"{package}/{t}" for t in types)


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
        text = interface_file(name).read_text()
        for dep in _dependencies(text, _split_type(name)[0]):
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
    hashes = {e.get("type_name"): e.get("hash_string", "") for e in data.get("type_hashes", []) if isinstance(e, dict)}
    return str(hashes.get(full, ""))
