"""Checks of data that goes to or comes from files: safe torch loading, finite tensors, content digests.

* :func:`safe_torch_load` loads with ``torch.load(weights_only=True)`` only (tensors, numbers,
  strings, lists, dicts: no code runs while loading) and turns every failure into a
  :class:`DataFileError` that names the file and the problem in one line, without torch's advice
  to retry with ``weights_only=False``.
* :func:`non_finite_fields` / :func:`require_finite` find NaN or infinite values in the tensors and
  arrays of a nested payload and name them by their path (``agent.features.obs.mean``).
* :func:`payload_digest` is a sha256 of a payload's content (tensors by dtype, shape and bytes),
  so a policy file whose numbers were altered on disk is refused instead of silently used
  (torch's zip container keeps no checksum of its tensor data).
"""

from __future__ import annotations

import hashlib
import pickle
import re
import zipfile
from pathlib import Path
from typing import Iterator

import numpy as np
import torch


class DataFileError(ValueError):
    """A file that cannot be used; the message names the file and the problem."""


class NonFiniteError(ValueError):
    """A payload holds NaN or infinite values; the message names the tensor."""


_GLOBAL = re.compile(r"(?:unsupported GLOBAL|Unsupported global:\s*GLOBAL)\s+([\w.]+)", re.IGNORECASE)
_OPERAND = re.compile(r"Unsupported operand\s+(\d+)")


def safe_torch_load(path: str | Path, what: str = "file"):
    """``torch.load(path, weights_only=True)``; any failure raises :class:`DataFileError` naming ``path``."""
    path = Path(path)
    label = f"{what} {str(path)!r}"
    if not path.exists():
        raise DataFileError(f"{label}: file not found")
    if not path.is_file():
        raise DataFileError(f"{label}: not a regular file")
    with open(path, "rb") as fh:
        head = fh.read(4)
    if head != b"PK\x03\x04":  # torch.save's zip container; anything else (a raw pickle) is refused unread
        raise DataFileError(f"{label}: not a readable torch file (no zip archive: starts with {head!r})")
    try:
        return torch.load(path, map_location="cpu", weights_only=True)
    except pickle.UnpicklingError as exc:
        text = str(exc)
        found = _GLOBAL.search(text)
        if found:
            problem = f"holds a pickled object of type {found.group(1)}, which is not plain data"
        elif _OPERAND.search(text):
            problem = f"holds pickle instructions outside plain data (operand {_OPERAND.search(text).group(1)})"
        else:
            problem = "holds pickled content outside tensors and plain data"
        raise DataFileError(f"{label}: {problem}; refused (nothing in it was executed)") from None
    except (RuntimeError, zipfile.BadZipFile, EOFError, OSError, ValueError) as exc:
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        if "central directory" in first or "zip archive" in first:
            problem = "truncated or corrupted (not a complete torch zip archive)"
        else:
            problem = f"not a readable torch file ({type(exc).__name__}: {first[:200]})"
        raise DataFileError(f"{label}: {problem}") from None
    except Exception as exc:  # noqa: BLE001 - whatever else torch raises on bad bytes
        raise DataFileError(f"{label}: not a readable torch file ({type(exc).__name__})") from None


def _walk(obj, prefix: str) -> Iterator[tuple[str, object]]:
    """``(path, leaf)`` pairs of a nested dict / list / tuple, dict keys in sorted order."""
    if isinstance(obj, dict):
        for key in sorted(obj, key=str):
            yield from _walk(obj[key], f"{prefix}.{key}" if prefix else str(key))
    elif isinstance(obj, (list, tuple)):
        for i, item in enumerate(obj):
            yield from _walk(item, f"{prefix}[{i}]")
    else:
        yield prefix, obj


def non_finite_fields(obj, prefix: str = "") -> list[str]:
    """Paths of the floating-point tensors, arrays and floats of ``obj`` that hold NaN or +-inf."""
    bad = []
    for path, leaf in _walk(obj, prefix):
        if isinstance(leaf, torch.Tensor):
            if (leaf.is_floating_point() or leaf.is_complex()) and not bool(torch.isfinite(leaf).all()):
                count = int((~torch.isfinite(leaf)).sum())
                bad.append(f"{path} ({count} of {leaf.numel()} values)")
        elif isinstance(leaf, np.ndarray):
            if np.issubdtype(leaf.dtype, np.inexact) and not np.isfinite(leaf).all():
                bad.append(f"{path} ({int((~np.isfinite(leaf)).sum())} of {leaf.size} values)")
        elif isinstance(leaf, float) and not np.isfinite(leaf):
            bad.append(f"{path} ({leaf})")
    return bad


def require_finite(obj, what: str, prefix: str = "") -> None:
    """Raise :class:`NonFiniteError` naming the first tensors of ``obj`` that are not finite."""
    bad = non_finite_fields(obj, prefix)
    if bad:
        more = f" and {len(bad) - 3} more" if len(bad) > 3 else ""
        raise NonFiniteError(f"{what}: non-finite values in {', '.join(bad[:3])}{more}")


def payload_digest(obj) -> str:
    """sha256 (hex) of a nested payload: every leaf's path, then its dtype, shape and bytes (tensors,
    arrays) or its ``repr`` (numbers, strings, None)."""
    h = hashlib.sha256()
    for path, leaf in _walk(obj, ""):
        h.update(path.encode() + b"\x00")
        if isinstance(leaf, torch.Tensor):
            t = leaf.detach().cpu().contiguous()
            h.update(f"tensor {t.dtype} {tuple(t.shape)}\x00".encode())
            h.update(t.reshape(-1).view(torch.uint8).numpy().tobytes() if t.numel() else b"")
        elif isinstance(leaf, np.ndarray):
            a = np.ascontiguousarray(leaf)
            h.update(f"array {a.dtype.str} {a.shape}\x00".encode() + a.tobytes())
        else:
            h.update(repr(leaf).encode() + b"\x00")
    return h.hexdigest()
