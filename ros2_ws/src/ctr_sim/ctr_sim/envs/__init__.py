"""Gymnasium environments over the core: the single and batched reaching MDP (:mod:`.env`), the
Gymnasium vector API (:mod:`.vector_env`) and domain randomisation (:mod:`.randomization`).
ROS-free; the ids are registered by ``import ctr_sim``."""
