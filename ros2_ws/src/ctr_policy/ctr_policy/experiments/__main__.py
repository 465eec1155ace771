"""``python -m ctr_policy.experiments {run,worker,status,report} GRID.yaml``: train a grid, then draw its figures.

    python -m ctr_policy.experiments run experiments/paper_study.yaml --workers 2
    python -m ctr_policy.experiments run GRID.yaml --workers 2 --storage postgresql://user@host/ctr   # on each machine
    python -m ctr_policy.experiments status GRID.yaml
    python -m ctr_policy.experiments report GRID.yaml            # PNG + CSV into results/
"""

from __future__ import annotations

import argparse
import signal
import sys


def _interrupt(signum, frame):
    raise KeyboardInterrupt(f"signal {signum}")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m ctr_policy.experiments", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    for name, text in (("run", "enqueue the grid's cells and train them with local workers"),
                       ("worker", "one worker: train queued cells until none is left (what run starts)"),
                       ("status", "a line per cell: steps trained, budget, final success rate"),
                       ("report", "figures and tables of the grid into results/")):
        p = sub.add_parser(name, help=text)
        p.add_argument("grid", help="grid YAML file")
        p.add_argument("--runs-dir", default="", help="folder of the grid's cells (default: the grid's runs_dir, else runs/grids)")
        p.add_argument("--storage", default="", help="SQLAlchemy URL of the shared queue (default: sqlite in the grid folder)")
        if name == "run":
            p.add_argument("--workers", type=int, default=1, help="worker processes on this machine (one core each)")
            p.add_argument("--no-progress", action="store_true", help="no progress bar")
        if name == "worker":
            p.add_argument("--name", default="", help="worker name recorded on its trials")
        if name == "report":
            p.add_argument("--out", default="results", help="folder for PNG and CSV files")
            p.add_argument("--goals", type=int, default=500, help="held-out goals per final evaluation")
            p.add_argument("--only", nargs="*", default=None, help="figures to draw (default: all)")
    args = parser.parse_args(argv)
    from ctr_policy.experiments.grid import GridError, load_grid

    try:
        grid = load_grid(args.grid, args.runs_dir or None)
    except GridError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if args.command in ("run", "worker"):
        signal.signal(signal.SIGTERM, _interrupt)  # stop like Ctrl-C: children checkpoint, claims go back
        signal.signal(signal.SIGINT, _interrupt)
    if args.command == "run":
        if args.workers < 1:
            parser.error(f"--workers: must be >= 1, got {args.workers}")
        from ctr_policy.experiments.runner import run_local

        try:
            return run_local(grid, args.workers, args.storage, progress=not args.no_progress)
        except KeyboardInterrupt:
            print("stopped; run the same command again to resume", file=sys.stderr)
            return 130
    if args.command == "worker":
        from ctr_policy.experiments.runner import work

        try:
            print(f"worker trained {work(grid, args.storage, args.name)} cells", file=sys.stderr)
        except KeyboardInterrupt:
            print("worker stopped; its cell went back to the queue", file=sys.stderr)
            return 130
        return 0
    if args.command == "status":
        from ctr_policy.experiments.runner import status_rows

        rows = status_rows(grid)
        for r in rows:
            print(f"{r['cell']:60s} {r['steps']:>8}/{r['budget']:<8} {r['success_rate']!s:>6} {r['blocks']}")
        print(f"{sum(r['steps'] >= r['budget'] for r in rows)}/{len(rows)} cells finished")
        return 0
    from ctr_policy.experiments.report import report

    return report(grid, args.out, goals=args.goals, only=args.only)


if __name__ == "__main__":
    sys.exit(main())
