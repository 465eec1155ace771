"""Precision tools: workspace-uniform goals, the Jacobian baseline, the model-free fine stage and the
evaluation's disturbances (tip noise, delay, drops, stop rule). ROS-free, plain pytest."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from ctr_policy.evaluation.evaluate import main as evaluate_main
from ctr_policy.evaluation.rollout import Disturbance, StopRule, evaluate_actions, held_out_env, rollout
from ctr_policy.control.fine_approach import FineApproach, LocalJacobian, FineSettings, PolicyWithFineApproach
from ctr_policy.evaluation.goal_sampling import workspace_uniform_goals
from ctr_sim.core.goal_sampling import occupancy_spread
from ctr_policy.control.jacobian_controller import JacobianController, extension_constraints, tip_jacobian
from ctr_sim.envs.env import BatchedCtrReach
from ctr_sim.core.limits import StepLimits
from ctr_sim.core.mdp import goal_errors_m
from ctr_sim.core.kinematics import extensions_feasible, paper_tubes, project_extensions, sample_joints, tip_positions


def test_workspace_goals_fill_the_reachable_volume_evenly():
    """Voxel occupancy of workspace goals is flat (close to Poisson), that of joint goals is not."""
    tubes = paper_tubes(2)
    goals = workspace_uniform_goals(tubes, 10_000, np.random.default_rng(1), pool_size=100_000)
    alpha, beta = sample_joints(tubes, np.random.default_rng(2), 100_000)
    reference = tip_positions(tubes, alpha, beta)
    spread = {"workspace": occupancy_spread(goals, reference)[0]}
    spread["joint"], poisson = occupancy_spread(reference[:10_000], reference)
    assert spread["workspace"] < 2.0 * poisson < spread["joint"] / 3.0, spread
    # every goal is a reachable tip: goals come from the pool of valid joints
    assert goals.shape == (10_000, 3) and np.all(np.isfinite(goals))


def test_tip_jacobian_predicts_small_motions():
    tubes = paper_tubes(3)
    alpha, beta = sample_joints(tubes, np.random.default_rng(3), 50)
    jac = tip_jacobian(tubes, alpha, beta)
    dq = np.random.default_rng(4).normal(0.0, 1e-5, (50, 6))
    moved = tip_positions(tubes, alpha + dq[:, 0::2], beta + dq[:, 1::2] * 1e-2)
    predicted = tip_positions(tubes, alpha, beta) + np.einsum("nij,nj->ni", jac, dq * np.tile([1.0, 1e-2], 3))
    scale = np.linalg.norm(moved - tip_positions(tubes, alpha, beta), axis=1)
    assert np.all(np.linalg.norm(moved - predicted, axis=1) <= 1e-3 * scale + 1e-12)


def test_jacobian_controller_settles_far_below_a_millimetre():
    env = BatchedCtrReach("paper3", num_envs=40, seed=5, full_reset=True)
    env.reset()
    controller = JacobianController(env.tubes, env.limits)
    errors_mm, _ = rollout(controller, env, 1e-3, stop_on_success=False)
    assert np.mean(errors_mm <= 0.1) >= 0.9, np.sort(errors_mm)[-5:]


def test_jacobian_commands_respect_the_extension_constraints():
    """Steps 4-5: from states on the constraints (bases touching, tips level, bounds), the commanded
    extensions stay inside Eqs. 4-5, so the environment's projection changes nothing."""
    tubes = paper_tubes(3)
    rng = np.random.default_rng(6)
    alpha, beta = sample_joints(tubes, rng, 300)
    beta[:100, 0] = beta[:100, 1]  # bases of tubes 1 and 2 touching
    beta[100:200, 2] = 0.0  # outer tube fully extended
    beta[200:, 1] = beta[200:, 0] + (tubes.lengths_m[0] - tubes.lengths_m[1])  # tips of tubes 1, 2 level
    beta = np.clip(beta, -np.asarray(tubes.lengths_m), 0.0)
    feasible = extensions_feasible(tubes, beta)
    tips = tip_positions(tubes, alpha, beta)
    goals = tip_positions(tubes, *sample_joints(tubes, rng, 300))
    from ctr_sim.core.mdp import joint_observation

    controller = JacobianController(tubes)
    action = controller.act(joint_observation(alpha, beta, tips), goals)
    assert np.all(np.abs(action) <= 1.0 + 1e-6)
    new_beta = beta + action[:, 1::2].astype(float) * controller.limits.extension_m
    g, h = extension_constraints(tubes)
    slack = h[None] - new_beta @ g.T
    assert np.all(slack[feasible] >= -1e-9), slack[feasible].min()
    assert np.any(np.abs(action[:, 1::2]) > 0.1)  # the extensions still move


def test_local_jacobian_recovers_the_model_jacobian_from_the_robots_own_motions():
    tubes = paper_tubes(2)
    limits = StepLimits()
    alpha, beta = sample_joints(tubes, np.random.default_rng(7), 20)
    beta = np.clip(beta, -np.asarray(tubes.lengths_m) + 0.01, -0.01)  # away from the bounds
    beta[:, 0] = np.clip(beta[:, 0], beta[:, 1] - 0.04, beta[:, 1] - 0.01)
    estimate = LocalJacobian(20, 2, limits, FineSettings(window=8, ridge=1e-6))
    rng = np.random.default_rng(8)
    a, b = alpha.copy(), beta.copy()
    estimate.observe(a, b, tip_positions(tubes, a, b))
    for _ in range(8):
        step = rng.normal(0.0, 0.01, (20, 4))
        a, b = a + step[:, 0::2] * limits.rotation_rad, b + step[:, 1::2] * limits.extension_m
        estimate.observe(a, b, tip_positions(tubes, a, b))
    truth = tip_jacobian(tubes, a, b) * limits.scale(2)
    relative = np.linalg.norm(estimate.jacobian - truth, axis=(1, 2)) / np.linalg.norm(truth, axis=(1, 2))
    assert estimate.ready().all() and np.all(relative < 0.05), relative


class CoarsePolicy:
    """An approach controller that cannot settle: the Jacobian step rounded to +-0.5 or 0 per joint."""

    def __init__(self, tubes):
        self.inner = JacobianController(tubes)

    def act(self, obs, goal):
        return (np.round(self.inner.act(obs, goal)) * 0.5).astype(np.float32)


def test_fine_stage_settles_where_the_approach_controller_cannot():
    tubes = paper_tubes(2)
    coarse = CoarsePolicy(tubes)
    alone = evaluate_actions(coarse, tubes, goals=20, seed=9)
    combined = evaluate_actions(PolicyWithFineApproach(coarse.act, 2), tubes, goals=20, seed=9)
    assert alone["held_median_error_mm"] > 0.1
    assert combined["held_median_error_mm"] < 0.01 and combined["held_success_rate"] >= alone["held_success_rate"]


@pytest.mark.parametrize("n_tubes,fine_at_2mm", [(2, True), (3, False), (4, False)])
def test_combined_controller_hands_over_at_the_radius_of_its_tube_count(n_tubes, fine_at_2mm):
    """2 mm from the goal the fine stage has taken over on 2 tubes (3 mm radius) and not on 3 or 4
    (1 mm), unless settings are given; the policy's actions pass through unchanged while it drives."""
    env = BatchedCtrReach(f"paper{n_tubes}", num_envs=6, seed=4, full_reset=True)
    obs = env.reset()
    tip = env.tip_m
    direction = np.random.default_rng(0).normal(size=tip.shape)
    goal = tip + 0.002 * direction / np.linalg.norm(direction, axis=1, keepdims=True)
    marker = np.full((len(tip), 2 * n_tubes), 0.125, dtype=np.float32)
    for settings, fine in ((None, fine_at_2mm), (FineSettings(switch_radius_m=0.003, exit_radius_m=0.006), True)):
        combined = PolicyWithFineApproach(lambda o, g: marker, n_tubes, settings=settings)
        assert combined.settings.probe_on_entry == (n_tubes == 2 or settings is not None)
        actions = combined.act(obs["observation"], goal)
        assert combined.fine_mode.all() == fine and (~combined.fine_mode).all() == (not fine)
        assert np.array_equal(actions, marker) == (not fine)


def test_the_probe_on_entry_is_for_a_paths_later_goals_only():
    """2 tubes (probe on entry): a first goal is taken over with the estimate the robot's motions
    built (no probe: under tip noise its small moves give a poor estimate); the first goal change in
    fine mode (a path's second waypoint) forgets it and probes, and so does taking over a later goal."""
    env = BatchedCtrReach("paper2", num_envs=3, seed=4, full_reset=True)
    env.reset()
    rng = np.random.default_rng(2)
    idle = lambda o, g: np.zeros((len(o), 4), np.float32)  # noqa: E731

    def controller_with_a_ready_estimate() -> PolicyWithFineApproach:
        combined = PolicyWithFineApproach(idle, 2)
        combined.reset(env.num_envs)
        combined.fine.observe(env.observe()["observation"])
        for _ in range(8):  # motions of every joint, as the policy's approach leaves in the window
            env.apply_actions(rng.uniform(-0.5, 0.5, (env.num_envs, 4)).astype(np.float32))
            combined.fine.observe(env.observe()["observation"])
        assert combined.fine.estimate.ready().all() and combined.settings.probe_on_entry
        return combined

    reach = controller_with_a_ready_estimate()
    first = env.tip_m + 0.001  # within the 3 mm hand-over
    reach.act(env.observe()["observation"], first)
    assert reach.fine_mode.all() and reach.fine.estimate.ready().all(), "a first goal is entered without the probe"
    reach.act(env.observe()["observation"], first + 0.0005)  # the next waypoint of a path, still in fine mode
    assert reach.fine_mode.all() and not reach.fine.estimate.ready().any(), "the first goal change in fine mode probes"
    assert (reach.fine.probe_steps == 1).all()

    later = controller_with_a_ready_estimate()
    later.act(env.observe()["observation"], env.tip_m + 0.05)  # a first goal far away: the policy drives
    assert not later.fine_mode.any()
    later.act(env.observe()["observation"], env.tip_m + 0.001)  # a second goal within the hand-over: taken over with the probe
    assert later.fine_mode.all() and not later.fine.estimate.ready().any()


def test_the_stall_watch_of_the_combined_controller_follows_a_moving_goal():
    """On a path (a new goal every few steps) the fine stage stays in control while it closes on
    each waypoint: the best error of the last waypoint is not held against the next one. A robot
    that cannot move still stalls and goes back to the policy."""
    n_tubes, steps_per_waypoint = 3, 6
    settings = FineSettings(switch_radius_m=0.003, exit_radius_m=0.006)
    env = BatchedCtrReach(f"paper{n_tubes}", num_envs=4, seed=4, full_reset=True)
    obs = env.reset()
    start = env.tip_m.copy()
    direction = np.random.default_rng(1).normal(size=start.shape)
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    idle = lambda o, g: np.zeros((len(start), 2 * n_tubes), np.float32)  # noqa: E731
    follower = PolicyWithFineApproach(idle, n_tubes, settings=settings)
    in_fine = []
    for k in range(1, 9):
        env.goal_m[:] = start + 0.0005 * k * direction
        for _ in range(steps_per_waypoint):
            obs = env.observe()
            env.apply_actions(follower.act(obs["observation"], obs["desired_goal"]))
            in_fine.append(follower.fine_mode.copy())
    assert np.all(in_fine), np.mean(in_fine, axis=1)
    assert np.all(goal_errors_m(env.tip_m, env.goal_m) < 0.5e-3)
    stuck = PolicyWithFineApproach(idle, n_tubes, settings=settings)
    still = env.observe()["observation"]  # the robot is never stepped: no command has an effect
    for k in range(settings.patience_steps + 2):
        stuck.act(still, env.tip_m + 0.001 * direction * (1 + 0.01 * k))
    assert not stuck.fine_mode.any()


def test_fine_stage_alone_probes_then_moves_toward_the_goal():
    env = BatchedCtrReach("paper2", num_envs=30, seed=10, full_reset=True)
    env.reset()
    start = goal_errors_m(env.tip_m, env.goal_m)
    errors_mm, _ = rollout(FineApproach(2), env, 1e-3, stop_on_success=False)
    assert np.median(errors_mm * 1e-3 / start) < 0.1


class Recorder:
    """Holds still and records what it sees."""

    def __init__(self, action=None):
        self.seen, self.action = [], action

    def reset(self, num_envs):
        self.seen.clear()

    def act(self, obs, goal):
        self.seen.append(np.array(obs[:, -3:], dtype=float))
        out = np.zeros((len(obs), 4), dtype=np.float32)
        if self.action is not None:
            out[:] = self.action
        return out


def test_tip_noise_is_seen_by_the_controller_and_not_scored():
    env = held_out_env(paper_tubes(2), 200, 11, "release", 20)
    true_tip = env.tip_m.copy()
    recorder = Recorder()
    errors_mm, _ = rollout(recorder, env, 1e-3, False, disturbance=Disturbance(tip_noise_m=2.5e-4, seed=1))
    deviation = np.stack(recorder.seen) - true_tip[None]
    assert deviation.std() == pytest.approx(2.5e-4, rel=0.05)
    np.testing.assert_allclose(errors_mm, goal_errors_m(true_tip, env.goal_m) * 1e3)


@pytest.mark.parametrize("delay", [0, 1, 2])
def test_command_delay_shifts_the_commands(delay):
    env = held_out_env(paper_tubes(2), 5, 12, "release", 6)
    start = env.alpha_rad[:, 0].copy()
    rollout(Recorder(action=np.array([1.0, 0.0, 0.0, 0.0])), env, 1e-3, False, disturbance=Disturbance(command_delay_steps=delay))
    turned = np.angle(np.exp(1j * (env.alpha_rad[:, 0] - start)))
    np.testing.assert_allclose(turned, (6 - delay) * math.radians(5.0), atol=1e-9)


def test_dropped_commands_hold_the_robot_still():
    env = held_out_env(paper_tubes(2), 2000, 13, "release", 1)
    start = env.alpha_rad[:, 0].copy()
    rollout(Recorder(action=np.array([0.2, 0.0, 0.0, 0.0])), env, 1e-3, False, disturbance=Disturbance(drop_rate=0.1, seed=3))
    held = np.isclose(env.alpha_rad[:, 0], start)
    assert 0.08 < held.mean() < 0.12


def test_dwell_stop_rule_waits_for_consecutive_readings():
    env = held_out_env(paper_tubes(2), 10, 14, "release", 20)
    env.goal_m = env.tip_m.copy()  # already at the goal
    _, steps = rollout(Recorder(), env, 1e-3, True, stop_rule=StopRule(window=2, dwell_steps=3))
    assert np.all(steps == 2)


@pytest.mark.parametrize("field,value", [("tip_noise_m", -1.0), ("command_delay_steps", -1), ("drop_rate", 1.0)])
def test_bad_disturbances_name_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        Disturbance(**{field: value})


def test_evaluate_command_runs_the_jacobian_without_a_policy(capsys):
    assert evaluate_main(["--controller", "jacobian", "--tubes", "paper2", "--goals", "10", "--seed", "15", "--episode-steps", "60"]) == 0
    result = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert result["controller"] == "jacobian" and result["goal_sampler"] == "joint" and result["goals"] == 10
    for key in ("success_rate", "held_success_rate", "held_median_error_mm", "held_p95_error_mm", "held_success_rate_at_mm"):
        assert key in result
    assert evaluate_main(["--controller", "policy", "--tubes", "paper2"]) == 2
    assert "--policy" in capsys.readouterr().err
    assert evaluate_main(["--controller", "jacobian", "--tubes", "paper2", "--drop-rate", "1.5"]) == 2
    assert "drop_rate" in capsys.readouterr().err


from hypothesis import given, settings as hypothesis_settings
from hypothesis import strategies as st

from ctr_policy.control.fine_approach import base_order_violated, base_ordered_step
from ctr_policy.control.jacobian_controller import damped_least_squares


@hypothesis_settings(max_examples=200, deadline=None)
@given(n_tubes=st.integers(2, 4), seed=st.integers(0, 2**32 - 1), meet=st.integers(0, 3))
def test_the_fine_stages_step_keeps_the_base_order(n_tubes, seed, meet):
    """Whatever the estimate and the target, the base-ordered step leaves beta_1 <= ... <= beta_n <= 0
    (Eq. 4) after the step, and it is the plain damped least squares wherever that already does."""
    rng = np.random.default_rng(seed)
    step_m = StepLimits().extension_m
    beta = np.sort(rng.uniform(-0.03, 0.0, n_tubes))
    beta[: min(meet, n_tubes)] = beta[min(meet, n_tubes) - 1] if meet else beta[0]  # some bases meet
    if meet == 3:
        beta[:] = rng.choice([0.0, beta[-1]])  # all meet, at the carriage's end or not
    jacobian = rng.normal(scale=1e-4, size=(3, 2 * n_tubes))
    target = rng.normal(scale=1e-3, size=3)
    action = base_ordered_step(jacobian, target, beta, step_m, 1e-4)
    assert not base_order_violated(beta[None], action[None, 1::2], step_m, slack_m=1e-10)[0]
    plain, _ = damped_least_squares(jacobian[None], target[None], 1e-4)
    if not base_order_violated(beta[None], plain[:, 1::2], step_m)[0]:
        np.testing.assert_allclose(action, plain[0], rtol=1e-9, atol=1e-12)


def test_bases_that_would_cross_move_together_and_the_outer_base_stops_at_its_carriages_end():
    """Closed-form cases of base_ordered_step (2 tubes, only one extension moves the tip along x)."""
    step_m, damping = StepLimits().extension_m, 1e-4
    gain_m = 1e-3  # tip motion (m) per unit action of the extension that moves it
    # tube 1's extension moves the tip; its base is 0.2 mm behind tube 2's; the target needs 1 mm
    jacobian = np.zeros((3, 4))
    jacobian[0, 1] = gain_m
    beta = np.array([-0.0102, -0.0100])
    action = base_ordered_step(jacobian, np.array([1e-3, 0.0, 0.0]), beta, step_m, damping)
    after = beta + action[1::2] * step_m
    assert after[0] == pytest.approx(after[1], abs=1e-15), "the pair ends the step at one extension"
    offset = (beta[1] - beta[0]) / step_m  # a_1 = a_2 + offset: tube 1 catches up with tube 2
    z = gain_m * (1e-3 - gain_m * offset) / (gain_m**2 + damping**2)  # the damped solve of the tied group
    np.testing.assert_allclose(action, [0.0, z + offset, 0.0, z], atol=1e-12)
    # the outer tube's extension moves the tip; its base is 0.1 mm from the carriage's end (0)
    jacobian = np.zeros((3, 4))
    jacobian[0, 3] = gain_m
    beta = np.array([-0.0300, -0.0001])
    action = base_ordered_step(jacobian, np.array([1e-3, 0.0, 0.0]), beta, step_m, damping)
    assert beta[1] + action[3] * step_m == pytest.approx(0.0, abs=1e-15), "pinned at the carriage's end"
    assert action[1] == 0.0 and action[0] == action[2] == 0.0


def test_the_fine_stage_moves_tubes_whose_bases_meet_as_the_robot_can():
    """3 tubes with every base at the same extension (Eq. 4 active twice): the fine stage's command
    is one the robot applies unchanged (its projection onto Eqs. 4-5 moves nothing else), so the
    estimate's plan is the motion that happens; without the rule it is not."""
    tubes = paper_tubes(3)
    env = BatchedCtrReach(tubes, num_envs=64, seed=5, full_reset=True)
    env.reset()
    rng = np.random.default_rng(3)
    common = rng.uniform(-0.06, -0.01, env.num_envs)
    extensions = np.repeat(common[:, None], 3, axis=1)
    extensions[::2, 0] -= 0.005  # half of the robots: only the middle and the outer base meet
    env.set_joints(rng.uniform(-np.pi, np.pi, (env.num_envs, 3)), extensions)
    changed, moved_otherwise = {}, {}
    for respect in (True, False):
        fine = FineApproach(3, settings=FineSettings(respect_base_order=respect))
        fine.reset(env.num_envs)
        fine.estimate.jacobian[:] = rng.normal(scale=2e-4, size=fine.estimate.jacobian.shape)
        fine.estimate.filled[:] = fine.settings.window  # a ready estimate
        obs = env.observe()["observation"]
        fine.observe(obs)
        goal = env.tip_m + rng.normal(scale=1e-3, size=env.tip_m.shape)
        action = fine.command(env.tip_m, goal)
        beta = fine._beta_m
        wanted = beta + action[:, 1::2] * fine.limits.extension_m
        changed[respect] = int(np.sum(base_order_violated(beta, action[:, 1::2], fine.limits.extension_m, slack_m=1e-10)))
        applied = project_extensions(tubes, wanted)  # what the robot makes of the command (Eqs. 4-5)
        moved_otherwise[respect] = int(np.sum(np.any(np.abs(applied - wanted) > 1e-8, axis=1)))
    assert changed[True] == 0 and changed[False] > 10, changed
    assert moved_otherwise[True] == 0 and moved_otherwise[False] > 10, moved_otherwise


def test_a_stalled_policy_hands_over_within_the_stall_radius():
    """3 tubes (1 mm hand-over, 2 mm stall radius): a policy that holds still 1.5 mm from the goal
    is taken over after policy_patience_steps; 2.5 mm away it keeps control; with the stall radius 0
    (the 2-tube default) it keeps control at 1.5 mm too."""
    n_tubes = 3
    env = BatchedCtrReach(f"paper{n_tubes}", num_envs=4, seed=4, full_reset=True)
    obs = env.reset()["observation"]
    direction = np.random.default_rng(1).normal(size=env.tip_m.shape)
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    idle = lambda o, g: np.zeros((len(o), 2 * n_tubes), np.float32)  # noqa: E731
    for distance_m, settings, taken in ((0.0015, None, True), (0.0025, None, False), (0.0015, FineSettings(switch_radius_m=0.001, exit_radius_m=0.002), False)):
        combined = PolicyWithFineApproach(idle, n_tubes, settings=settings)
        goal = env.tip_m + distance_m * direction
        modes = [combined.act(obs, goal) is not None and combined.fine_mode.copy() for _ in range(combined.settings.policy_patience_steps + 1)]
        assert not np.any(modes[:-1]), "no hand-over before the patience has run out"
        assert np.all(modes[-1]) == taken and np.any(modes[-1]) == taken, (distance_m, settings)


def test_a_stalled_policy_does_not_wait_out_the_fine_stages_cooldown():
    """A robot that cannot move, 0.5 mm from the goal (3 tubes): the fine stage takes over, stalls
    after patience_steps and hands back; the idle policy stalls too and hands over again after
    policy_patience_steps, not after the cooldown; with the stall radius 0 it waits the cooldown out."""
    n_tubes = 3
    env = BatchedCtrReach(f"paper{n_tubes}", num_envs=2, seed=4, full_reset=True)
    obs = env.reset()["observation"]
    idle = lambda o, g: np.zeros((len(o), 2 * n_tubes), np.float32)  # noqa: E731
    goal = env.tip_m + np.array([5e-4, 0.0, 0.0])
    no_stall = FineSettings(switch_radius_m=0.001, exit_radius_m=0.002, probe_on_entry=False, stall_switch_radius_m=0.0)
    for settings in (None, no_stall):
        combined = PolicyWithFineApproach(idle, n_tubes, settings=settings)
        modes = "".join(str(int(combined.act(obs, goal) is not None and combined.fine_mode[0])) for _ in range(40))
        s = combined.settings
        expected_gap = s.policy_patience_steps if s.stall_switch_radius_m > 0 else s.cooldown_steps
        assert modes.startswith("1" * s.patience_steps + "0" * expected_gap + "1"), (settings, modes)
    with pytest.raises(ValueError, match="stall_switch_radius_m"):
        FineSettings(switch_radius_m=0.001, exit_radius_m=0.002, stall_switch_radius_m=0.003)
