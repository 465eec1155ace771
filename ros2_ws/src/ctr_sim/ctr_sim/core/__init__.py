"""The ROS-free core: what a concentric tube robot is and what the reaching task asks of it.

No rclpy, no Gymnasium. Tubes and their mechanics (:mod:`.tubes`), the joint limits and the
constraints of Eqs. 4-5 (:mod:`.limits`, :mod:`.kinematics`), the kinematic models behind one
interface (:mod:`.plants`: dominant stiffness of Eqs. 1-3 in :mod:`.kinematics`, the torsionally
compliant Cosserat rod in :mod:`.cosserat`), the MDP specification (:mod:`.mdp`: observation and
action layout, Eq. 7's increment, Eq. 8's error, Eq. 9's reward and success test), goal sampling and
the frame names. A second kinematic model is one module here registered in :data:`.plants.PLANTS`
(docs/architecture.md).
"""
