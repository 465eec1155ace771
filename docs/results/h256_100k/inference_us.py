import time, numpy as np, os
from ctr_policy.deploy.numpy_policy import load_numpy_policy
rows = []
for label, p in (("shipped paper3 (3 x 128)", "ros2_ws/src/ctr_policy/policies/paper3.pt"),
                 ("h256_100k paper3 seed 2 (3 x 256)", "docs/results/h256_100k/cells/paper3-type4-exponential-seed2-1b85ad94/policy.pt")):
    pol = load_numpy_policy(p)
    rot = np.array([0.1, -0.2, 0.3]); ext = np.array([-0.05, -0.03, -0.01]); tip = np.array([0.01, 0.0, 0.1]); goal = np.array([0.012, 0.001, 0.1])
    best = []
    for r in range(7):
        t = time.perf_counter()
        for _ in range(20000): pol.act_state(rot, ext, tip, goal)
        best.append((time.perf_counter() - t) / 20000 * 1e6)
    print(f"{label}: {min(best):.1f} us per act_state (min of 7 x 20000), median {sorted(best)[3]:.1f}; load {os.getloadavg()[0]:.2f}")
