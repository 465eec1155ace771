"""Simulated concentric tube robot: dominant-stiffness kinematics (ROS-free) and its ROS 2 node.

Importing the package registers the Gymnasium ids (when gymnasium is installed), so
``import ctr_sim; gymnasium.make("CtrReach2Tube-v0")`` works without importing :mod:`ctr_sim.envs.env`
(registration only names the entry points; the environment module is imported by ``make``):

* ``CtrReach{2,3,4}Tube-v0``: the release step preset (5 deg, 1 mm per step), 150-step episodes;
* ``CtrReach{2,3,4}TubePaper-v0``: the paper's step preset (5 deg, 0.1 mm), 1100-step episodes;
* ``CtrReach{2,3,4}TubeCosserat-v0``: the release preset on the torsionally compliant Cosserat
  plant (:mod:`ctr_sim.core.cosserat`) with the presets' tube mechanics.

``spec.max_episode_steps`` is the episode length (``gymnasium.make`` adds its TimeLimit; the
environment also truncates at its own ``max_episode_steps``, so change both together:
``gymnasium.make(id, max_episode_steps=N)`` changes only the wrapper). ``gymnasium.make_vec(id,
num_envs=K)`` builds :class:`ctr_sim.envs.vector_env.CtrReachVectorEnv`, the batched NumPy simulator
behind Gymnasium's vector API.
"""

from ctr_sim.core.limits import DEFAULT_EPISODE_STEPS as EPISODE_STEPS  # noqa: E402 - the one home of the episode lengths


def gym_ids() -> dict[str, dict]:
    """Every id this package registers, with its environment kwargs."""
    ids = {}
    for n in (2, 3, 4):
        ids[f"CtrReach{n}Tube-v0"] = {"tubes": n, "step_preset": "release"}
        ids[f"CtrReach{n}TubePaper-v0"] = {"tubes": n, "step_preset": "paper"}
        ids[f"CtrReach{n}TubeCosserat-v0"] = {"tubes": n, "step_preset": "release", "plant": "cosserat"}
    return ids


def register_envs() -> None:
    """Register :func:`gym_ids` with Gymnasium (idempotent; a no-op without gymnasium)."""
    try:
        import gymnasium as gym
    except ImportError:
        return
    for env_id, kwargs in gym_ids().items():
        if env_id not in gym.registry:
            gym.register(
                id=env_id,
                entry_point="ctr_sim.envs.env:CtrReachEnv",
                vector_entry_point="ctr_sim.envs.vector_env:CtrReachVectorEnv",
                max_episode_steps=EPISODE_STEPS[kwargs["step_preset"]],
                kwargs=dict(kwargs),
            )


register_envs()
