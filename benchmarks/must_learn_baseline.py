"""Reference points for the must-learn test: an untrained actor and a robot that holds still.

Same held-out set as ``ctr_policy/test/test_must_learn.py`` (2 tubes, 200 goals, seed 20 201 000,
10 mm tolerance, paper's episode end). Usage: python benchmarks/must_learn_baseline.py
"""

import numpy as np
import torch

from ctr_policy.ddpg import DdpgAgent, DdpgSettings
from ctr_policy.evaluation import evaluate_actions


def main():
    for seed in (3, 4, 5):
        torch.manual_seed(seed)
        agent = DdpgAgent(9, 3, 4, DdpgSettings(fine_delta_scale_m=0.002))
        r = evaluate_actions(agent.act, "paper2", goals=200, seed=20_201_000, tolerance_m=0.01)
        print(f"untrained actor, torch seed {seed}: reached {r['success_rate']:.3f}, held {r['held_success_rate']:.3f}")
    r = evaluate_actions(lambda o, g: np.zeros((o.shape[0], 4)), "paper2", goals=200, seed=20_201_000, tolerance_m=0.01)
    print(f"holding still: reached {r['success_rate']:.3f}")


if __name__ == "__main__":
    main()
