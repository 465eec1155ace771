"""The ctr_sim tests use the shared harness (domain ids, ros_context, waits): :mod:`ctr_sim.testing`."""

pytest_plugins = ["ctr_sim.testing"]
