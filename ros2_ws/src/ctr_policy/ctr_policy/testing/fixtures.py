"""ctr_policy's pytest fixtures, beside ctr_sim.testing's (``pytest_plugins = ["ctr_sim.testing",
"ctr_policy.testing.fixtures"]`` in a suite's conftest.py).

* ``stand_in_policy``: policy_node loads :class:`~ctr_policy.testing.policy_factories.JacobianPolicy`
  instead of its policy file (set ``.n_tubes`` / ``.gain`` of the returned object before making a node);
* ``policy_graph``: a factory ``policy_graph(**kw)`` of :class:`~ctr_policy.testing.policy_graph.PolicyGraph`
  on the test's ``ros_context``; every graph it made is closed after the test.
"""

from __future__ import annotations

import pytest

from ctr_policy.testing.policy_factories import StandInPolicy, use_stand_in_policy


@pytest.fixture
def stand_in_policy(monkeypatch) -> StandInPolicy:
    return use_stand_in_policy(monkeypatch)


@pytest.fixture
def policy_graph(ros_context):
    from ctr_policy.testing.policy_graph import PolicyGraph

    graphs = []

    def make(**kwargs) -> PolicyGraph:
        graphs.append(PolicyGraph(ros_context, **kwargs))
        return graphs[-1]

    yield make
    for graph in reversed(graphs):
        graph.close()
