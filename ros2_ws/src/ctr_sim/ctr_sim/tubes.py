"""Tube sets of a concentric tube robot: the paper's Table 1 presets and YAML files.

Tube 1 is the innermost (and longest) tube, tube n the outermost, as in Iyengar et al. (2020),
Fig. 2. Every length is in metres and every curvature in 1/m.

A tube is straight for ``straight_length_m`` from its base and then curved with constant
curvature ``curvature_per_m`` up to its tip. The paper's Table 1 tubes are curved along their
whole length (``straight_length_m == 0``).
"""

from __future__ import annotations

import math
import numbers
import os
import stat
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Sequence

import yaml


MAX_TUBES = 10  # the paper uses 2 to 4; each tube is a section of Eq. 11 and two joints
MAX_TUBE_FILE_BYTES = 64 << 10  # a tube file is a few hundred bytes; never read (or YAML-parse) more than 64 KiB


class TubeSetError(ValueError):
    """A tube set that the kinematics cannot use; the message names the offending field."""


@dataclass(frozen=True)
class Tube:
    """One pre-curved super-elastic tube.

    Attributes:
        length_m: overall length L_i of the tube in metres (Table 1, "Overall length").
        curvature_per_m: constant pre-curvature kappa_i of the curved part in 1/m (Table 1).
        straight_length_m: length of the straight part at the base of the tube, in metres.
        name: a human-readable label.
        outer_diameter_m: outer diameter in metres, for display only (markers); 0 = not given.
            Table 1 gives none, and the dominant-stiffness kinematics does not use it.
    """

    length_m: float
    curvature_per_m: float
    straight_length_m: float = 0.0
    name: str = ""
    outer_diameter_m: float = 0.0

    @property
    def curved_length_m(self) -> float:
        """Length of the curved (distal) part of the tube in metres."""
        return self.length_m - self.straight_length_m


@dataclass(frozen=True)
class TubeSet:
    """An ordered set of tubes, index 0 = tube 1 = innermost."""

    tubes: tuple[Tube, ...]

    def __post_init__(self) -> None:
        validate_tubes(self.tubes)

    @property
    def n_tubes(self) -> int:
        """Number of tubes n."""
        return len(self.tubes)

    @property
    def lengths_m(self) -> tuple[float, ...]:
        """Overall lengths L_1..L_n in metres."""
        return tuple(t.length_m for t in self.tubes)

    @property
    def curvatures_per_m(self) -> tuple[float, ...]:
        """Curvatures kappa_1..kappa_n in 1/m."""
        return tuple(t.curvature_per_m for t in self.tubes)

    @property
    def straight_lengths_m(self) -> tuple[float, ...]:
        """Straight lengths at the tube bases in metres."""
        return tuple(t.straight_length_m for t in self.tubes)

    @property
    def fully_curved(self) -> bool:
        """True when no tube has a straight part (the Table 1 case)."""
        return all(t.straight_length_m == 0.0 for t in self.tubes)

    def to_dict(self) -> dict[str, Any]:
        """A plain, YAML/JSON-serialisable description (the inverse of :func:`tubes_from_dict`)."""
        return {
            "tubes": [
                {
                    "name": t.name,
                    "length_m": t.length_m,
                    "curvature_per_m": t.curvature_per_m,
                    "straight_length_m": t.straight_length_m,
                    **({"outer_diameter_m": t.outer_diameter_m} if t.outer_diameter_m > 0.0 else {}),
                }
                for t in self.tubes
            ]
        }

    def kinematic_dict(self) -> dict[str, Any]:
        """:meth:`to_dict` without the display-only fields: what two robots must share to share a policy."""
        return {"tubes": [{k: v for k, v in t.items() if k != "outer_diameter_m"} for t in self.to_dict()["tubes"]]}


# Table 1 of Iyengar et al. (2020): curvature (1/m) and overall length (m), innermost first.
_TABLE1_CURVATURE_PER_M = (16.0, 9.0, 4.0, 2.0)
_TABLE1_LENGTH_M = (0.150, 0.100, 0.070, 0.020)


def paper_tubes(n: int) -> TubeSet:
    """The Table 1 tube set of the paper for ``n`` = 2, 3 or 4 tubes (the first n columns)."""
    if n not in (2, 3, 4):
        raise TubeSetError(f"n_tubes: the paper's Table 1 presets exist for 2, 3 and 4 tubes, got {n!r}")
    return TubeSet(
        tuple(
            Tube(length_m=_TABLE1_LENGTH_M[i], curvature_per_m=_TABLE1_CURVATURE_PER_M[i], name=f"tube_{i + 1}")
            for i in range(n)
        )
    )


def validate_tubes(tubes: Sequence[Tube]) -> None:
    """Raise :class:`TubeSetError` naming the field when ``tubes`` is not a usable tube set.

    Requirements: 1 to :data:`MAX_TUBES` tubes; finite lengths and curvatures; length > 0;
    0 <= straight length <= length; curvature >= 0; lengths non-increasing from the innermost
    tube outwards (otherwise the tip ordering of Eq. 5 cannot hold for every base position).
    """
    if len(tubes) < 1:
        raise TubeSetError("tubes: at least one tube is required")
    if len(tubes) > MAX_TUBES:
        raise TubeSetError(f"tubes: {len(tubes)} tubes is more than the limit of {MAX_TUBES}")
    for i, t in enumerate(tubes):
        where = f"tubes[{i}]"
        for field in ("length_m", "curvature_per_m", "straight_length_m", "outer_diameter_m"):
            value = getattr(t, field)
            if not isinstance(value, (int, float)) or isinstance(value, bool) or not math.isfinite(value):
                raise TubeSetError(f"{where}.{field}: must be a finite number, got {value!r}")
        if t.length_m <= 0.0:
            raise TubeSetError(f"{where}.length_m: must be > 0 m, got {t.length_m!r}")
        if t.curvature_per_m < 0.0:
            raise TubeSetError(f"{where}.curvature_per_m: must be >= 0 1/m, got {t.curvature_per_m!r}")
        if not 0.0 <= t.straight_length_m <= t.length_m:
            raise TubeSetError(
                f"{where}.straight_length_m: must lie in [0, length_m={t.length_m}] m, got {t.straight_length_m!r}"
            )
        if t.outer_diameter_m < 0.0:
            raise TubeSetError(f"{where}.outer_diameter_m: must be >= 0 m (0 = not given), got {t.outer_diameter_m!r}")
        if i > 0 and 0.0 < t.outer_diameter_m <= tubes[i - 1].outer_diameter_m:
            raise TubeSetError(
                f"{where}.outer_diameter_m: tube {i + 1} ({t.outer_diameter_m} m) must be wider than the tube inside it "
                f"({tubes[i - 1].outer_diameter_m} m)"
            )
        if i > 0 and t.length_m > tubes[i - 1].length_m:
            raise TubeSetError(
                f"{where}.length_m: tube {i + 1} ({t.length_m} m) is longer than the tube inside it "
                f"({tubes[i - 1].length_m} m); lengths must not increase from the innermost tube outwards"
            )


def scaled_tubes(tubes: TubeSet, curvature_scale: float | Sequence[float] = 1.0,
                 length_offset_m: float | Sequence[float] = 0.0, only_tube: int | None = None) -> TubeSet:
    """A perturbed tube set (a model-mismatched plant): curvatures times ``curvature_scale`` and
    lengths plus ``length_offset_m`` (m).

    Each of the two is one value for every tube or a sequence of one value per tube (innermost
    first); ``only_tube`` (an index) applies the curvature scale to that tube alone. Straight
    lengths, names and diameters are kept. The result is validated like any tube set
    (:class:`TubeSetError` naming the field, e.g. when an offset makes a tube longer than the tube
    inside it). Used by the robustness evaluation and by training-time domain randomisation
    (:mod:`ctr_sim.randomization`)."""
    n = tubes.n_tubes
    scales = [float(curvature_scale)] * n if isinstance(curvature_scale, numbers.Real) else [float(s) for s in curvature_scale]
    offsets = [float(length_offset_m)] * n if isinstance(length_offset_m, numbers.Real) else [float(d) for d in length_offset_m]
    if len(scales) != n or len(offsets) != n:
        raise TubeSetError(f"scaled_tubes: expected one curvature scale and one length offset per tube ({n}), "
                           f"got {len(scales)} and {len(offsets)}")
    out = []
    for i, t in enumerate(tubes.tubes):
        scale = scales[i] if only_tube is None or only_tube == i else 1.0
        out.append(replace(t, curvature_per_m=t.curvature_per_m * scale, length_m=t.length_m + offsets[i]))
    return TubeSet(tuple(out))


def tubes_from_dict(data: Any, source: str = "tube set") -> TubeSet:
    """Build a validated :class:`TubeSet` from ``{"tubes": [{length_m, curvature_per_m, ...}, ...]}``."""
    if not isinstance(data, dict) or "tubes" not in data:
        raise TubeSetError(f"{source}: expected a mapping with a 'tubes' list")
    raw = data["tubes"]
    if not isinstance(raw, list) or not raw:
        raise TubeSetError(f"{source}: 'tubes' must be a non-empty list, innermost tube first")
    if len(raw) > MAX_TUBES:
        raise TubeSetError(f"{source}: tubes: {len(raw)} tubes is more than the limit of {MAX_TUBES}")
    tubes = []
    allowed = {"name", "length_m", "curvature_per_m", "straight_length_m", "outer_diameter_m"}
    for i, entry in enumerate(raw):
        if not isinstance(entry, dict):
            raise TubeSetError(f"{source}: tubes[{i}] must be a mapping")
        unknown = set(entry) - allowed
        if unknown:
            raise TubeSetError(f"{source}: tubes[{i}] has unknown field(s) {sorted(unknown)}; allowed: {sorted(allowed)}")
        for field in ("length_m", "curvature_per_m"):
            if field not in entry:
                raise TubeSetError(f"{source}: tubes[{i}].{field} is missing")
        try:
            tube = Tube(
                length_m=entry["length_m"],
                curvature_per_m=entry["curvature_per_m"],
                straight_length_m=entry.get("straight_length_m", 0.0),
                name=str(entry.get("name", f"tube_{i + 1}")),
                outer_diameter_m=entry.get("outer_diameter_m", 0.0),
            )
        except TypeError as exc:  # pragma: no cover - dataclass signature errors
            raise TubeSetError(f"{source}: tubes[{i}]: {exc}") from exc
        tubes.append(tube)
    try:
        return TubeSet(tuple(tubes))
    except TubeSetError as exc:
        raise TubeSetError(f"{source}: {exc}") from exc


def load_tubes_yaml(path: str | Path) -> TubeSet:
    """Load and validate a tube set from a YAML file (see ``config/*.yaml`` for the format).

    Only regular files of at most :data:`MAX_TUBE_FILE_BYTES` are read (``/dev/zero``, a FIFO or a
    huge file is refused at once instead of being read until memory runs out).
    """
    path = Path(path)
    name = repr(str(path)) if len(str(path)) <= 200 else repr(str(path)[:200]) + "..."
    try:
        # O_NONBLOCK: opening a FIFO without a writer must not block; no effect on regular files.
        with os.fdopen(os.open(path, os.O_RDONLY | os.O_NONBLOCK), "rb") as f:
            info = os.fstat(f.fileno())
            if not stat.S_ISREG(info.st_mode):
                raise TubeSetError(f"tube file {name}: not a regular file")
            raw = f.read(MAX_TUBE_FILE_BYTES + 1)
    except OSError as exc:
        raise TubeSetError(f"tube file {name}: cannot be read: {exc.strerror}") from exc
    if len(raw) > MAX_TUBE_FILE_BYTES:
        raise TubeSetError(f"tube file {name}: larger than the limit of {MAX_TUBE_FILE_BYTES} bytes")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise TubeSetError(f"tube file {name}: not UTF-8 text ({exc.reason} at byte {exc.start})") from exc
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise TubeSetError(f"tube file {str(path)!r}: not valid YAML: {exc}") from exc
    return tubes_from_dict(data, source=f"tube file {str(path)!r}")


def resolve_tubes(spec: str | int | TubeSet) -> TubeSet:
    """A tube set from a preset name (``"paper2"``, ``"2"``, 2, ...), a YAML path, or a TubeSet."""
    if isinstance(spec, TubeSet):
        return spec
    if isinstance(spec, int) and not isinstance(spec, bool):
        return paper_tubes(spec)
    text = str(spec).strip()
    for prefix in ("paper", "paper_", ""):
        rest = text[len(prefix):] if text.startswith(prefix) else None
        if rest is not None and rest.isdigit():
            return paper_tubes(int(rest))
    return load_tubes_yaml(text)
