"""An experiment grid: a YAML file of training-run cells, each cell one ``ctr_policy.learning.train`` run.

A grid file has a ``name``, a ``base`` of :class:`ctr_policy.learning.config.TrainConfig` fields shared by
every cell, and ``blocks``: each block ``set``s some fields and ``vary``s others over lists; the
block's cells are the Cartesian product of its ``vary`` lists. Cells of different blocks with the
same resolved configuration are one cell (so a curriculum block can share the exploration block's
exponential-schedule runs). Example (``experiments/paper_study.yaml``)::

    name: paper_study
    base: {total_steps: 60000, eval_interval: 5000}
    blocks:
      exploration:
        vary: {noise_type: [type1, type2, type3, type4], tubes: [paper2, paper3, paper4], seed: [1, 2, 3]}
      curriculum:
        set: {tubes: paper2, noise_type: type4}
        vary: {tolerance_schedule: [constant, linear, exponential], seed: [1, 2, 3]}

Every cell lives in ``<runs_dir>/<grid name>/cells/<label>-<hash>/`` where the hash is taken over
the cell's options that differ from the defaults, so the folder of a configuration does not
change when ``TrainConfig`` gains an option, and a finished cell (``summary.json`` at
``total_steps``) is recognised wherever it came from. (A changed *default* is not seen: the
folder's ``cell.json`` and ``config.json`` record what a cell ran with.)
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
from dataclasses import dataclass
from pathlib import Path

import yaml

from ctr_policy.learning.config import TrainConfig

# Fields that belong to the runner, not to a cell's identity.
RUNNER_FIELDS = ("out_dir", "resume", "progress", "threads")
LABEL_FIELDS = ("tubes", "noise_type", "tolerance_schedule", "seed")


class GridError(ValueError):
    """A malformed grid file; the message names the file and the field."""


@dataclass(frozen=True)
class Cell:
    """One training run of a grid: the fields that differ from :class:`TrainConfig`'s defaults."""

    overrides: tuple[tuple[str, object], ...]
    blocks: tuple[str, ...]

    @property
    def config(self) -> TrainConfig:
        return TrainConfig(**dict(self.overrides))

    @property
    def key(self) -> str:
        """``<tubes>-<noise>-<schedule>-seed<n>-<8 hex>``: the cell's folder name; the hash is over the
        options that differ from :class:`TrainConfig`'s defaults (recorded in the folder's ``cell.json``)."""
        config = dataclasses.asdict(self.config)
        defaults = dataclasses.asdict(TrainConfig())
        # identity = the options that differ from the defaults: stable when TrainConfig gains a field
        identity = {k: v for k, v in config.items() if k not in RUNNER_FIELDS and v != defaults[k]}
        digest = hashlib.sha256(json.dumps(identity, sort_keys=True).encode()).hexdigest()[:8]
        label = "-".join(f"seed{config['seed']}" if k == "seed" else str(config[k]).replace("/", "_") for k in LABEL_FIELDS)
        return f"{label}-{digest}"

    def value(self, field: str):
        return getattr(self.config, field)


@dataclass(frozen=True)
class Grid:
    """A parsed grid file."""

    name: str
    path: Path
    base: dict
    blocks: dict[str, dict]
    runs_dir: Path
    report: dict

    @property
    def root(self) -> Path:
        return self.runs_dir / self.name

    def cells(self) -> list[Cell]:
        """Every distinct cell, in block order then product order."""
        by_key: dict[str, Cell] = {}
        for block_name, block in self.blocks.items():
            fixed = {**self.base, **block.get("set", {})}
            axes = block.get("vary", {})
            names = list(axes)
            for values in itertools.product(*(axes[n] for n in names)):
                overrides = {**fixed, **dict(zip(names, values))}
                cell = Cell(tuple(sorted(overrides.items())), (block_name,))
                known = by_key.get(cell.key)
                by_key[cell.key] = cell if known is None else dataclasses.replace(known, blocks=known.blocks + (block_name,))
        return list(by_key.values())

    def block_cells(self, block: str) -> list[Cell]:
        return [c for c in self.cells() if block in c.blocks]

    def cell_dir(self, cell: Cell) -> Path:
        return self.root / "cells" / cell.key

    def summary(self, cell: Cell) -> dict:
        """The cell's ``summary.json`` (what ``ctr_policy.learning.train`` writes at the end), or {} while there is none."""
        try:
            data = json.loads((self.cell_dir(cell) / "summary.json").read_text())
        except (OSError, ValueError):
            return {}
        return data if isinstance(data, dict) else {}

    def is_done(self, cell: Cell) -> bool:
        """True when the cell's ``summary.json`` says it trained to ``total_steps``."""
        try:
            return int(self.summary(cell)["env_steps"]) >= cell.config.total_steps
        except (KeyError, TypeError, ValueError):
            return False

    def train_argv(self, cell: Cell) -> list[str]:
        """The ``python -m ctr_policy.train`` arguments of ``cell`` (resumable, no progress bar). A grid's options
        are relative to TrainConfig's defaults (``--recipe base``), so that its cells do not change with the default recipe."""
        argv = ["--recipe", "base"]
        for name, value in cell.overrides:
            flag = "--" + name.replace("_", "-")
            if isinstance(value, bool):
                argv.append(flag if value else "--no-" + name.replace("_", "-"))
            else:
                argv += [flag, str(value)]
        return argv + ["--out-dir", str(self.cell_dir(cell)), "--resume", "--no-progress", "--threads", "1"]


def _check_fields(mapping, where: str) -> dict:
    if mapping is None:
        return {}
    if not isinstance(mapping, dict):
        raise GridError(f"{where}: must be a mapping of training options, got {type(mapping).__name__}")
    fields = {f.name: f for f in dataclasses.fields(TrainConfig)}
    for name, value in mapping.items():
        if name not in fields or name in RUNNER_FIELDS:
            raise GridError(f"{where}.{name}: not a training option of ctr_policy.learning.train (see python -m ctr_policy.train --help)")
        default = fields[name].default
        values = value if where.endswith(".vary") else [value]
        if where.endswith(".vary") and (not isinstance(value, list) or not value):
            raise GridError(f"{where}.{name}: must be a non-empty list of values")
        for v in values:
            ok = isinstance(v, type(default)) and not (isinstance(v, bool) and not isinstance(default, bool))
            if isinstance(default, float) and isinstance(v, int) and not isinstance(v, bool):
                ok = True
            if not ok:
                raise GridError(f"{where}.{name}: expected {type(default).__name__}, got {v!r}")
    return dict(mapping)


def load_grid(path: str | Path, runs_dir: str | Path | None = None) -> Grid:
    """Parse and check a grid file; :class:`GridError` names the file and the field of any problem."""
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise GridError(f"grid {str(path)!r}: cannot be read as YAML ({exc})") from None
    if not isinstance(data, dict):
        raise GridError(f"grid {str(path)!r}: must be a mapping with name, base and blocks")
    unknown = set(data) - {"name", "base", "blocks", "runs_dir", "report"}
    if unknown:
        raise GridError(f"grid {str(path)!r}: unknown keys {sorted(unknown)} (expected name, base, blocks, runs_dir, report)")
    name = data.get("name")
    if not isinstance(name, str) or not name or "/" in name:
        raise GridError(f"grid {str(path)!r}: name must be a non-empty string without '/'")
    where = f"grid {str(path)!r}"
    base = _check_fields(data.get("base"), f"{where}: base")
    blocks_in = data.get("blocks")
    if not isinstance(blocks_in, dict) or not blocks_in:
        raise GridError(f"{where}: blocks must be a non-empty mapping of block name to set/vary")
    blocks = {}
    for block_name, block in blocks_in.items():
        if not isinstance(block, dict) or set(block) - {"set", "vary"}:
            raise GridError(f"{where}: blocks.{block_name}: must be a mapping with 'set' and/or 'vary'")
        blocks[str(block_name)] = {"set": _check_fields(block.get("set"), f"{where}: blocks.{block_name}.set"),
                                   "vary": _check_fields(block.get("vary"), f"{where}: blocks.{block_name}.vary")}
    report = data.get("report") or {}
    if not isinstance(report, dict):
        raise GridError(f"{where}: report must be a mapping")
    grid = Grid(name, path, base, blocks, Path(runs_dir or data.get("runs_dir") or "runs/grids"), report)
    for cell in grid.cells():
        try:
            _validate_config(cell.config)
        except ValueError as exc:
            raise GridError(f"{where}: cell {cell.key}: {exc}") from None
    return grid


def _validate_config(config: TrainConfig) -> None:
    """The checks of ``ctr_policy.learning.train``'s parser, on a config built in code."""
    from ctr_policy.learning.config import config_problems

    problems = config_problems(config)
    if problems:
        raise ValueError("; ".join(problems))
