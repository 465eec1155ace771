"""ctr_policy's part of the test harness (the base is :mod:`ctr_sim.testing`: domain ids, ros_context, waits).

* :mod:`~ctr_policy.testing.processes`: installed nodes as child processes (tests, demo, benchmarks);
* :mod:`~ctr_policy.testing.policy_graph`: sim_node + policy_node + a client in one process;
* :mod:`~ctr_policy.testing.policy_factories`: stand-in policies, policy files and small trainers;
* :mod:`~ctr_policy.testing.fixtures`: the pytest fixtures (``stand_in_policy``, ``policy_graph``).

Nothing here is imported by ``import ctr_policy.testing``.
"""
