"""A training checkpoint as one atomic unit: ``checkpoint.pt`` + ``replay.npz`` (+ ``policy.pt``).

Layout in the run folder::

    checkpoints/step_000000001500/   checkpoint.pt  replay.npz  policy.pt  manifest.json
    checkpoints/current -> step_000000001500
    checkpoint.pt -> checkpoints/current/checkpoint.pt     (and replay.npz, policy.pt likewise)

:func:`save_unit` writes every file of a new unit into ``checkpoints/<name>.tmp/`` (each file
fsynced), then ``manifest.json`` (size and sha256 of each file, and a sha256 of the manifest itself), renames the folder to its final
name and swaps the ``current`` symlink in one ``rename``: a process killed at any point leaves
either the previous unit or the new one current, never a mix (the failure this replaces: a kill
between the two writes left ``replay.npz`` ahead of ``checkpoint.pt``, and repeated kills
ratcheted it). Then older units and temporary files of interrupted saves are removed. A save that
fails (a full disk: torch's ``basic_ios::clear: iostream error``) removes its ``.tmp`` folder at
once and raises :class:`ctr_policy.storage.StorageError` naming the file; the previous unit stays current. The
top-level names are relative symlinks through ``current``, so readers of ``<run>/checkpoint.pt``
keep working. :func:`current_unit` verifies the manifest before a resume and raises
:class:`CheckpointError` naming the file on any mismatch. A run folder of the earlier layout
(plain files, no manifest) is still read.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
from pathlib import Path
from typing import Callable

from ctr_policy.storage import is_write_failure, remove_quietly, storage_error

CHECKPOINTS_DIR = "checkpoints"
MANIFEST_FORMAT = "ctr_policy.checkpoint/1"
CURRENT = "current"
MANIFEST = "manifest.json"
UNIT_FILES = ("checkpoint.pt", "replay.npz", "policy.pt")
# temporary files of this package's atomic writers (left behind only by a killed process)
TEMP_PATTERNS = ("checkpoint.pt.*.tmp", "policy.pt.*.tmp", "policy_best.pt.*.tmp", "replay.tmp.npz", "*.link.tmp",
                 "summary.json.tmp", "progress.csv.tmp")


class CheckpointError(ValueError):
    """A checkpoint that cannot be resumed from; the message names the file and the problem."""


def sha256_of(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _fsync(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _symlink_atomic(target: str, link: Path) -> None:
    """Point ``link`` at ``target`` (relative) in one rename, replacing a file or link already there."""
    tmp = link.with_name(link.name + ".link.tmp")
    if tmp.is_symlink() or tmp.exists():
        tmp.unlink()
    os.symlink(target, tmp)
    os.replace(tmp, link)


def remove_temporaries(run_dir: Path) -> list[Path]:
    """Delete what interrupted saves left behind: ``*.tmp`` unit folders, units that are not current,
    temporary files of the atomic writers. Returns what was removed."""
    removed: list[Path] = []
    for pattern in TEMP_PATTERNS:
        for path in run_dir.glob(pattern):
            path.unlink(missing_ok=True)
            removed.append(path)
    root = run_dir / CHECKPOINTS_DIR
    if root.is_dir():
        current = os.readlink(root / CURRENT) if (root / CURRENT).is_symlink() else None
        for path in root.iterdir():
            if path.name == CURRENT or path.name == current:
                continue
            if path.is_symlink() or path.is_file():
                path.unlink()
            else:
                shutil.rmtree(path, ignore_errors=True)
            removed.append(path)
    return removed


def save_unit(run_dir: str | Path, name: str, writers: dict[str, Callable[[Path], None]], info: dict | None = None) -> Path:
    """Write one checkpoint unit ``checkpoints/<name>/`` atomically and make it current.

    ``writers`` maps a file name (one of :data:`UNIT_FILES`) to a function that writes that file at
    the path it is given. ``info`` goes into the manifest. Returns the unit folder.
    """
    run_dir = Path(run_dir)
    root = run_dir / CHECKPOINTS_DIR
    root.mkdir(parents=True, exist_ok=True)
    current_link = root / CURRENT
    previous = os.readlink(current_link) if current_link.is_symlink() else None
    final_name, k = name, 1
    while final_name == previous or (root / final_name).exists():
        final_name, k = f"{name}-{k}", k + 1
    tmp = root / f"{final_name}.tmp"
    if tmp.exists():
        shutil.rmtree(tmp)
    path = tmp
    try:
        tmp.mkdir()
        files = {}
        for file_name, write in writers.items():
            if file_name not in UNIT_FILES:
                raise ValueError(f"checkpoint unit: unknown file {file_name!r}, expected one of {UNIT_FILES}")
            path = tmp / file_name
            write(path)
            _fsync(path)
            files[file_name] = {"size_bytes": path.stat().st_size, "sha256": sha256_of(path)}
        manifest = {"format": MANIFEST_FORMAT, "files": files, "info": info or {}}
        manifest["manifest_sha256"] = _manifest_digest(manifest)
        path = tmp / MANIFEST
        path.write_text(json.dumps(manifest, indent=2) + "\n")
        _fsync(tmp / MANIFEST)
        _fsync(tmp)
        path = root / final_name
        os.rename(tmp, root / final_name)
        path = current_link
        _symlink_atomic(final_name, current_link)  # the commit point
    except BaseException as exc:
        # Nothing half-written is kept (a full disk stays full otherwise); the previous unit stays current.
        remove_quietly(tmp)
        if not (current_link.is_symlink() and os.readlink(current_link) == final_name):
            remove_quietly(root / final_name)
        for leftover in root.glob("*.link.tmp"):
            remove_quietly(leftover)
        if is_write_failure(exc):
            raise storage_error(path, exc) from None
        raise
    _fsync(root)
    try:
        for file_name in files:
            link = run_dir / file_name
            target = f"{CHECKPOINTS_DIR}/{CURRENT}/{file_name}"
            if not (link.is_symlink() and os.readlink(link) == target):
                _symlink_atomic(target, link)
        _fsync(run_dir)
    except OSError as exc:  # after the commit point: the unit is current, its top-level link is not
        raise storage_error(run_dir / file_name, exc, "linking") from None
    finally:
        remove_temporaries(run_dir)
    return root / final_name


def _manifest_digest(manifest: dict) -> str:
    """sha256 of a manifest's content without its own digest (canonical JSON)."""
    body = {k: v for k, v in manifest.items() if k != "manifest_sha256"}
    return hashlib.sha256(json.dumps(body, sort_keys=True, separators=(",", ":")).encode()).hexdigest()


def current_unit(run_dir: str | Path, required: tuple[str, ...] = ("checkpoint.pt", "replay.npz")) -> Path | None:
    """The folder whose ``required`` files to resume from, verified; None if the run has no checkpoint.

    A unit (``checkpoints/current``) is checked against its manifest (every listed file present,
    same size and sha256); a run folder of the earlier layout (plain ``checkpoint.pt`` and
    ``replay.npz``, no manifest) is returned as it is. Raises :class:`CheckpointError` naming the file.
    """
    run_dir = Path(run_dir)
    link = run_dir / CHECKPOINTS_DIR / CURRENT
    if not link.is_symlink():
        legacy = run_dir / "checkpoint.pt"
        if legacy.is_symlink() or not legacy.exists():
            if legacy.is_symlink():
                raise CheckpointError(f"checkpoint {str(legacy)!r}: link without {CHECKPOINTS_DIR}/{CURRENT} (incomplete run folder)")
            return None
        missing = [n for n in required if not (run_dir / n).is_file()]
        if missing:
            raise CheckpointError(f"checkpoint {str(run_dir / missing[0])!r}: file not found (needed with checkpoint.pt)")
        return run_dir
    unit = link.resolve()
    manifest_path = unit / MANIFEST
    try:
        manifest = json.loads(manifest_path.read_text())
        files = manifest["files"]
        if not isinstance(files, dict):
            raise TypeError("'files' is not a mapping")
        if manifest.get("format") != MANIFEST_FORMAT:
            raise ValueError(f"format {manifest.get('format')!r}, expected {MANIFEST_FORMAT!r}")
        # Manifests written since the digest was added carry one over their own content: any edit is seen.
        if "manifest_sha256" in manifest and manifest["manifest_sha256"] != _manifest_digest(manifest):
            raise ValueError("its content does not match its manifest_sha256 (edited or damaged)")
    except FileNotFoundError:
        raise CheckpointError(f"checkpoint {str(manifest_path)!r}: file not found") from None
    except (ValueError, KeyError, TypeError) as exc:
        raise CheckpointError(f"checkpoint {str(manifest_path)!r}: malformed manifest ({exc})") from None
    for name in required:
        if name not in files:
            raise CheckpointError(f"checkpoint {str(manifest_path)!r}: lists no {name!r}")
    for name, entry in files.items():
        path = unit / name
        if not path.is_file():
            raise CheckpointError(f"checkpoint {str(path)!r}: file not found (listed in {MANIFEST})")
        try:
            size, digest = int(entry["size_bytes"]), str(entry["sha256"])
        except (KeyError, TypeError, ValueError):
            raise CheckpointError(f"checkpoint {str(manifest_path)!r}: malformed entry for {name!r}") from None
        if path.stat().st_size != size:
            raise CheckpointError(f"checkpoint {str(path)!r}: size {path.stat().st_size} B, the manifest says {size} B "
                                  "(truncated or replaced)")
        if sha256_of(path) != digest:
            raise CheckpointError(f"checkpoint {str(path)!r}: sha256 does not match the manifest (corrupted or replaced)")
    return unit


def load_checkpoint_state(run_dir: str | Path) -> tuple[Path, dict] | None:
    """``(unit folder, state dict of checkpoint.pt)`` of the verified current unit, or None if there is none.

    Loaded with ``weights_only=True`` (nothing in the file is executed); the agent's tensors must
    be finite. Raises :class:`CheckpointError` naming the file and the problem."""
    from ctr_policy.deploy.file_checks import DataFileError, non_finite_fields, safe_torch_load

    unit = current_unit(run_dir)
    if unit is None:
        return None
    path = unit / "checkpoint.pt"
    try:
        state = safe_torch_load(path, "checkpoint")
    except DataFileError as exc:
        raise CheckpointError(str(exc)) from None
    if not isinstance(state, dict):
        raise CheckpointError(f"checkpoint {str(path)!r}: expected a dict, got {type(state).__name__}")
    for key in ("agent", "env_steps", "episodes", "updates", "config"):
        if key not in state:
            raise CheckpointError(f"checkpoint {str(path)!r}: field {key!r} is missing")
    if not isinstance(state["config"], dict):
        raise CheckpointError(f"checkpoint {str(path)!r}: field 'config' is not a mapping")
    for key in ("env_steps", "episodes", "updates"):
        if not (isinstance(state[key], int) and not isinstance(state[key], bool) and state[key] >= 0):
            raise CheckpointError(f"checkpoint {str(path)!r}: field {key!r} must be an integer >= 0, got {state[key]!r}")
    bad = non_finite_fields(state["agent"], "agent")
    if bad:
        raise CheckpointError(f"checkpoint {str(path)!r}: non-finite values in {', '.join(bad[:3])}")
    return unit, state


REPLAY_KEYS = ("obs", "achieved", "goal", "action", "meta")


def load_replay(path: Path, buffer) -> dict:
    """The arrays of ``replay.npz`` checked against ``buffer`` (a :class:`HerReplayBuffer`): keys, shapes,
    dtypes, finite values, consistent ``meta`` (size, next index, episodes added). No pickles are
    loaded. Raises :class:`CheckpointError` naming the file and the field."""
    import zipfile

    import numpy as np

    label = f"replay {str(path)!r}"
    try:
        with np.load(path, allow_pickle=False) as npz:
            arrays = {k: npz[k] for k in npz.files}
    except FileNotFoundError:
        raise CheckpointError(f"{label}: file not found") from None
    except (ValueError, OSError, EOFError, zipfile.BadZipFile, KeyError, RuntimeError) as exc:
        raise CheckpointError(f"{label}: not a readable .npz file ({type(exc).__name__}: {str(exc)[:200]})") from None
    for key in REPLAY_KEYS:
        if key not in arrays:
            raise CheckpointError(f"{label}: field {key!r} is missing")
    meta = arrays["meta"]
    if meta.shape != (3,) or not np.issubdtype(meta.dtype, np.integer):
        raise CheckpointError(f"{label}: field 'meta' must be 3 integers (size, next index, episodes added), got {meta.dtype} {meta.shape}")
    size, next_index, added = (int(v) for v in meta)
    if not (0 <= size <= buffer.capacity and 0 <= next_index < max(buffer.capacity, 1) and added >= size):
        raise CheckpointError(f"{label}: field 'meta' inconsistent (size {size}, next index {next_index}, episodes added "
                              f"{added}; capacity {buffer.capacity} episodes)")
    for key in ("obs", "achieved", "goal", "action"):
        expected = (size, *getattr(buffer, key).shape[1:])
        array = arrays[key]
        if array.shape != expected:
            raise CheckpointError(f"{label}: field {key!r} has shape {array.shape}, expected {expected}")
        if not np.issubdtype(array.dtype, np.floating):
            raise CheckpointError(f"{label}: field {key!r} has dtype {array.dtype}, expected floating point")
        if not np.isfinite(array).all():
            raise CheckpointError(f"{label}: field {key!r} holds {int((~np.isfinite(array)).sum())} non-finite values")
    return arrays
