"""A learning curve with a single evaluation is not blank (plotting.plot_learning_curve)."""

from __future__ import annotations

import numpy as np

from ctr_policy.learning.plotting import plot_learning_curve


def _orange_pixels(path) -> int:
    import matplotlib.image

    image = matplotlib.image.imread(path)[..., :3]
    orange = np.array([1.0, 0.498, 0.055])  # tab:orange, the eval success series
    return int((np.abs(image - orange).max(axis=-1) < 0.08).sum())


def test_one_evaluation_is_drawn_as_a_marker(tmp_path):
    row = {"env_steps": 25000, "eval_success_rate": 0.5, "train_success_rate": 0.3, "eval_mean_error_mm": 2.0}
    plot_learning_curve([row], tmp_path / "one.png", "one point")
    # Baseline: the same figure with nothing to draw for the series (NaN): only its legend entry is orange.
    plot_learning_curve([{**row, "eval_success_rate": float("nan")}], tmp_path / "none.png", "one point")
    assert _orange_pixels(tmp_path / "one.png") > _orange_pixels(tmp_path / "none.png") + 20
