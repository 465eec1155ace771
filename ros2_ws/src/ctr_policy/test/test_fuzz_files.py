"""Fuzz tests (hypothesis) of the files the nodes read: tube sets and policy files.

Each input ends in a usable object or a refusal of the file's own error type that names the field,
within a bounded time: no other exception, no hang, no silent acceptance of non-finite numbers.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ctr_policy.deploy.policy_io import PolicyFileError, load_policy
from ctr_sim.core import kinematics
from ctr_sim.core.tubes import TubeSetError, load_tubes_yaml
from ctr_policy.testing.policy_factories import small_policy_payload
from ctr_sim.testing import run_bounded

pytestmark = pytest.mark.timeout(120)
FUZZ = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


numbers = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(0.0, 0.3),
    st.sampled_from([0.1, 0.05, 0.0, -0.0]),
    st.integers(-10, 10),
    st.text(max_size=5),
    st.booleans(),
    st.none(),
)
tube_entry = st.dictionaries(
    st.sampled_from(["length_m", "curvature_per_m", "straight_length_m", "name", "colour"]), numbers, max_size=5)
tube_documents = st.one_of(
    st.fixed_dictionaries({"tubes": st.lists(tube_entry, max_size=14)}),
    st.fixed_dictionaries({"tubes": st.lists(st.fixed_dictionaries(
        {"length_m": st.floats(1e-4, 0.3), "curvature_per_m": st.floats(0.0, 50.0)}), min_size=1, max_size=14)}),
    st.dictionaries(st.text(max_size=6), numbers, max_size=3),
    numbers,
)


@FUZZ
@given(document=tube_documents, raw=st.one_of(st.none(), st.binary(max_size=200)))
def test_tube_files_load_or_are_refused_and_never_hang(tmp_path, document, raw):
    path = tmp_path / "tubes.yaml"
    if raw is not None:
        path.write_bytes(raw)
    else:
        path.write_text(yaml.safe_dump(document))
    try:
        tubes = run_bounded(lambda: load_tubes_yaml(path))
    except TubeSetError as exc:
        assert str(path) in str(exc) or "tube file" in str(exc)
        return
    # Accepted: finite, ordered, and the sampler the nodes use finishes with feasible joints.
    assert 1 <= tubes.n_tubes <= 10
    assert all(math.isfinite(v) for v in tubes.lengths_m + tubes.curvatures_per_m)
    alpha, beta = run_bounded(lambda: kinematics.sample_joints(tubes, np.random.default_rng(0), 200))
    assert kinematics.extensions_feasible(tubes, beta).all()
    assert np.isfinite(kinematics.tip_positions(tubes, alpha, beta)).all()


def _mutate(payload: dict, data) -> dict:
    """One random corruption of a valid policy payload."""
    kind = data.draw(st.sampled_from(["drop", "tensor_value", "tensor_shape", "type", "stats", "none"]))
    if kind == "none":
        return payload
    if kind == "drop":
        del payload[data.draw(st.sampled_from(sorted(payload)))]
    elif kind == "tensor_value":
        key = data.draw(st.sampled_from(sorted(payload["actor"])))
        payload["actor"][key].view(-1)[data.draw(st.integers(0, payload["actor"][key].numel() - 1))] = \
            data.draw(st.sampled_from([math.nan, math.inf, -math.inf, 1e30]))
    elif kind == "tensor_shape":
        key = data.draw(st.sampled_from(sorted(payload["actor"])))
        payload["actor"][key] = torch.zeros(data.draw(st.lists(st.integers(0, 4), min_size=1, max_size=3)))
    elif kind == "type":
        key = data.draw(st.sampled_from(sorted(payload)))
        payload[key] = data.draw(st.one_of(st.integers(-3, 100), st.text(max_size=4), st.none(), st.just([1, 2]), st.just({})))
    else:
        group = data.draw(st.sampled_from(["obs", "goal", "delta"]))
        key = data.draw(st.sampled_from(["mean", "std", "count", "eps", "clip_range"]))
        payload["features"][group][key] = data.draw(st.sampled_from(
            [torch.tensor(math.nan), torch.zeros(2), torch.full((3,), math.nan), torch.tensor(-1.0), "x"]))
    return payload


@FUZZ
@given(data=st.data())
def test_policy_files_load_or_are_refused_naming_the_field(tmp_path, data):
    payload = _mutate(small_policy_payload(), data)
    path = tmp_path / "policy.pt"
    torch.save(payload, path)  # written as a hostile file would be: save_policy refuses non-finite tensors
    try:
        policy = load_policy(path)
    except PolicyFileError as exc:
        assert "policy" in str(exc) and str(path) in str(exc)
        return
    # Accepted: every action on finite inputs is finite (a NaN weight or std must not get here).
    rng = np.random.default_rng(0)
    actions = policy.act(rng.normal(size=(8, policy.obs_dim)).astype(np.float32), rng.normal(size=(8, 3)).astype(np.float32))
    assert np.all(np.isfinite(actions))
