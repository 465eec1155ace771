"""Where the shipped policies live: ``share/ctr_policy/policies/paper<n>.pt`` of the installed package.

They are trained on the Table 1 tube sets (``paper2``, ``paper3``, ``paper4``) and installed by
setup.py's data_files. Outside an installed workspace (plain pytest on the source tree) the
source folder ``ros2_ws/src/ctr_policy/policies/`` is used instead.
"""

from __future__ import annotations

from pathlib import Path

PACKAGE = "ctr_policy"
_SOURCE_POLICIES = Path(__file__).resolve().parents[2] / "policies"


def policies_dir() -> Path:
    """The installed ``share/ctr_policy/policies`` folder, else the source folder."""
    try:
        from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

        try:
            return Path(get_package_share_directory(PACKAGE)) / "policies"
        except PackageNotFoundError:
            pass
    except ImportError:
        pass
    return _SOURCE_POLICIES


def default_policy_path(n_tubes: int) -> Path:
    """The shipped policy for ``n_tubes`` (2, 3 or 4) Table 1 tubes; the file may not exist yet."""
    if n_tubes not in (2, 3, 4):
        raise ValueError(f"n_tubes: shipped policies exist for 2, 3 and 4 tubes, got {n_tubes!r}")
    return policies_dir() / f"paper{n_tubes}.pt"


def default_policy_for(tubes_spec: str) -> Path:
    """The shipped policy for a tube-set spec (preset name or YAML path), by its number of tubes."""
    from ctr_sim.core.tubes import resolve_tubes

    return default_policy_path(resolve_tubes(tubes_spec).n_tubes)
