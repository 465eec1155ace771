"""DDPG + HER learner, exploration strategies and ROS nodes for concentric tube robot control."""

import os

# Torch's OpenMP runtime (libgomp) lets idle worker threads spin. With training on every core (TrainConfig.threads 0,
# the default) and any other process running, a small 2-thread training took 220 s instead of 10 s; with passive
# waiting it took 12 s, and a 3 x 256 update on an idle machine was no slower (docs/fit.md, Session 21). libgomp reads
# this when torch loads, so it is set before any module here imports torch; a value the user set wins.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
