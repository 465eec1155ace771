"""A/B of the compiled inference kernel: commit 644c636's ``MlpKernel`` (one weight row at a time, a tuple of arrays per
layer) against this checkout's (four rows per pass over the outputs; since 2026-12-22 13:2x also flat weight buffers),
both built from the same policy data and called through their public ``act``, same process, interleaved, on 200 real
states per shipped policy; checks that the actions are bit-identical. Run from the repository root after ``source scripts/env.sh``:

    python docs/bench_runs/2026-12-22c/ab_kernel.py
"""
import importlib.util
import subprocess
import sys
import tempfile
import time

import numpy as np

from ctr_policy.deploy import mlp_kernel as new_kernel
from ctr_policy.deploy.numpy_policy import load_numpy_policy
from ctr_policy.deploy.policy_paths import default_policy_for
from ctr_sim import kinematics
from ctr_sim.tubes import resolve_tubes

old_source = subprocess.run(["git", "show", "644c636:ros2_ws/src/ctr_policy/ctr_policy/deploy/mlp_kernel.py"],
                            capture_output=True, text=True, check=True).stdout.replace("cache=True", "cache=False")
with tempfile.NamedTemporaryFile("w", suffix=".py", delete=False) as f:
    f.write(old_source)
spec = importlib.util.spec_from_file_location("old_mlp_kernel", f.name)
old_kernel = importlib.util.module_from_spec(spec)
spec.loader.exec_module(old_kernel)

for tubes_name in ("paper2", "paper3", "paper4"):
    policy = load_numpy_policy(str(default_policy_for(tubes_name)))
    k = policy._kernel
    tubes = resolve_tubes(tubes_name)
    rng = np.random.default_rng(7)
    inputs = []
    for _ in range(200):  # real states: the observation of a random configuration and a random reachable goal
        rotation, extension = kinematics.sample_joints(tubes, rng)
        goal_rotation, goal_extension = kinematics.sample_joints(tubes, rng)
        tip = kinematics.tip_positions(tubes, rotation[None], extension[None])[0]
        goal = kinematics.tip_positions(tubes, goal_rotation[None], goal_extension[None])[0]
        policy.act_state(rotation, extension, tip, goal)  # writes the float32 kernel input [obs, goal] in place
        inputs.append(policy._inputs32.copy())
    source = "the Eq. 2 observations of random configurations, random reachable goals"
    data = (k._features, k._n_clipped, k._clip_lo, k._clip_hi,
            [(weight_t.T, bias) for weight_t, bias, _ in k._layers])  # the actor's (W, b), as NumpyPolicy passes them
    kernels = {"before (644c636)": old_kernel.MlpKernel(*data), "after": new_kernel.MlpKernel(*data)}
    same = all(np.array_equal(kernels["before (644c636)"].act(x), kernels["after"].act(x)) for x in inputs)
    times = {name: [] for name in kernels}
    for _ in range(5):
        for name, kernel in kernels.items():
            start = time.perf_counter()
            for _ in range(20):
                for x in inputs:
                    kernel.act(x)
            times[name].append((time.perf_counter() - start) / (20 * len(inputs)) * 1e6)
    hidden = [weight_t.shape[1] for weight_t, _, _ in k._layers[:-1]]
    print(f"{tubes_name} (hidden {hidden}, {source}): actions bit-identical {same}; us per call, median of 5 blocks: "
          + ", ".join(f"{name} {np.median(v):.2f}" for name, v in times.items())
          + f"; ratio after/before {np.median(times['after']) / np.median(times['before (644c636)']):.3f}")
sys.exit(0)
