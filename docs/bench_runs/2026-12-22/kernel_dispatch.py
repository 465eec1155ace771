"""How much of one compiled act_one call is numba's argument dispatch: a compiled no-op with the kernel's arguments, the
kernel call alone and act_one (zero inputs), 7 blocks of 10000 calls, training processes stopped (SIGSTOP) meanwhile.
    python docs/bench_runs/2026-12-22/kernel_dispatch.py > docs/bench_runs/2026-12-22/kernel_dispatch.txt   (after source scripts/env.sh)
"""
import time, numpy as np, numba, sys, os, signal, subprocess
REPO = __import__('pathlib').Path(__file__).resolve().parents[3]
sys.path[:0] = [str(REPO / 'ros2_ws/src/ctr_policy'), str(REPO / 'ros2_ws/src/ctr_sim')]
from ctr_policy.deploy.numpy_policy import load_numpy_policy
from ctr_policy.deploy import mlp_kernel
@numba.njit
def noop(inputs32, features, clip_lo, clip_hi, n_clipped, x0, layers):
    return x0[0]
pids = [int(x) for x in subprocess.run(['pgrep','-f','ctr_policy.learning.train'],capture_output=True,text=True).stdout.split()]
for pid in pids: os.kill(pid, signal.SIGSTOP)
try:
  for t in ['paper4','paper3']:
    p = load_numpy_policy(REPO / f'ros2_ws/src/ctr_policy/policies/{t}.pt')
    k = p._kernel
    x = p._inputs32
    args = (x, k._features, k._clip_lo, k._clip_hi, k._n_clipped, k._x0, k._layers)
    noop(*args)
    obs = np.zeros(p.obs_dim, np.float32); g = np.zeros(3, np.float32)
    for name, fn in [('noop', lambda: noop(*args)), ('kernel.act', lambda: k.act(x)), ('act_one', lambda: p.act_one(obs, g))]:
        ts=[]
        for r in range(7):
            t0=time.perf_counter()
            for _ in range(10000): fn()
            ts.append((time.perf_counter()-t0)/10000*1e6)
        print(t, name, f'median {np.median(ts):.2f} min {min(ts):.2f}')
finally:
  for pid in pids: os.kill(pid, signal.SIGCONT)
