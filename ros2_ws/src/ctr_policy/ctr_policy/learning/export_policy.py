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

from ctr_policy.learning.checkpoint_io import CheckpointError, load_checkpoint_state
from ctr_policy.learning.config import TrainConfig
from ctr_policy.deploy.file_checks import NonFiniteError
from ctr_policy.deploy.policy_io import save_policy
from ctr_policy.learning.train import Trainer


# Options added after some runs were made, with the value those runs effectively used.
LEGACY_DEFAULTS = {"fine_delta_scale_m": 0.0}


def export(run_dir: Path, out: Path) -> dict:
    loaded = load_checkpoint_state(run_dir)
    if loaded is None:
        raise CheckpointError(f"checkpoint {str(run_dir / 'checkpoint.pt')!r}: file not found")
    _, state = loaded
    fields = {f.name for f in dataclasses.fields(TrainConfig)}
    stored = {**LEGACY_DEFAULTS, **state["config"]}
    try:
        config = TrainConfig(**{k: v for k, v in stored.items() if k in fields})
    except (TypeError, ValueError) as exc:
        raise CheckpointError(f"checkpoint {str(run_dir / 'checkpoint.pt')!r}: field 'config' is invalid ({exc})") from None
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
    try:
        print(json.dumps(export(args.run_dir, args.out or args.run_dir / "policy.pt")))
    except (CheckpointError, NonFiniteError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
