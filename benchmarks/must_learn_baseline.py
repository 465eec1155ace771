"""Reference points for the must-learn test: an untrained actor, a robot that holds still, and the run.

Same held-out set as ``ctr_policy/test/test_must_learn.py`` (2 tubes, 200 goals, seed 20 201 000,
10 mm tolerance, paper's episode end). Usage:

    python benchmarks/must_learn_baseline.py            # untrained actors and holding still (seconds)
    python benchmarks/must_learn_baseline.py --train    # also the test's own run (about 2 min of CPU)
"""

import argparse
import importlib.util
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

from ctr_policy.learning.ddpg import DdpgAgent, DdpgSettings
from ctr_policy.evaluation.rollout import evaluate_actions
from ctr_policy.learning.train import Trainer

TEST_FILE = Path(__file__).resolve().parents[1] / "ros2_ws/src/ctr_policy/test/test_must_learn.py"


def must_learn_module():
    """The test module itself, so that the run here is the test's configuration, not a copy."""
    spec = importlib.util.spec_from_file_location("test_must_learn", TEST_FILE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--train", action="store_true", help="also run the must-learn test's training and print its figure")
    args = parser.parse_args()
    for seed in (3, 4, 5):
        torch.manual_seed(seed)
        agent = DdpgAgent(9, 3, 4, DdpgSettings(fine_delta_scale_m=0.002))
        r = evaluate_actions(agent.act, "paper2", goals=200, seed=20_201_000, tolerance_m=0.01)
        print(f"untrained actor, torch seed {seed}: reached {r['success_rate']:.3f}, held {r['held_success_rate']:.3f}")
    r = evaluate_actions(lambda o, g: np.zeros((o.shape[0], 4)), "paper2", goals=200, seed=20_201_000, tolerance_m=0.01)
    print(f"holding still: reached {r['success_rate']:.3f}")
    if args.train:
        module = must_learn_module()
        with tempfile.TemporaryDirectory() as out_dir:
            cpu_start, wall_start = time.process_time(), time.perf_counter()
            summary = Trainer(module.must_learn_config(out_dir)).run()
            cpu_s, wall_s = time.process_time() - cpu_start, time.perf_counter() - wall_start
        print(f"must-learn run: reached {summary['success_rate']:.3f} at 10 mm (threshold {module.MUST_LEARN_SUCCESS}), "
              f"{cpu_s:.0f} s CPU, {wall_s:.0f} s wall")


if __name__ == "__main__":
    main()
