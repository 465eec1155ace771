"""Random tube sets, feasible by construction, from a seed: robots beyond the paper's Table 1.

    python -m ctr_policy.fitting.random_tubes --seeds 1-10 --out experiments/tube_sets

Each set has 2-4 tubes (drawn), fully curved (as Table 1), curvatures uniform in 2-20 1/m and lengths
in 20-200 mm. Feasible by construction: the lengths fall from the innermost tube outwards with at
least ``MIN_GAP_M`` (10 mm) between neighbours, so every tube's extension window (Eqs. 4-5) is at
least 10 mm wide and :func:`ctr_sim.core.tubes.validate_tubes` accepts the set; the innermost tube is
drawn first from the range that leaves room for the others. Values are rounded to 0.1 mm and
0.01 1/m, so that the YAML file is the set exactly. The same seed gives the same set.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import yaml

LENGTH_RANGE_M = (0.020, 0.200)
CURVATURE_RANGE_PER_M = (2.0, 20.0)
TUBE_COUNTS = (2, 3, 4)
MIN_GAP_M = 0.010


def random_tube_set(seed: int, n_tubes: int | None = None) -> dict:
    """The tube-file mapping (``{"tubes": [...]}``, innermost first) of ``seed``; ``n_tubes`` drawn from 2-4 unless given."""
    rng = np.random.default_rng([seed, 32])
    n = int(rng.choice(TUBE_COUNTS)) if n_tubes is None else int(n_tubes)
    if n not in TUBE_COUNTS:
        raise ValueError(f"n_tubes: must be one of {TUBE_COUNTS}, got {n_tubes!r}")
    low, high = LENGTH_RANGE_M
    lengths = []
    for i in range(n):
        left = n - 1 - i  # tubes still to place outside this one, each MIN_GAP_M shorter
        top = high if not lengths else lengths[-1] - MIN_GAP_M
        bottom = low + left * MIN_GAP_M
        lengths.append(round(float(rng.uniform(bottom, top)), 4))
    curvatures = [round(float(c), 2) for c in rng.uniform(*CURVATURE_RANGE_PER_M, size=n)]
    return {"tubes": [{"name": f"tube_{i + 1}", "length_m": lengths[i], "curvature_per_m": curvatures[i], "straight_length_m": 0.0}
                      for i in range(n)]}


def _seeds(text: str) -> list[int]:
    seeds = []
    for part in text.split(","):
        a, _, b = part.partition("-")
        seeds += list(range(int(a), int(b) + 1)) if b else [int(a)]
    return seeds


def write_sets(seeds: list[int], out: Path) -> list[Path]:
    """``out/random_<seed>.yaml`` for every seed, each with a header saying how it was made."""
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for seed in seeds:
        data = random_tube_set(seed)
        path = out / f"random_{seed:02d}.yaml"
        header = (f"# Random tube set, seed {seed}: {len(data['tubes'])} tubes, innermost first (ctr_policy.fitting.random_tubes;\n"
                  f"# python -m ctr_policy.fitting.random_tubes --seeds {seed} --out {out}). Curvatures 2-20 1/m, lengths 20-200 mm,\n"
                  f"# neighbours at least {MIN_GAP_M * 1e3:g} mm apart. Fit it: python -m ctr_policy.fit {path}\n")
        path.write_text(header + yaml.safe_dump(data, sort_keys=False))
        paths.append(path)
    return paths


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description="Write random feasible tube sets (2-4 tubes, 2-20 1/m, 20-200 mm), one YAML per seed.")
    parser.add_argument("--seeds", default="1-10", help="seeds, e.g. 1-10 or 3,7,11 (default 1-10)")
    parser.add_argument("--out", default="experiments/tube_sets", help="folder of the YAML files (default experiments/tube_sets)")
    args = parser.parse_args(argv)
    try:
        seeds = _seeds(args.seeds)
    except ValueError:
        parser.error(f"--seeds: expected numbers and ranges like 1-10 or 3,7,11, got {args.seeds!r}")
    for path in write_sets(seeds, Path(args.out)):
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
