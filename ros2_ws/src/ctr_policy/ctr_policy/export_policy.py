"""``python -m ctr_policy.export_policy RUN_DIR [--out FILE]``: write the weights-only policy of a run's last checkpoint.

Useful when a run was stopped before it wrote ``policy.pt``; the checkpoint's configuration
rebuilds the trainer, so the exported file is the same as the one the run would have written.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path

import torch

from ctr_policy.config import TrainConfig
from ctr_policy.policy_io import save_policy
from ctr_policy.train import Trainer


# Options added after some runs were made, with the value those runs effectively used.
LEGACY_DEFAULTS = {"fine_delta_scale_m": 0.0}


def export(run_dir: Path, out: Path) -> dict:
    state = torch.load(run_dir / "checkpoint.pt", map_location="cpu", weights_only=True)
    fields = {f.name for f in dataclasses.fields(TrainConfig)}
    stored = {**LEGACY_DEFAULTS, **state["config"]}
    config = TrainConfig(**{k: v for k, v in stored.items() if k in fields})
    config.out_dir = str(run_dir)
    config.progress = False
    trainer = Trainer(config)
    trainer.load_checkpoint()
    evaluation = trainer.evaluate()
    save_policy(trainer.policy_payload(evaluation), out)
    return {"policy": str(out), "env_steps": trainer.env_steps, **evaluation}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dir", type=Path)
    parser.add_argument("--out", type=Path, default=None, help="default: RUN_DIR/policy.pt")
    args = parser.parse_args(argv)
    print(json.dumps(export(args.run_dir, args.out or args.run_dir / "policy.pt")))
    return 0


if __name__ == "__main__":
    sys.exit(main())
