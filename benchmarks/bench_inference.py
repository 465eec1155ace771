"""Microseconds per policy inference (one observation, one goal) for each deployment path.

    python benchmarks/bench_inference.py [--tubes paper2,paper3,paper4] [--calls 20000] [--repeats 7] [--json FILE]

Paths, all on the same shipped policy file and the same inputs, in one process, one thread each
(``torch.set_num_threads(1)``, ``OPENBLAS_NUM_THREADS=1``, onnxruntime with one intra-op thread):

* ``torch eager``: :meth:`ctr_policy.deploy.policy_io.Policy.act` (the previous deployed path: torch
  under ``no_grad``, float32) -- the baseline of every ratio;
* ``torch inference_mode``: the same modules under ``torch.inference_mode()``;
* ``numpy act_one``: :meth:`ctr_policy.deploy.numpy_policy.NumpyPolicy.act_one`: the compiled
  kernel (:mod:`ctr_policy.deploy.mlp_kernel`, float64; what policy_node uses where numba is
  installed), its NumPy calls in float64 (``compiled=False``, the path without numba) and float32;
* ``numpy act (batch of 1)``: the batched NumPy path;
* ``onnxruntime``: :class:`ctr_policy.deploy.onnx_policy.OnnxPolicy` (float64 graph);
* ``control step``: what policy_node runs per command, :func:`ctr_policy.control.controller.policy_increments`
  (Eq. 2 observation, inference, Eq. 7 scaling), with the torch and with the NumPy policy.

Each figure is the median over ``--repeats`` blocks of ``--calls`` calls after a warm-up; the
inputs cycle through 64 states drawn from the environment so no path sees one input only. The
load average and the CPU count are printed with the figures.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
import torch  # noqa: E402

from ctr_policy.control.controller import policy_increments, policy_step_sizes  # noqa: E402
from ctr_policy.deploy.numpy_policy import NumpyPolicy  # noqa: E402
from ctr_policy.deploy.policy_io import load_policy  # noqa: E402
from ctr_policy.deploy.policy_paths import default_policy_for  # noqa: E402
from ctr_sim.envs.env import CtrReachEnv  # noqa: E402


def per_call_us(fn, inputs, calls: int, repeats: int) -> float:
    """Median over ``repeats`` blocks of the mean time (us) of ``calls`` calls of ``fn(*inputs[i % len])``."""
    n = len(inputs)
    for i in range(min(calls, 2000)):
        fn(*inputs[i % n])
    blocks = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for i in range(calls):
            fn(*inputs[i % n])
        blocks.append((time.perf_counter() - t0) / calls * 1e6)
    return float(np.median(blocks))


def sample_states(tubes: str, count: int, seed: int):
    """``count`` (obs, goal, joints) from resets of the environment: realistic inputs."""
    env = CtrReachEnv(tubes=tubes)
    out = []
    for i in range(count):
        obs, _ = env.reset(seed=seed + i)
        rotation_rad, extension_m = env.joints
        out.append((obs["observation"].astype(np.float32), obs["desired_goal"].astype(np.float32),
                    rotation_rad, extension_m, obs["achieved_goal"].astype(float)))
    return out


def bench_tubes(tubes: str, calls: int, repeats: int, seed: int) -> dict:
    policy = load_policy(default_policy_for(tubes))
    fast = NumpyPolicy(policy)
    plain = NumpyPolicy(policy, compiled=False)
    fast32 = NumpyPolicy(policy, np.float32)
    states = sample_states(tubes, 64, seed)
    pairs = [(o, g) for o, g, *_ in states]
    batched = [(o[None], g[None]) for o, g in pairs]

    def inference_mode(obs, goal):
        with torch.inference_mode():
            return policy.actor(policy.features(torch.from_numpy(obs), torch.from_numpy(goal))).numpy()

    paths = {
        "torch eager": (lambda o, g: policy.act(o, g), batched),
        "torch inference_mode": (inference_mode, batched),
        f"numpy act_one ({fast.inference_path}, deployed)": (fast.act_one, pairs),
        "numpy act_one (float64 NumPy calls)": (plain.act_one, pairs),
        "numpy act_one (float32)": (fast32.act_one, pairs),
        "numpy act (batch of 1)": (fast.act, batched),
    }
    try:
        from ctr_policy.deploy.onnx_policy import OnnxPolicy

        onnx_policy = OnnxPolicy(fast)
        paths["onnxruntime (float64 graph)"] = (onnx_policy.act, batched)
    except ImportError as exc:  # onnxruntime missing: the other paths still run
        print(f"  onnxruntime skipped: {exc}", file=sys.stderr)
    steps = policy_step_sizes(policy)
    control = [(r, e, tip, g) for _, g, r, e, tip in states]
    paths["control step, torch policy"] = (lambda r, e, t, g: policy_increments(policy, r, e, t, g, steps), control)
    paths["control step, numpy policy"] = (lambda r, e, t, g: policy_increments(fast, r, e, t, g, steps), control)
    paths["control step, numpy calls"] = (lambda r, e, t, g: policy_increments(plain, r, e, t, g, steps), control)

    # Same actions on these inputs (the test suite checks many more).
    worst = max(float(np.abs(fast.act_one(o, g) - policy.act(o[None], g[None])[0]).max()) for o, g in pairs)
    worst_paths = max(float(np.abs(fast.act_one(o, g) - plain.act_one(o, g)).max()) for o, g in pairs)
    results = {}
    for name, (fn, inputs) in paths.items():
        results[name] = per_call_us(fn, inputs, calls, repeats)
    base = results["torch eager"]
    return {"tubes": tubes, "policy": str(default_policy_for(tubes)), "us_per_call": results,
            "ratio_to_torch_eager": {k: v / base for k, v in results.items()},
            "max_abs_action_difference_numpy_vs_torch_float32": worst,
            "max_abs_action_difference_deployed_vs_numpy_calls": worst_paths}


def _numba_version() -> str:
    try:
        import numba
    except ImportError:
        return "not installed"
    return numba.__version__


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tubes", default="paper2,paper3,paper4")
    parser.add_argument("--calls", type=int, default=20000)
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--json", default="", help="also write the figures to this JSON file")
    args = parser.parse_args()
    torch.set_num_threads(1)
    load_before = os.getloadavg()
    report = {"cpu_count": os.cpu_count(), "loadavg_before": load_before, "torch": torch.__version__, "numpy": np.__version__,
              "numba": _numba_version(), "runs": []}
    print(f"policy inference, one observation + goal, one thread; {os.cpu_count()} CPUs, load average {load_before[0]:.2f} "
          f"{load_before[1]:.2f} {load_before[2]:.2f}")
    for tubes in args.tubes.split(","):
        run = bench_tubes(tubes, args.calls, args.repeats, args.seed)
        report["runs"].append(run)
        print(f"{tubes} ({run['policy']}):")
        for name, us in run["us_per_call"].items():
            print(f"  {name:40s} {us:8.2f} us   x{run['ratio_to_torch_eager'][name]:.3f} of torch eager")
        print(f"  max |action difference| numpy (float64) vs torch (float32) on these inputs: "
              f"{run['max_abs_action_difference_numpy_vs_torch_float32']:.2e}; deployed vs the NumPy calls: "
              f"{run['max_abs_action_difference_deployed_vs_numpy_calls']:.2e}")
    report["loadavg_after"] = os.getloadavg()
    print(f"load average after: {report['loadavg_after'][0]:.2f}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(report, f, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
