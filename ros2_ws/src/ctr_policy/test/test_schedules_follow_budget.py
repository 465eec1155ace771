"""The goal-tolerance curriculum follows the run's budget unless a length is given (issue 14)."""

import pytest

from ctr_policy.learning.config import TrainConfig, config_from_args
from ctr_policy.learning.train import Trainer


@pytest.mark.parametrize("total_steps", [36_000, 100_000, 500_000])
def test_default_decay_is_a_fraction_of_the_budget(total_steps):
    config = TrainConfig(total_steps=total_steps)
    assert config.tolerance_decay_steps == 0
    assert config.tolerance_decay_steps_for_run() == round(0.6 * total_steps)


def test_explicit_decay_length_wins():
    config = TrainConfig(total_steps=100_000, tolerance_decay_steps=300_000)
    assert config.tolerance_decay_steps_for_run() == 300_000


def test_trainer_schedule_reaches_the_final_tolerance_at_the_fraction(tmp_path):
    config = TrainConfig(total_steps=50_000, tolerance_decay_fraction=0.5, out_dir=str(tmp_path), progress=False)
    schedule = Trainer(config).schedule
    assert schedule.decay_steps == 25_000
    assert schedule.tolerance_m(0) == pytest.approx(config.tolerance_initial_mm * 1e-3)
    assert schedule.tolerance_m(25_000) == pytest.approx(config.tolerance_final_mm * 1e-3)
    assert schedule.tolerance_m(12_500) > schedule.tolerance_m(25_000)


@pytest.mark.parametrize("flags, field", [
    (["--tolerance-decay-steps", "-1"], "--tolerance-decay-steps"),
    (["--tolerance-decay-fraction", "0"], "--tolerance-decay-fraction"),
    (["--tolerance-decay-fraction", "1.5"], "--tolerance-decay-fraction"),
])
def test_bad_schedule_values_are_refused_naming_the_flag(flags, field, capsys):
    with pytest.raises(SystemExit):
        config_from_args(flags)
    assert field in capsys.readouterr().err
