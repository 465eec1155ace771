"""Cross-package tests run against the built workspace (``source scripts/env.sh`` first; make test does).

The shared harness (domain ids, ros_context, waits, installed executables) is :mod:`ctr_sim.testing`;
it keeps DDS discovery on this machine.
"""

pytest_plugins = ["ctr_sim.testing"]
