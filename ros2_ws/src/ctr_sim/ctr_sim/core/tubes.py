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
        outer_diameter_m: outer diameter in metres (markers; with the fields below, the Cosserat
            model's stiffnesses); 0 = not given. Table 1 gives none, and the dominant-stiffness
            kinematics does not use it.
        inner_diameter_m: inner diameter in metres; 0 = not given (a solid rod when the other
            mechanics are given is written as a tiny positive value, never 0).
        youngs_modulus_pa: Young's modulus E in Pa; 0 = not given.
        shear_modulus_pa: shear modulus G in Pa; 0 = not given (then ``poisson_ratio`` sets it).
        poisson_ratio: Poisson's ratio nu, G = E / (2 (1 + nu)); ``None`` = not given. At most
            one of ``shear_modulus_pa`` and ``poisson_ratio`` is given.

    The four mechanics fields are used only by the Cosserat model (:mod:`ctr_sim.core.cosserat`);
    a dominant-stiffness tube file without them stays valid.
    """

    length_m: float
    curvature_per_m: float
    straight_length_m: float = 0.0
    name: str = ""
    outer_diameter_m: float = 0.0
    inner_diameter_m: float = 0.0
    youngs_modulus_pa: float = 0.0
    shear_modulus_pa: float = 0.0
    poisson_ratio: float | None = None

    @property
    def has_mechanics(self) -> bool:
        """True when the diameters and E (and G or nu) are given: the Cosserat model can use the tube."""
        return (self.outer_diameter_m > 0.0 and self.inner_diameter_m > 0.0 and self.youngs_modulus_pa > 0.0
                and (self.shear_modulus_pa > 0.0 or self.poisson_ratio is not None))

    @property
    def second_moment_m4(self) -> float:
        """Second moment of area I = pi (OD^4 - ID^4) / 64 of the annulus (m^4); J = 2 I."""
        return math.pi * (self.outer_diameter_m ** 4 - self.inner_diameter_m ** 4) / 64.0

    @property
    def shear_modulus_effective_pa(self) -> float:
        """G in Pa: ``shear_modulus_pa`` where given, else E / (2 (1 + nu)); 0 without mechanics."""
        if self.shear_modulus_pa > 0.0:
            return self.shear_modulus_pa
        if self.poisson_ratio is not None and self.youngs_modulus_pa > 0.0:
            return self.youngs_modulus_pa / (2.0 * (1.0 + self.poisson_ratio))
        return 0.0

    @property
    def bending_stiffness_nm2(self) -> float:
        """Bending stiffness E I (N m^2)."""
        return self.youngs_modulus_pa * self.second_moment_m4

    @property
    def torsional_stiffness_nm2(self) -> float:
        """Torsional stiffness G J = G 2 I (N m^2)."""
        return self.shear_modulus_effective_pa * 2.0 * self.second_moment_m4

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

    @property
    def has_mechanics(self) -> bool:
        """True when every tube has diameters and moduli (what the Cosserat model needs)."""
        return all(t.has_mechanics for t in self.tubes)

    def to_dict(self) -> dict[str, Any]:
        """A plain, YAML/JSON-serialisable description (the inverse of :func:`tubes_from_dict`).

        Mechanics fields appear only where given, so a geometry-only file round-trips unchanged."""
        return {
            "tubes": [
                {
                    "name": t.name,
                    "length_m": t.length_m,
                    "curvature_per_m": t.curvature_per_m,
                    "straight_length_m": t.straight_length_m,
                    **({field: getattr(t, field) for field in MECHANICS_FIELDS if _given(field, getattr(t, field))}),
                }
                for t in self.tubes
            ]
        }

    def kinematic_dict(self) -> dict[str, Any]:
        """:meth:`to_dict` without the diameters and moduli: the geometry that two robots must share
        to share a policy (a policy's own plant, dominant stiffness or Cosserat, is stored apart)."""
        return {"tubes": [{k: v for k, v in t.items() if k not in MECHANICS_FIELDS} for t in self.to_dict()["tubes"]]}

    def without_mechanics(self) -> "TubeSet":
        """The same geometry with every mechanics field cleared (the Table 1 sets as the paper gives them)."""
        return TubeSet(tuple(replace(t, outer_diameter_m=0.0, inner_diameter_m=0.0, youngs_modulus_pa=0.0,
                                     shear_modulus_pa=0.0, poisson_ratio=None) for t in self.tubes))


MECHANICS_FIELDS = ("outer_diameter_m", "inner_diameter_m", "youngs_modulus_pa", "shear_modulus_pa", "poisson_ratio")

# Table 1 of Iyengar et al. (2020): curvature (1/m) and overall length (m), innermost first.
_TABLE1_CURVATURE_PER_M = (16.0, 9.0, 4.0, 2.0)
_TABLE1_LENGTH_M = (0.150, 0.100, 0.070, 0.020)
# Mechanics of the presets (Table 1 gives none; see docs/cosserat.md, "Provenance"):
# inner / outer diameters of tubes 1-3 from the authors' released environment configuration
# (CTR-Generic-Reach-v0 of their ctr_generic_envs: 1.0/2.4, 3.0/3.8, 4.4/5.4 mm); tube 4's
# 5.8/6.4 mm is an assumption (the next size that nests around tube 3 with the same clearance);
# E = 58 GPa and nu = 0.33 are typical superelastic Nitinol values (the authors' file has
# E = 50 GPa, G = 23 GPa). Without an external load only the ratios of the stiffnesses matter.
_PRESET_INNER_DIAMETER_M = (1.0e-3, 3.0e-3, 4.4e-3, 5.8e-3)
_PRESET_OUTER_DIAMETER_M = (2.4e-3, 3.8e-3, 5.4e-3, 6.4e-3)
PRESET_YOUNGS_MODULUS_PA = 58.0e9
PRESET_POISSON_RATIO = 0.33


def paper_tubes(n: int) -> TubeSet:
    """The Table 1 tube set of the paper for ``n`` = 2, 3 or 4 tubes (the first n columns), with the
    mechanics of the presets above (used by the Cosserat model only; the dominant-stiffness model
    reads just the lengths and curvatures of Table 1)."""
    if n not in (2, 3, 4):
        raise TubeSetError(f"n_tubes: the paper's Table 1 presets exist for 2, 3 and 4 tubes, got {n!r}")
    return TubeSet(
        tuple(
            Tube(length_m=_TABLE1_LENGTH_M[i], curvature_per_m=_TABLE1_CURVATURE_PER_M[i], name=f"tube_{i + 1}",
                 outer_diameter_m=_PRESET_OUTER_DIAMETER_M[i], inner_diameter_m=_PRESET_INNER_DIAMETER_M[i],
                 youngs_modulus_pa=PRESET_YOUNGS_MODULUS_PA, poisson_ratio=PRESET_POISSON_RATIO)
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
        for field in ("length_m", "curvature_per_m", "straight_length_m", "outer_diameter_m", "inner_diameter_m",
                      "youngs_modulus_pa", "shear_modulus_pa"):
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
        _validate_mechanics(t, where, tubes[i - 1] if i > 0 else None)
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


def _given(field: str, value) -> bool:
    """Whether a mechanics field is set: poisson_ratio when not None (0 is a valid ratio), the others when > 0."""
    return value is not None if field == "poisson_ratio" else value != 0.0


def perturbed_mechanics(tubes: TubeSet, diameter_scale: float | Sequence[float] = 1.0,
                        youngs_scale: float | Sequence[float] = 1.0, shear_scale: float | Sequence[float] = 1.0,
                        curvature_scale: float | Sequence[float] = 1.0) -> TubeSet:
    """A tube set with manufacturing error (the Cosserat rungs of the sim-to-real ladder): each
    tube's inner and outer diameters times ``diameter_scale``, E times ``youngs_scale``, G times
    ``shear_scale`` (G is then written explicitly as ``shear_modulus_pa``) and the pre-curvature
    times ``curvature_scale``. Each factor is one value for every tube or one per tube (innermost
    first). Every tube needs mechanics (:class:`TubeSetError` otherwise); the result is validated,
    so a scale that makes tubes collide is refused by field name."""
    n = tubes.n_tubes

    def per_tube(name, value):
        values = [float(value)] * n if isinstance(value, numbers.Real) else [float(v) for v in value]
        if len(values) != n or not all(math.isfinite(v) and v > 0.0 for v in values):
            raise TubeSetError(f"{name}: expected {n} finite positive factors (one per tube), got {value!r}")
        return values

    d, e, g, k = (per_tube(name, v) for name, v in (("diameter_scale", diameter_scale), ("youngs_scale", youngs_scale),
                                                     ("shear_scale", shear_scale), ("curvature_scale", curvature_scale)))
    out = []
    for i, t in enumerate(tubes.tubes):
        if not t.has_mechanics:
            raise TubeSetError(f"tubes[{i}]: perturbed_mechanics needs inner_diameter_m, outer_diameter_m, "
                               "youngs_modulus_pa and shear_modulus_pa or poisson_ratio")
        out.append(replace(t, outer_diameter_m=t.outer_diameter_m * d[i], inner_diameter_m=t.inner_diameter_m * d[i],
                           youngs_modulus_pa=t.youngs_modulus_pa * e[i], shear_modulus_pa=t.shear_modulus_effective_pa * g[i],
                           poisson_ratio=None, curvature_per_m=t.curvature_per_m * k[i]))
    return TubeSet(tuple(out))


MAX_DIAMETER_M = 0.05  # 50 mm: far above any concentric tube (a few mm); a larger value is a unit error
MAX_MODULUS_PA = 1.0e12  # 1 TPa: above every engineering material (steel 200 GPa, Nitinol 30-80 GPa)


def _validate_mechanics(t: Tube, where: str, inner: Tube | None) -> None:
    """The mechanics fields of one tube (all optional; see :class:`Tube`), with physical ranges."""
    od, idm, e, g, nu = t.outer_diameter_m, t.inner_diameter_m, t.youngs_modulus_pa, t.shear_modulus_pa, t.poisson_ratio
    if od > MAX_DIAMETER_M:
        raise TubeSetError(f"{where}.outer_diameter_m: {od!r} m is above {MAX_DIAMETER_M} m (diameters are in metres)")
    if idm < 0.0:
        raise TubeSetError(f"{where}.inner_diameter_m: must be >= 0 m (0 = not given), got {idm!r}")
    if idm > 0.0 and not idm < od:
        raise TubeSetError(f"{where}.inner_diameter_m: must be smaller than outer_diameter_m={od!r} m, got {idm!r}")
    for field, value in (("youngs_modulus_pa", e), ("shear_modulus_pa", g)):
        if value < 0.0 or value > MAX_MODULUS_PA:
            raise TubeSetError(f"{where}.{field}: must lie in [0, {MAX_MODULUS_PA:g}] Pa (0 = not given), got {value!r}")
    if nu is not None:
        if isinstance(nu, bool) or not isinstance(nu, (int, float)) or not math.isfinite(nu) or not -1.0 < nu < 0.5:
            raise TubeSetError(f"{where}.poisson_ratio: must be a number in (-1, 0.5), got {nu!r}")
        if g > 0.0:
            raise TubeSetError(f"{where}: give shear_modulus_pa or poisson_ratio, not both")
    if inner is not None and idm > 0.0 and inner.outer_diameter_m > 0.0 and idm <= inner.outer_diameter_m:
        raise TubeSetError(f"{where}.inner_diameter_m: {idm!r} m does not clear the outer diameter of the tube inside it "
                           f"({inner.outer_diameter_m!r} m)")


def scaled_tubes(tubes: TubeSet, curvature_scale: float | Sequence[float] = 1.0,
                 length_offset_m: float | Sequence[float] = 0.0, only_tube: int | None = None) -> TubeSet:
    """A perturbed tube set (a model-mismatched plant): curvatures times ``curvature_scale`` and
    lengths plus ``length_offset_m`` (m).

    Each of the two is one value for every tube or a sequence of one value per tube (innermost
    first); ``only_tube`` (an index) applies the curvature scale to that tube alone. Straight
    lengths, names and diameters are kept. The result is validated like any tube set
    (:class:`TubeSetError` naming the field, e.g. when an offset makes a tube longer than the tube
    inside it). Used by the robustness evaluation and by training-time domain randomisation
    (:mod:`ctr_sim.envs.randomization`)."""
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
    allowed = {"name", "length_m", "curvature_per_m", "straight_length_m", *MECHANICS_FIELDS}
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
                inner_diameter_m=entry.get("inner_diameter_m", 0.0),
                youngs_modulus_pa=entry.get("youngs_modulus_pa", 0.0),
                shear_modulus_pa=entry.get("shear_modulus_pa", 0.0),
                poisson_ratio=entry.get("poisson_ratio"),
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
