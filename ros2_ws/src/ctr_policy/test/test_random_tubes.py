"""Random tube sets (issue #32, item 3): feasible by construction, in the issue's ranges, reproducible from the
seeds, and the ten sets in experiments/tube_sets are exactly what the generator writes for seeds 1-10."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from ctr_policy.fitting.random_tubes import main, random_tube_set
from ctr_sim.core.tubes import tubes_from_dict

REPO_SETS = Path(__file__).resolve().parents[4] / "experiments" / "tube_sets"


@pytest.mark.parametrize("seed", range(200))
def test_every_seed_gives_a_valid_set_in_range(seed):
    data = random_tube_set(seed)
    tubes = tubes_from_dict(data, source=f"seed {seed}")  # raises naming the field if infeasible
    assert 2 <= tubes.n_tubes <= 4
    lengths = tubes.lengths_m
    assert all(0.020 <= length <= 0.200 for length in lengths)
    assert all(a - b >= 0.010 - 1e-9 for a, b in zip(lengths, lengths[1:]))
    assert all(2.0 <= k <= 20.0 for k in tubes.curvatures_per_m)


def test_a_seed_is_reproducible_and_seeds_differ():
    assert random_tube_set(5) == random_tube_set(5)
    assert random_tube_set(5) != random_tube_set(6)
    assert {len(random_tube_set(s)["tubes"]) for s in range(30)} == {2, 3, 4}
    assert len(random_tube_set(5, n_tubes=4)["tubes"]) == 4


def test_the_committed_sets_are_the_generators_output(tmp_path):
    if not REPO_SETS.is_dir():
        pytest.skip("not run from a repository checkout")
    assert main(["--seeds", "1-10", "--out", str(tmp_path)]) == 0
    for seed in range(1, 11):
        name = f"random_{seed:02d}.yaml"
        assert yaml.safe_load((REPO_SETS / name).read_text()) == yaml.safe_load((tmp_path / name).read_text()) == random_tube_set(seed)
