"""The NumPy act_one before (3e104b1) and after this session's rewrite, same process, interleaved.

    git show 3e104b1:ros2_ws/src/ctr_policy/ctr_policy/deploy/numpy_policy.py > /tmp/numpy_policy_old.py
    source scripts/env.sh && python docs/bench_runs/2026-12-17/ab_numpy.py
"""
import sys, timeit, importlib.util, numpy as np
sys.path.insert(0, '/tmp')
import numpy_policy_old as old
from ctr_policy.deploy import numpy_policy as new
from ctr_policy.deploy.policy_io import load_policy
for t in ['paper2', 'paper3', 'paper4']:
    pol = load_policy(f'ros2_ws/src/ctr_policy/policies/{t}.pt')
    a, b = old.NumpyPolicy(pol), new.NumpyPolicy(pol)
    rng = np.random.default_rng(0)
    obs = rng.normal(size=a.obs_dim) * 0.01; goal = rng.normal(size=3) * 0.01
    res = {'old': [], 'new': []}
    for _ in range(5):
        for name, p in (('old', a), ('new', b)):
            res[name].append(timeit.timeit(lambda: p.act_one(obs, goal), number=2000) / 2000 * 1e6)
    print(t, 'old %.1f us, new %.1f us, ratio %.2f, max diff %.1e' % (min(res['old']), min(res['new']), min(res['new']) / min(res['old']),
          np.abs(a.act_one(obs, goal) - b.act_one(obs, goal)).max()))
