"""Learner update throughput against a bare torch DDPG update of the same sizes, in the same run.

ours: ``DdpgAgent.update(HerReplayBuffer.sample(batch))`` -- HER sampling and relabelling in
NumPy, reward recomputation, normalisation, critic + actor step, Polyak update.
bare: the textbook DDPG update (two MLPs, Adam, MSE critic loss, -Q actor loss, Polyak) on
pre-made random tensors of the same shapes: no sampling, no normalisation. With
``--twin-critics`` both sides train two critics and take the minimum in the target (TD3's
clipped double Q, the trainer's default). ``--td3`` adds TD3's other two parts on both sides:
target-policy smoothing (noise 0.2, clip 0.5) and an actor + target update every second critic
update (the recipe of the shipped 2-tube policy).

Prints updates/s of both after a burn-in and the time ratio ours/bare (time per update of ours
divided by bare's; issue 14's target: <= 1.0): the median over ``--blocks`` alternating pairs of
timed blocks, with its quartiles and range. Usage: python benchmarks/bench_learner.py [--tubes 4] [--twin-critics] [--td3]
[--hidden 256,256,256]
"""

from __future__ import annotations

import argparse
import json
import os
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # before numpy: one BLAS thread, like torch's one thread

import numpy as np  # noqa: E402
import torch  # noqa: E402
from torch import nn  # noqa: E402

from ctr_policy.learning.ddpg import DdpgAgent, DdpgSettings  # noqa: E402
from ctr_policy.learning.her_buffer import HerReplayBuffer  # noqa: E402
from ctr_sim.envs.env import BatchedCtrReach  # noqa: E402


def mlp(i, o, hidden):
    layers, prev = [], i
    for h in hidden:
        layers += [nn.Linear(prev, h), nn.ReLU()]
        prev = h
    return nn.Sequential(*layers, nn.Linear(prev, o))


def bare_update_fn(in_dim, act_dim, hidden, batch, twin=False, td3=False, gamma=0.95, tau=0.001):
    actor, actor_t = mlp(in_dim, act_dim, hidden), mlp(in_dim, act_dim, hidden)
    critics = [mlp(in_dim + act_dim, 1, hidden) for _ in range(2 if twin else 1)]
    critics_t = [mlp(in_dim + act_dim, 1, hidden) for _ in critics]
    for online_net, target_net in zip([actor, *critics], [actor_t, *critics_t]):
        target_net.load_state_dict(online_net.state_dict())
    critic_params = [p for c in critics for p in c.parameters()]
    opt_a, opt_c = torch.optim.Adam(actor.parameters(), 1e-3), torch.optim.Adam(critic_params, 1e-3)
    x, x2 = torch.randn(batch, in_dim), torch.randn(batch, in_dim)
    a, r = torch.rand(batch, act_dim) * 2 - 1, -torch.rand(batch)
    online = list(actor.parameters()) + critic_params
    target = list(actor_t.parameters()) + [p for c in critics_t for p in c.parameters()]
    count = [0]

    def update():
        with torch.no_grad():
            a2 = torch.tanh(actor_t(x2))
            if td3:
                a2 = (a2 + (torch.randn_like(a2) * 0.2).clamp(-0.5, 0.5)).clamp(-1, 1)
            xa2 = torch.cat([x2, a2], -1)
            y = r + gamma * torch.stack([c(xa2).squeeze(-1) for c in critics_t]).min(0).values
        xa = torch.cat([x, a], -1)
        lc = sum(((c(xa).squeeze(-1) - y) ** 2).mean() for c in critics)
        opt_c.zero_grad()
        lc.backward()
        opt_c.step()
        count[0] += 1
        if td3 and count[0] % 2:
            return
        la = -critics[0](torch.cat([x, torch.tanh(actor(x))], -1)).mean()
        opt_a.zero_grad()
        la.backward()
        opt_a.step()
        with torch.no_grad():
            for p, q in zip(target, online):
                p.mul_(1 - tau).add_(q, alpha=tau)

    return update


def ours_update_fn(n_tubes, hidden, batch, twin=False, td3=False, policy_average_tau=0.0, action_l2=1.0):
    env = BatchedCtrReach(n_tubes, num_envs=8, seed=0)
    obs = env.reset()
    t_max = env.max_episode_steps
    agent = DdpgAgent(env.obs_dim, 3, env.action_dim, DdpgSettings(  # gamma, tau and inputs as measured before DdpgSettings took TrainConfig's defaults
        gamma=0.95, tau=0.001, fine_delta_scale_m=0.0, hidden_sizes=hidden, twin_critics=twin, target_noise=0.2 if td3 else 0.0, policy_delay=2 if td3 else 1,
        policy_average_tau=policy_average_tau, action_l2=action_l2))
    buf = HerReplayBuffer(env.obs_dim, 3, env.action_dim, t_max, 100 * t_max, seed=0)
    rng = np.random.default_rng(0)
    for _ in range(4):  # fill with real episodes
        o = np.empty((8, t_max + 1, env.obs_dim), np.float32)
        ag = np.empty((8, t_max + 1, 3), np.float32)
        g = np.empty((8, t_max, 3), np.float32)
        act = rng.uniform(-1, 1, (8, t_max, env.action_dim)).astype(np.float32)
        obs = env.reset()
        for t in range(t_max):
            o[:, t], ag[:, t], g[:, t] = obs["observation"], obs["achieved_goal"], obs["desired_goal"]
            obs, *_ = env.step(act[:, t])
        o[:, t_max], ag[:, t_max] = obs["observation"], obs["achieved_goal"]
        buf.add_episodes(o, ag, g, act)
        agent.features.update(o, ag, np.repeat(g[:, :1], t_max + 1, axis=1))
    return (lambda: agent.update(buf.sample(batch, 1e-3))), agent.features.dim, env.action_dim


def rate(fn, seconds, clock=time.perf_counter, warmup=50):
    """Calls per second of ``fn`` over ``seconds`` of ``clock`` after ``warmup`` warm-up calls.

    With ``clock=time.process_time`` (``--clock cpu``) the time is this process's CPU time: on a
    shared machine other jobs then lengthen neither side's figure (one torch and one BLAS thread).
    """
    for _ in range(warmup):
        fn()
    count, start = 0, clock()
    while clock() - start < seconds:
        fn()
        count += 1
    return count / (clock() - start)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tubes", type=int, default=4)
    parser.add_argument("--batch", type=int, default=256)
    parser.add_argument("--seconds", type=float, default=5.0)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--clock", choices=("cpu", "wall"), default="wall",
                        help="time base: wall clock, or this process's CPU time (for a shared, loaded machine; with --threads 1)")
    parser.add_argument("--twin-critics", action="store_true", help="two critics and a clipped double-Q target on both sides")
    parser.add_argument("--td3", action="store_true", help="also target-policy smoothing and a policy delay of 2 on both sides")
    parser.add_argument("--hidden", default="128,128,128",
                        help="hidden layer widths of actor and critics, comma-separated (Table 2: 128,128,128; the shipped policies: 256,256,256)")
    parser.add_argument("--policy-average-tau", type=float, default=0.0,
                        help="ours only: the actor weight averaging of the shipped recipes (0.0002); the bare update has none")
    parser.add_argument("--blocks", type=int, default=20,
                        help="alternating timed blocks of each side (--seconds split among them); the ratio is the median of "
                             "the blocks' pairwise ratios, so a drift in machine speed shared by a pair cancels")
    parser.add_argument("--action-l2", type=float, default=1.0, help="ours only: the actor's action L2 weight (the shipped recipes: 0.1)")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    hidden = tuple(int(h) for h in args.hidden.split(","))
    ours, in_dim, act_dim = ours_update_fn(args.tubes, hidden, args.batch, args.twin_critics, args.td3,
                                           args.policy_average_tau, args.action_l2)
    bare = bare_update_fn(in_dim, act_dim, hidden, args.batch, args.twin_critics, args.td3)
    # interleave to share any drift in machine load: one warm-up each, then alternating blocks
    ours_rate, bare_rate = [], []
    clock = time.process_time if args.clock == "cpu" else time.perf_counter
    for _ in range(50):
        ours()
        bare()
    for _ in range(args.blocks):
        ours_rate.append(rate(ours, args.seconds / args.blocks, clock, warmup=2))
        bare_rate.append(rate(bare, args.seconds / args.blocks, clock, warmup=2))
    o, b = float(np.median(ours_rate)), float(np.median(bare_rate))
    pair_ratios = np.array(bare_rate) / np.array(ours_rate)  # time ratio ours/bare of each pair of blocks
    print(f"tubes={args.tubes} batch={args.batch} threads={args.threads} hidden={hidden} twin_critics={args.twin_critics} td3={args.td3} "
          f"policy_average_tau={args.policy_average_tau} action_l2={args.action_l2} "
          f"clock={args.clock} load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} CPUs")
    print(f"ours (HER sample + normalise + DDPG update): {o:8.1f} updates/s  ({1e3 / o:.3f} ms/update)")
    print(f"bare torch DDPG update:                      {b:8.1f} updates/s  ({1e3 / b:.3f} ms/update)")
    print(f"time ratio ours/bare: {np.median(pair_ratios):.3f}  (target <= 1.0; median of {args.blocks} block pairs, "
          f"quartiles {np.percentile(pair_ratios, 25):.3f}-{np.percentile(pair_ratios, 75):.3f}, range {pair_ratios.min():.3f}-{pair_ratios.max():.3f})")
    print(json.dumps({"ours_updates_per_s": o, "bare_updates_per_s": b, "time_ratio": float(np.median(pair_ratios)),
                      "time_ratio_of_medians": b / o, "block_pair_ratios": pair_ratios.tolist(), "twin_critics": args.twin_critics, "td3": args.td3,
                      "hidden": list(hidden), "clock": args.clock, "loadavg": os.getloadavg()}))


if __name__ == "__main__":
    main()
