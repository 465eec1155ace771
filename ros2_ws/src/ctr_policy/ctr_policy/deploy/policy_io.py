"""Saved policies: weights only, loadable with ``torch.load(weights_only=True)`` and without the trainer.

A policy file holds the actor's weights, the normalisation statistics, the tube set it was
trained on, the step limits and the network shape. :class:`Policy` runs it on NumPy inputs.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from ctr_policy.deploy.actor import Actor, GoalFeatures
from ctr_policy.deploy.file_checks import DataFileError, payload_digest, require_finite, safe_torch_load
from ctr_policy.storage import atomic_replace

POLICY_FORMAT = "ctr_policy.policy/1"


class PolicyFileError(ValueError):
    """A policy file that cannot be used; the message names the file and the field."""


def atomic_torch_save(obj, path: str | Path) -> None:
    """Write ``obj`` to ``path`` via a uniquely named temporary file in the same folder and an atomic
    rename (:func:`ctr_policy.storage.atomic_replace`; mode 0644: policies and checkpoints are shared files)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_replace(path, unique=True) as tmp:
        torch.save(obj, tmp)


def policy_payload(features: GoalFeatures, actor: Actor, tubes: dict, env: dict, hidden_sizes, layer_norm: bool, extra: dict | None = None) -> dict:
    """The dict stored in a policy file (tensors, numbers, strings, lists and dicts only)."""
    return {
        "format": POLICY_FORMAT,
        "actor": {k: v.detach().clone() for k, v in actor.state_dict().items()},
        "features": features.stats(),
        "goal_delta_input": bool(features.goal_delta_input),
        "fine_delta_scale_m": float(features.fine_delta_scale_m),
        "extension_windows_m": list(features.extension_windows_m),
        "obs_dim": int(features.obs_dim),
        "goal_dim": int(features.goal_dim),
        "action_dim": int(actor.body[-1].out_features),
        "hidden_sizes": [int(h) for h in hidden_sizes],
        "layer_norm": bool(layer_norm),
        "tubes": tubes,
        "env": env,
        "extra": extra or {},
    }


class Policy:
    """A trained deterministic policy: ``act(obs, goal)`` -> actions in [-1, 1]."""

    def __init__(self, payload: dict, source: str = "<memory>"):
        for key in ("format", "actor", "features", "obs_dim", "goal_dim", "action_dim", "hidden_sizes", "tubes", "env"):
            if key not in payload:
                raise PolicyFileError(f"policy {source}: field {key!r} is missing")
        if payload["format"] != POLICY_FORMAT:
            raise PolicyFileError(f"policy {source}: format {payload['format']!r} is not {POLICY_FORMAT!r}")
        from ctr_policy.deploy.policy_validation import policy_payload_problem

        problem = policy_payload_problem(payload)
        if problem:  # one NaN weight or a zero std makes every action NaN: refuse at load time
            raise PolicyFileError(f"policy {source}: field {problem}")
        self.source = source
        self.tubes = payload["tubes"]
        self.env = payload["env"]
        self.extra = payload.get("extra", {})
        self.features = GoalFeatures(payload["obs_dim"], payload["goal_dim"], payload.get("goal_delta_input", False), payload.get("fine_delta_scale_m", 0.0), payload.get("extension_windows_m", ()))
        self.features.load_stats(payload["features"])
        self.actor = Actor(self.features.dim, payload["action_dim"], payload["hidden_sizes"], payload.get("layer_norm", False))
        try:
            self.actor.load_state_dict(payload["actor"])
        except RuntimeError as exc:
            raise PolicyFileError(f"policy {source}: field 'actor' does not match the stored network shape: {exc}") from exc
        self.actor.eval()
        self.obs_dim = payload["obs_dim"]
        self.action_dim = payload["action_dim"]

    @property
    def n_tubes(self) -> int:
        return self.action_dim // 2

    def act(self, obs: np.ndarray, goal: np.ndarray) -> np.ndarray:
        """Actions (..., 2n) in [-1, 1] for observations (..., 3n+3) and goals (..., 3) in metres."""
        obs = np.asarray(obs, np.float32)
        goal = np.asarray(goal, np.float32)
        if obs.shape[-1] != self.obs_dim:
            raise ValueError(f"obs: expected last dimension {self.obs_dim}, got {obs.shape}")
        if goal.shape[-1] != 3:
            raise ValueError(f"goal: expected last dimension 3, got {goal.shape}")
        with torch.no_grad():
            return self.actor(self.features(torch.from_numpy(obs), torch.from_numpy(goal))).numpy()


def save_policy(payload: dict, path: str | Path) -> None:
    """Atomically write a policy file with the sha256 of its content (``sha256``, checked on load).

    Refuses (:class:`ctr_policy.deploy.file_checks.NonFiniteError`, naming the tensor) a payload with NaN
    or infinite weights or normaliser statistics."""
    payload = {k: v for k, v in payload.items() if k != "sha256"}
    require_finite({"actor": payload.get("actor"), "features": payload.get("features")}, f"policy {str(path)!r}: refusing to save")
    atomic_torch_save({**payload, "sha256": payload_digest(payload)}, path)


def read_policy_payload(path: Path) -> dict:
    """The payload of a policy file: loaded with ``weights_only=True`` only (nothing in it runs), its
    ``sha256`` (files written before it have none) checked and removed. Raises
    :class:`PolicyFileError` naming the file and the problem (never torch's own advice)."""
    try:
        payload = safe_torch_load(path, "policy")
    except DataFileError as exc:
        raise PolicyFileError(str(exc).replace("not a readable torch file", "not a readable policy file")) from None
    if isinstance(payload, dict) and "sha256" in payload:
        stored = payload.pop("sha256")
        if stored != payload_digest(payload):
            raise PolicyFileError(f"policy {str(path)!r}: content does not match its sha256 (the file was altered or corrupted)")
    return payload


def load_policy(path: str | Path) -> Policy:
    """Load a policy file safely (``weights_only=True``); raises :class:`PolicyFileError` naming the problem."""
    path = Path(path)
    payload = read_policy_payload(path)
    if not isinstance(payload, dict):
        raise PolicyFileError(f"policy {str(path)!r}: expected a dict payload, got {type(payload).__name__}")
    try:
        policy = Policy(payload, source=repr(str(path)))
        # One forward pass on a neutral input: normaliser statistics of the wrong size (or any
        # other inconsistency the fields do not show) fail here, not in the first control step.
        action = policy.act(np.zeros((1, policy.obs_dim), np.float32), np.zeros((1, 3), np.float32))
    except PolicyFileError:
        raise
    except Exception as exc:  # a field of the wrong type or shape (a corrupted or hostile file)
        raise PolicyFileError(f"policy {str(path)!r}: invalid contents ({type(exc).__name__}: {exc})") from exc
    if action.shape != (1, policy.action_dim) or not np.all(np.isfinite(action)):
        raise PolicyFileError(f"policy {str(path)!r}: the network gives no finite action of size {policy.action_dim}")
    return policy
