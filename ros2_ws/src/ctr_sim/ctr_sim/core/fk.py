"""``python -m ctr_sim.core.fk``: tips for given joints under either kinematic model, one JSON line each.

Reads one JSON list per line on stdin, ``[alpha_1, ..., alpha_n, beta_1, ..., beta_n]`` (rad, then
m; tube 1 innermost), and prints one JSON object per line: ``{"tip_m": [x, y, z], "tip_frame":
4x4 rows}`` (plus ``base_torsion_per_m`` under the Cosserat model), or ``{"error": "..."}`` naming
what is wrong with that line (a bad line never stops the stream). Extensions must satisfy Eqs. 4 and 5
(no silent projection: a checking tool says what it was given). Exit status 0 when every line gave a
tip, 1 when any gave an error, 2 for bad options.

    echo '[0, 0, -0.05, -0.03]' | python -m ctr_sim.core.fk --tubes paper2 --model cosserat
"""

from __future__ import annotations

import argparse
import json
import math
import sys

import numpy as np

MAX_LINE_BYTES = 1 << 16


def tip_record(model, tubes, line: str) -> dict:
    """The output object of one input line (``{"error": ...}`` for a bad one)."""
    from ctr_sim.core.kinematics import extensions_feasible

    n = tubes.n_tubes
    if len(line) > MAX_LINE_BYTES:
        return {"error": f"line: longer than {MAX_LINE_BYTES} bytes"}
    try:
        values = json.loads(line)
    except json.JSONDecodeError as exc:
        return {"error": f"line: not JSON ({exc.msg})"}
    if not isinstance(values, list) or len(values) != 2 * n:
        return {"error": f"joints: expected a list of {2 * n} numbers (alpha_1..alpha_{n} in rad, beta_1..beta_{n} in m)"}
    for i, v in enumerate(values):
        name = f"alpha_{i + 1}" if i < n else f"beta_{i - n + 1}"
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            return {"error": f"{name}: must be a finite number, got {v!r}"}
        if i < n and abs(v) > 1e6:
            return {"error": f"{name}: |rotation| above 1e6 rad, got {v!r}"}
    alpha, beta = np.asarray(values[:n], dtype=float), np.asarray(values[n:], dtype=float)
    if not extensions_feasible(tubes, beta):
        return {"error": f"beta: {beta.tolist()} violates the extension constraints of Eqs. 4-5 "
                         f"(-L_i <= beta_i <= 0, bases and tips ordered; lengths {list(tubes.lengths_m)} m)"}
    try:
        frame = model.tip_frame(alpha, beta)
    except ValueError as exc:  # CosseratConvergenceError names the joints
        return {"error": str(exc)}
    record = {"tip_m": frame[:3, 3].tolist(), "tip_frame": frame.tolist()}
    if hasattr(model, "model"):  # the Cosserat plant: the solved base torsions
        record["base_torsion_per_m"] = model.model.solve(alpha, beta).base_torsion_per_m.tolist()
    return record


def main(argv=None) -> int:
    from ctr_sim.core.plants import PLANTS, make_plant
    from ctr_sim.core.tubes import TubeSetError, resolve_tubes

    parser = argparse.ArgumentParser(description="Tips of given joints (JSON lines on stdin) under a kinematic model.")
    parser.add_argument("--tubes", required=True, help="tube set: paper2/paper3/paper4 or a YAML file")
    parser.add_argument("--model", choices=PLANTS, default="dominant_stiffness")
    args = parser.parse_args(argv)
    try:
        tubes = resolve_tubes(args.tubes)
        model = make_plant(tubes, args.model)
    except (TubeSetError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    status = 0
    for raw in sys.stdin:
        line = raw.strip()
        if not line:
            continue
        record = tip_record(model, tubes, line)
        status = 1 if "error" in record else status
        print(json.dumps(record), flush=True)
    return status


if __name__ == "__main__":
    sys.exit(main())
