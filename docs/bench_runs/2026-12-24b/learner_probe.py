"""Probe of 2026-12-24: HER sample and batch_tensors alone (us per call, CPU clock), then ours and bare with and without
torch.set_flush_denormal, 4 s each, shipped sizes (3 tubes, 3 x 256, TD3 recipe). From the repository root, after source scripts/env.sh:
    python docs/bench_runs/2026-12-24b/learner_probe.py
"""
import os, sys, time
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
sys.path.insert(0, "benchmarks")
import torch
torch.set_num_threads(1)
import bench_learner as bl
import numpy as np
fn, in_dim, act_dim = bl.ours_update_fn(3, (256,256,256), 256, twin=True, td3=True, policy_average_tau=0.0002, action_l2=0.1)
# time the sample alone
cl = fn.__closure__
agent = [c.cell_contents for c in cl if type(c.cell_contents).__name__ == "DdpgAgent"][0]
buf = [c.cell_contents for c in cl if type(c.cell_contents).__name__ == "HerReplayBuffer"][0]
t = time.process_time(); n = 0
while time.process_time() - t < 2: buf.sample(256, 1e-3); n += 1
print("sample us", (time.process_time() - t) / n * 1e6)
b = buf.sample(256, 1e-3)
t = time.process_time(); n = 0
while time.process_time() - t < 2: agent.batch_tensors(b); n += 1
print("batch_tensors us", (time.process_time() - t) / n * 1e6)
bare = bl.bare_update_fn(in_dim, act_dim, (256,256,256), 256, twin=True, td3=True)
for fd in (False, True, False, True):
    torch.set_flush_denormal(fd)
    o = bl.rate(fn, 4, time.process_time); b_ = bl.rate(bare, 4, time.process_time)
    print("flush_denormal", fd, "ours", round(o,1), "bare", round(b_,1), "ratio", round(b_/o, 3))
