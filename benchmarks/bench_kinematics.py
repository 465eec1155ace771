"""Batched dominant-stiffness kinematics vs the per-sample reference loop, 4 tubes, one thread.

    python benchmarks/bench_kinematics.py [--samples 1000000] [--loop-samples 3000] [--repeats 5]

Prints tips per second of ``ctr_sim.core.kinematics.tip_positions`` (float64 and float32) and of
``ctr_sim.core.kinematics_reference.tip_positions_loop`` measured in the same run, and their ratio.
BLAS/OpenMP threads are limited to 1 and the process is pinned to one CPU, so the figures are
for one core. Needs ``ctr_sim`` importable (``source scripts/env.sh`` or PYTHONPATH).
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMEXPR_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import platform  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from ctr_sim.core import kinematics  # noqa: E402
from ctr_sim.core.kinematics_reference import tip_positions_loop  # noqa: E402


def best_time_s(fn, repeats: int) -> float:
    fn()  # warm-up
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=1_000_000, help="batch size of the batched runs")
    parser.add_argument("--loop-samples", type=int, default=3000, help="samples of the per-sample loop")
    parser.add_argument("--repeats", type=int, default=5, help="timed repeats (best is reported)")
    args = parser.parse_args()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
    tubes = kinematics.paper_tubes(4)
    alpha, beta = kinematics.sample_joints(tubes, np.random.default_rng(0), args.samples)
    alpha32, beta32 = alpha.astype(np.float32), beta.astype(np.float32)

    t64 = best_time_s(lambda: kinematics.tip_positions(tubes, alpha, beta), args.repeats)
    t32 = best_time_s(lambda: kinematics.tip_positions(tubes, alpha32, beta32), args.repeats)
    n_loop = args.loop_samples
    t_loop = best_time_s(lambda: tip_positions_loop(tubes, alpha[:n_loop], beta[:n_loop]), max(1, args.repeats // 2))

    rate64, rate32, rate_loop = args.samples / t64, args.samples / t32, n_loop / t_loop
    print(f"kinematics benchmark: 4 tubes (Table 1), 1 thread, numpy {np.__version__}, "
          f"python {platform.python_version()}, {platform.processor() or platform.machine()}")
    print(f"  batched float64 : {rate64 / 1e6:8.2f} M tips/s  ({args.samples} samples, best of {args.repeats})")
    print(f"  batched float32 : {rate32 / 1e6:8.2f} M tips/s  ({args.samples} samples, best of {args.repeats})")
    print(f"  per-sample loop : {rate_loop / 1e3:8.2f} k tips/s  ({n_loop} samples)")
    print(f"  ratio batched/loop: float64 {rate64 / rate_loop:,.0f}x, float32 {rate32 / rate_loop:,.0f}x")
    target = 5e6
    print(f"  target >= 5 M tips/s on one core: float64 {'met' if rate64 >= target else 'NOT met'}, "
          f"float32 {'met' if rate32 >= target else 'NOT met'}")


if __name__ == "__main__":
    main()
