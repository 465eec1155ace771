"""Cosserat plant speed beside the dominant-stiffness model, one core, in one run.

    python benchmarks/bench_cosserat.py [--tubes paper4] [--batch 8] [--steps 400] [--cold 2000]

Prints, for robots that move by one Eq. 7 step (5 deg, 1 mm at most per joint) per solve:
the warm-started Cosserat solve per robot in a batch of ``--batch`` (the env's and sim_node's
path, :class:`ctr_sim.core.cosserat.CosseratTracker`), a cold solve per robot (random joints), and
the dominant-stiffness tip of the same batch, with the ratio. The process is pinned to one CPU.
Figures go to docs/cosserat.md with the command that made them.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from ctr_sim.core import kinematics  # noqa: E402
from ctr_sim.core.cosserat import CosseratModel, CosseratTracker  # noqa: E402
from ctr_sim.core.tubes import resolve_tubes  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tubes", default="paper4")
    parser.add_argument("--batch", type=int, default=8)
    parser.add_argument("--steps", type=int, default=400)
    parser.add_argument("--cold", type=int, default=2000)
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
    tubes = resolve_tubes(args.tubes)
    model = CosseratModel(tubes)
    rng = np.random.default_rng(args.seed)
    alpha, beta = kinematics.sample_joints(tubes, rng, args.batch)
    model.tip_positions(alpha, beta)  # compile
    path = []
    for _ in range(args.steps):
        alpha = kinematics.wrap_angle_rad(alpha + rng.uniform(-1, 1, alpha.shape) * np.radians(5.0))
        beta = kinematics.project_extensions(tubes, beta + rng.uniform(-1, 1, beta.shape) * 1e-3)
        path.append((alpha, beta))
    tracker = CosseratTracker(model)
    tracker.tips(*path[0])
    t0 = time.perf_counter()
    iterations = 0
    for a, b in path:
        tracker.tips(a, b)
        iterations += int(tracker.last.iterations.sum())
    warm_s = (time.perf_counter() - t0) / (args.steps * args.batch)
    t0 = time.perf_counter()
    for a, b in path:
        kinematics.tip_positions(tubes, a, b)
    ds_s = (time.perf_counter() - t0) / (args.steps * args.batch)
    ca, cb = kinematics.sample_joints(tubes, rng, args.cold)
    t0 = time.perf_counter()
    cold = model.solve(ca, cb)
    cold_s = (time.perf_counter() - t0) / args.cold
    print(f"tubes {args.tubes}, batch {args.batch}, {args.steps} steps, one core")
    print(f"cosserat warm-started: {warm_s * 1e3:.3f} ms per robot-step ({iterations / (args.steps * args.batch):.2f} Newton iterations, "
          f"{tracker.snaps} snaps)")
    print(f"cosserat cold: {cold_s * 1e3:.3f} ms per robot ({cold.iterations.mean():.2f} iterations; statuses {np.bincount(cold.status)})")
    print(f"dominant stiffness: {ds_s * 1e3:.4f} ms per robot-step; warm cosserat / dominant stiffness = {warm_s / ds_s:.0f}x")


if __name__ == "__main__":
    main()
