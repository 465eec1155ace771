"""TensorBoard event files beside ``progress.csv``: every numeric column of a row as a scalar of the same name.

``tensorboard --logdir <run folder>`` (or a folder of runs) then shows the training log that
``progress.csv`` holds, column for column, against ``env_steps``. Written with
``torch.utils.tensorboard`` (needs the ``tensorboard`` package, pinned in requirements/python.txt);
without it training goes on and says once that no event file is written.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

STEP_COLUMN = "env_steps"


class ScalarLog:
    """Scalars of training-log rows into an event file in ``log_dir``.

    ``purge_step``: TensorBoard drops what earlier event files of the folder logged at or after this
    step (a resumed run passes 0 and logs its checkpoint's rows again, so that the events are the CSV's)."""

    def __init__(self, log_dir: Path, purge_step: int | None = None):
        self.log_dir = Path(log_dir)
        self.purge_step = purge_step
        self._writer = None
        self._unavailable = False

    def _open(self):
        if self._writer is None and not self._unavailable:
            try:
                from torch.utils.tensorboard import SummaryWriter
            except ImportError as exc:  # tensorboard not installed: the CSV stays the log
                self._unavailable = True
                print(f"warning: no TensorBoard event file ({exc}); pip install -r requirements/python.txt", file=sys.stderr)
                return None
            self._writer = SummaryWriter(str(self.log_dir), purge_step=self.purge_step)
        return self._writer

    def write(self, row: dict) -> None:
        """Every column of ``row`` that holds a finite number, at step ``row['env_steps']``, flushed."""
        writer = self._open()
        if writer is None:
            return
        step = int(row[STEP_COLUMN])
        for name, value in row.items():
            if name == STEP_COLUMN or isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                continue
            writer.add_scalar(name, float(value), step)
        writer.flush()

    def close(self) -> None:
        if self._writer is not None:
            self._writer.close()
            self._writer = None


def read_scalars(log_dir: Path) -> dict[str, list[tuple[int, float]]]:
    """``{tag: [(step, value), ...]}`` of the event files in ``log_dir``, as TensorBoard reads them (tests, reports)."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    acc = EventAccumulator(str(log_dir))
    acc.Reload()
    return {tag: [(e.step, e.value) for e in acc.Scalars(tag)] for tag in acc.Tags()["scalars"]}
