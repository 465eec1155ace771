"""Workers that train a grid's cells, and the local pool behind ``experiments run --workers N``.

A worker loops: claim the next cell (:mod:`ctr_policy.experiments.queue`), train it as a child
process ``python -m ctr_policy.train <cell options> --resume`` with its output in the cell's
``train.log``, beat the claim's heartbeat meanwhile, and tell the result. The child gets SIGINT
when its worker dies (Linux ``PR_SET_PDEATHSIG``), so it writes a checkpoint and stops rather
than training on unowned. A worker stops when nothing is waiting and nothing else is running.
"""

from __future__ import annotations

import ctypes
import json
import os
import signal
import socket
import subprocess
import sys
import time

from ctr_policy.experiments import queue
from ctr_policy.experiments.grid import Grid, load_grid

PR_SET_PDEATHSIG = 1


def _die_with_parent() -> None:  # pragma: no cover - runs in the child before exec
    # A background job starts with SIGINT ignored, and Python then installs no KeyboardInterrupt
    # handler: restore the default so the death signal reaches the child's checkpoint-and-stop path.
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    try:
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGINT)
    except OSError:
        pass


def train_cell(grid: Grid, cell) -> int:
    """Train ``cell`` to its budget in a child process (resuming its checkpoint); the exit code."""
    folder = grid.cell_dir(cell)
    folder.mkdir(parents=True, exist_ok=True)
    info = {"grid": grid.name, "key": cell.key, "blocks": list(cell.blocks), "overrides": dict(cell.overrides),
            "command": "python -m ctr_policy.train " + " ".join(grid.train_argv(cell))}
    (folder / "cell.json").write_text(json.dumps(info, indent=2) + "\n")
    with open(folder / "train.log", "ab") as log:
        child = subprocess.Popen([sys.executable, "-m", "ctr_policy.learning.train", *grid.train_argv(cell)], stdout=log, stderr=subprocess.STDOUT,
                                 preexec_fn=_die_with_parent, env={**os.environ, "OMP_NUM_THREADS": "1"})
        try:
            return child.wait()
        except BaseException:
            child.send_signal(signal.SIGINT)
            child.wait()
            raise


def work(grid: Grid, storage_url: str = "", worker: str = "", poll_s: float = 5.0,
         heartbeat_interval_s: int = queue.HEARTBEAT_INTERVAL_S, grace_period_s: int = queue.GRACE_PERIOD_S) -> int:
    """Train cells until the grid's queue is empty; the number of cells this worker trained."""
    worker = worker or f"{socket.gethostname()}:{os.getpid()}"
    study = queue.open_study(grid, storage_url, heartbeat_interval_s, grace_period_s)
    cells = {c.key: c for c in grid.cells()}
    trained = 0
    while True:
        claim = queue.claim_next(study, worker)
        if claim is None:
            if not queue.others_running(study):
                return trained
            time.sleep(poll_s)  # another worker holds the last cells: wait for them to finish or go stale
            continue
        cell = cells.get(claim.cell_key)
        if cell is None:  # the grid file may have grown since this worker read it (a second `run` enqueued more)
            grid = load_grid(grid.path, grid.runs_dir)
            cells = {c.key: c for c in grid.cells()}
            cell = cells.get(claim.cell_key)
        if cell is None:  # a cell of an older version of the grid file
            study.tell(claim.number, state=queue.TrialState.FAIL)
            continue
        try:
            with queue.Heartbeat(study, claim.trial_id, heartbeat_interval_s):
                code = 0 if grid.is_done(cell) else train_cell(grid, cell)
        except KeyboardInterrupt:  # stopped: hand the cell back at once (it resumes from its checkpoint)
            queue.finish(study, claim, grid, cell, ok=False)
            raise
        queue.finish(study, claim, grid, cell, ok=(code == 0 and grid.is_done(cell)))
        trained += 1


def cell_steps(grid: Grid, cell) -> int:
    """Environment steps the cell has trained (its last progress row; its budget when done)."""
    if grid.is_done(cell):
        return cell.config.total_steps
    progress = grid.cell_dir(cell) / "progress.csv"
    try:
        last = progress.read_text().strip().splitlines()[-1].split(",")[0]
        return int(last)
    except (OSError, IndexError, ValueError):
        return 0


def run_local(grid: Grid, workers: int, storage_url: str = "", progress: bool = True, poll_s: float = 10.0) -> int:
    """Enqueue the grid and train it with ``workers`` worker processes on this machine; 0 when every cell finished."""
    from tqdm import tqdm

    study = queue.open_study(grid, storage_url)
    added = queue.enqueue_cells(study, grid)
    cells = grid.cells()
    total = sum(c.config.total_steps for c in cells)
    print(f"grid {grid.name}: {len(cells)} cells, {added} newly queued, {workers} workers, storage {storage_url or queue.default_storage_url(grid)}", file=sys.stderr)
    argv = [sys.executable, "-m", "ctr_policy.experiments", "worker", str(grid.path), "--runs-dir", str(grid.runs_dir)]
    if storage_url:
        argv += ["--storage", storage_url]
    logs = grid.root / "workers"
    logs.mkdir(parents=True, exist_ok=True)
    procs = [subprocess.Popen(argv + ["--name", f"{socket.gethostname()}-w{i}"], stdout=open(logs / f"worker{i}.log", "ab"),
                              stderr=subprocess.STDOUT, preexec_fn=_die_with_parent) for i in range(workers)]
    bar = tqdm(total=total, unit="step", disable=not progress, dynamic_ncols=True, desc=f"grid {grid.name}")
    try:
        while any(p.poll() is None for p in procs):
            done_steps = sum(cell_steps(grid, c) for c in cells)
            bar.n = done_steps
            bar.set_postfix(cells=f"{sum(grid.is_done(c) for c in cells)}/{len(cells)}")
            bar.refresh()
            try:  # wake when a worker ends (the last one: the grid is done), else redraw every poll_s
                next(p for p in procs if p.poll() is None).wait(timeout=poll_s)
            except (StopIteration, subprocess.TimeoutExpired):
                pass
    except KeyboardInterrupt:
        for p in procs:
            p.send_signal(signal.SIGINT)
        for p in procs:
            p.wait()
        raise
    finally:
        bar.close()
    unfinished = [c.key for c in cells if not grid.is_done(c)]
    if unfinished:
        print(f"grid {grid.name}: {len(unfinished)} cells unfinished: {', '.join(unfinished[:5])}{' ...' if len(unfinished) > 5 else ''}", file=sys.stderr)
        return 1
    print(f"grid {grid.name}: all {len(cells)} cells finished under {grid.root}", file=sys.stderr)
    return 0


def status_rows(grid: Grid) -> list[dict]:
    rows = []
    for cell in grid.cells():
        summary = grid.summary(cell) if grid.is_done(cell) else {}
        rows.append({"cell": cell.key, "blocks": ",".join(cell.blocks), "steps": cell_steps(grid, cell), "budget": cell.config.total_steps,
                     "success_rate": summary.get("success_rate", ""), "wall_s": summary.get("wall_s", "")})
    return rows
