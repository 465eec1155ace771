"""ROS 2 plumbing shared by every node of the suite (sim_node, a hardware driver, policy_node,
trainer_node, the recorder): declared parameters with bounds and help (:mod:`.node_parameters`,
:mod:`.node_help`), executors and real-time priority (:mod:`.executors`, :mod:`.realtime`), DDS
defaults, message conversions, tf2 lookups, /diagnostics, graph checks and RViz markers.
Nothing here knows about training."""
