"""The robot driver: the contract every driver keeps (:mod:`.contract`, topics, services, QoS,
units and failure behaviour, written down once) and sim_node, the simulated driver that implements
it on a kinematic model of :mod:`ctr_sim.core`. A hardware driver implements the same contract
without importing training code (docs/architecture.md)."""
