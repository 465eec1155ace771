"""Final evaluations of one grid cell's policy, cached in the cell folder (``report_eval.json``).

For the report: the held-out set of ``eval_seed`` (joint-uniform starts and goals) at every
evaluation tolerance (Fig. 6: the paper's stop-at-first-success error and success rate per
tolerance), the settled error (the policy acts for the whole episode), the same on
workspace-uniform goals, and the three Table 3 shapes (per-waypoint error, waypoints reached,
error settled on the last waypoint).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

CACHE_VERSION = 1


def _load(policy_path: Path):
    from ctr_policy.deploy.numpy_policy import NumpyPolicy
    from ctr_policy.deploy.policy_io import load_policy
    from ctr_sim.core.tubes import tubes_from_dict

    policy = load_policy(policy_path)
    return NumpyPolicy.from_policy(policy), tubes_from_dict(policy.tubes, source=str(policy_path))


def stop_errors_mm(errors_mm: np.ndarray, tolerance_mm: float) -> np.ndarray:
    """Final errors under the paper's stop-at-first-success rule, from the errors of an episode run to its end.

    ``errors_mm`` is (steps + 1, goals): the error before every command and after the last. A
    deterministic controller takes the same path with or without the stop until the stop, so the
    stopped error is the first error within the tolerance, else the last error; this gives every
    tolerance of Fig. 6 from one rollout (``test_experiments`` checks it against
    :func:`ctr_policy.evaluation.rollout.rollout` with ``stop_on_success=True``).
    """
    within = errors_mm <= tolerance_mm
    first = np.where(within.any(axis=0), within.argmax(axis=0), errors_mm.shape[0] - 1)
    return errors_mm[first, np.arange(errors_mm.shape[1])]


def tolerance_sweep(act, tubes, tolerances_mm, goals: int, seed: int, step_preset: str, goal_sampler: str = "joint") -> dict:
    """Stop-at-first-success success rate and final-error mean/std (mm) per tolerance, and the settled error."""
    from ctr_policy.evaluation.rollout import held_out_env, rollout

    env = held_out_env(tubes, goals, seed, step_preset, None, goal_sampler)
    tips: list = []
    rollout(act, env, 1e-3, stop_on_success=False, tip_path_m=tips)
    errors_mm = np.linalg.norm(np.stack(tips) - env.goal_m[None], axis=-1) * 1e3
    held_mm = errors_mm[-1]
    rows = []
    for tol_mm in tolerances_mm:
        error_mm = stop_errors_mm(errors_mm, float(tol_mm))
        rows.append({"tolerance_mm": float(tol_mm), "success_rate": float(np.mean(error_mm <= tol_mm)),
                     "mean_error_mm": float(np.mean(error_mm)), "std_error_mm": float(np.std(error_mm)),
                     "median_error_mm": float(np.median(error_mm))})
    return {"per_tolerance": rows, "settled_mean_error_mm": float(np.mean(held_mm)), "settled_median_error_mm": float(np.median(held_mm)),
            "settled_success_rate_1mm": float(np.mean(held_mm <= 1.0)), "settled_p95_error_mm": float(np.percentile(held_mm, 95))}


def track_shapes(tubes, policy=None, controller=None) -> list[dict]:
    """Table 3's circle, square and triangle from sim_node's default joints (as ``ctr_policy.evaluation.track_shapes``),
    followed by ``controller`` (or ``policy`` when it is None), 1 mm waypoint tolerance, 50
    settling commands on the last waypoint."""
    from ctr_policy.evaluation.track_shapes import path_metrics_mm, track_offline
    from ctr_policy.control.trajectories import SHAPES, shape_waypoints, tracking_stats_mm

    rows = []
    for shape in SHAPES:
        waypoints = shape_waypoints(shape, tubes)
        follower, tips = track_offline(policy, tubes, waypoints, 1e-3, settle_steps=50, controller=controller)
        rows.append({"shape": shape, **tracking_stats_mm(follower.errors_m), **path_metrics_mm(follower, tips, waypoints, 1e-3, 50),
                     "followed_m": np.asarray(follower.followed_m).tolist(), "target_m": waypoints.tolist()})
    return rows


def evaluate_controller(act, tubes, step_preset: str, tolerances_mm, goals: int, seed: int, policy=None) -> dict:
    """Every report figure of one controller: the tolerance sweep on joint-uniform goals, 1 mm on
    workspace-uniform goals, and the Table 3 shapes (followed by ``act``; ``policy`` gives their step preset)."""
    return {"joint": tolerance_sweep(act, tubes, tolerances_mm, goals, seed, step_preset, "joint"),
            "workspace": tolerance_sweep(act, tubes, [1.0], goals, seed, step_preset, "workspace"),
            "shapes": track_shapes(tubes, policy=policy, controller=None if act is policy else act)}


def cached(path: Path, settings: dict, compute) -> dict:
    """``path``'s JSON when it was written with ``settings``; else ``{"settings": settings, **compute()}``, written atomically."""
    try:
        data = json.loads(path.read_text())
        if data.get("settings") == settings:
            return data
    except (OSError, ValueError):
        pass
    data = {"settings": settings, **compute()}
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps(data))
    tmp.replace(path)
    return data


def evaluate_cell(cell_dir: Path, tolerances_mm, goals: int, seed: int) -> dict:
    """The cell's report evaluation, from the cache (``report_eval.json``) when it was made with the same settings and policy.

    The policy is named by the sha256 of its file, so a fresh clone (new modification times) reuses
    the committed evaluations instead of recomputing every cell."""
    from ctr_policy.learning.checkpoint_io import sha256_of

    policy_path = cell_dir / "policy.pt"
    settings = {"version": CACHE_VERSION, "tolerances_mm": [float(t) for t in tolerances_mm], "goals": int(goals), "seed": int(seed),
                "policy_sha256": sha256_of(policy_path)}

    def compute() -> dict:
        policy, tubes = _load(policy_path)
        return evaluate_controller(policy, tubes, (policy.env or {}).get("step_preset", "release"), tolerances_mm, goals, seed, policy)

    return cached(cell_dir / "report_eval.json", settings, compute)


def policy_label(policy) -> str:
    """What a policy is, from the training config saved in it: exploration type, hidden widths, steps trained,
    and the share of workspace-uniform training goals when there was one (e.g. "type4, 256x256x256, 100k steps")."""
    extra = getattr(policy, "extra", None) or {}
    config = extra.get("config") or {}
    parts = [str(config.get("noise_type", "?")), str(config.get("hidden_sizes", "?")).replace(",", "x")]
    steps = extra.get("env_steps")
    parts.append(f"{round(int(steps) / 1000)}k steps" if steps is not None else "? steps")
    if float(config.get("workspace_goal_fraction") or 0.0) > 0.0:
        parts.append(f"{float(config['workspace_goal_fraction']):g} workspace goals")
    return ", ".join(parts)


def evaluate_baselines(out_cache: Path, tube_sets, tolerances_mm, goals: int, seed: int) -> dict:
    """The same evaluation for the baselines beside the grid: the shipped policy of each tube set
    (``ctr_policy/policies``, labelled from its own training config) and the model-based Jacobian controller
    (:mod:`ctr_policy.control.jacobian_controller`, which knows the kinematics). Cached in ``out_cache``,
    keyed on the sha256 of each shipped policy file (a new release is evaluated anew)."""
    from ctr_policy.control.jacobian_controller import JacobianController
    from ctr_policy.deploy.policy_paths import default_policy_for
    from ctr_policy.learning.checkpoint_io import sha256_of
    from ctr_sim.core.limits import StepLimits
    from ctr_sim.core.tubes import resolve_tubes

    paths = {name: default_policy_for(name) for name in tube_sets}
    settings = {"version": CACHE_VERSION, "tolerances_mm": [float(t) for t in tolerances_mm], "goals": int(goals), "seed": int(seed),
                "tube_sets": list(tube_sets), "policy_sha256": {name: sha256_of(path) for name, path in paths.items()}}

    def compute() -> dict:
        rows = {}
        for name in tube_sets:
            path = paths[name]
            policy, tubes = _load(path)
            rows[f"shipped:{name}"] = {"tubes": name, "controller": f"shipped policy ({path.name}, {policy_label(policy)})",
                                       **evaluate_controller(policy, tubes, "release", tolerances_mm, goals, seed, policy)}
            tubes = resolve_tubes(name)
            jacobian = JacobianController(tubes, StepLimits.preset("release"))
            rows[f"jacobian:{name}"] = {"tubes": name, "controller": "Jacobian (model-based)",
                                        **evaluate_controller(jacobian, tubes, "release", tolerances_mm, goals, seed)}
        return {"rows": rows}

    return cached(out_cache, settings, compute)
