"""The training task's services, apart from the robot driver.

A driver (sim_node, or a hardware driver) moves the robot and reports its state; drawing goals and
random start joints for training is the task's business. :mod:`.sampler` holds the draws (ROS-free,
one seeded RNG), :mod:`.services` serves them as ``sample_goal`` and ``reset_robot`` on any node,
and :mod:`.task_node` runs them beside a driver that offers only the driver contract
(:mod:`ctr_sim.driver.contract`), moving it with the driver's ``set_joints``. sim_node mounts the
same service group in-process unless ``task_services:=false``.
"""
