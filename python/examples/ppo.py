"""PPO in Python on the Rust vector env, exported to the project's ONNX contract, ready
for the server — the README's tutorial, CleanRL's single-file PPO (continuous actions)
cut to this environment. Needs torch (``scripts/python-rllib.sh`` makes a venv with
it).

``python ppo.py [--scenario fighter-jammer] [--total-steps 500000] [--out py-ppo.onnx]``

The observation normalisation (running mean and standard deviation) is frozen into the
exported graph, so the server feeds raw observations, as the contract says; the action
output is the policy's mean clipped to [-1, 1]. Gymnasium 1.x's ``NEXT_STEP`` autoreset
means the step after an episode's end only resets: those samples are masked out.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np
import torch
from torch import nn
from torch.distributions.normal import Normal

from sead_gym import SeadEnv
from sead_gym.evaluate import evaluate
from sead_gym.export import add_contract
from sead_gym.vector import SeadVectorEnv


def layer(n_in: int, n_out: int, std: float = np.sqrt(2)) -> nn.Linear:
    lin = nn.Linear(n_in, n_out)
    nn.init.orthogonal_(lin.weight, std)
    nn.init.constant_(lin.bias, 0.0)
    return lin


class Agent(nn.Module):
    def __init__(self, obs_dim: int, act_dim: int) -> None:
        super().__init__()
        self.critic = nn.Sequential(layer(obs_dim, 64), nn.Tanh(), layer(64, 64), nn.Tanh(), layer(64, 1, 1.0))
        self.actor = nn.Sequential(layer(obs_dim, 64), nn.Tanh(), layer(64, 64), nn.Tanh(), layer(64, act_dim, 0.01))
        self.log_std = nn.Parameter(torch.full((act_dim,), -0.5))
        self.register_buffer("mean", torch.zeros(obs_dim))
        self.register_buffer("std", torch.ones(obs_dim))

    def norm(self, obs: torch.Tensor) -> torch.Tensor:
        return torch.clamp((obs - self.mean) / self.std, -10.0, 10.0)

    def value(self, obs: torch.Tensor) -> torch.Tensor:
        return self.critic(self.norm(obs))

    def act(self, obs: torch.Tensor, action: torch.Tensor | None = None):
        x = self.norm(obs)
        mu = self.actor(x)
        dist = Normal(mu, self.log_std.exp().expand_as(mu))
        if action is None:
            action = dist.sample()
        return action, dist.log_prob(action).sum(1), dist.entropy().sum(1), self.critic(x)


class Export(nn.Module):
    """The contract's graph: raw ``obs`` in, ``action`` (mean, clipped) and ``value``."""

    def __init__(self, agent: Agent) -> None:
        super().__init__()
        self.agent = agent

    def forward(self, obs: torch.Tensor):
        x = self.agent.norm(obs)
        return torch.clamp(self.agent.actor(x), -1.0, 1.0), self.agent.critic(x)


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--scenario", default="fighter-jammer")
    p.add_argument("--observation", default="ego")
    p.add_argument("--action-frame", default="sam_relative")
    p.add_argument("--total-steps", type=int, default=500_000)
    p.add_argument("--num-envs", type=int, default=16)
    p.add_argument("--num-steps", type=int, default=128)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--out", default="py-ppo.onnx")
    p.add_argument("--eval-starts", type=int, default=1000)
    a = p.parse_args()
    torch.manual_seed(a.seed)
    torch.set_num_threads(1)
    envs = SeadVectorEnv(a.num_envs, a.scenario, a.observation, a.action_frame, "local")
    n, T = a.num_envs, a.num_steps
    d, k = envs.single_observation_space.shape[0], envs.single_action_space.shape[0]
    agent = Agent(d, k)
    opt = torch.optim.Adam(agent.parameters(), lr=3e-4, eps=1e-5)
    gamma, lam, clip, epochs, minibatches = 0.99, 0.95, 0.2, 10, 4
    obs_buf = torch.zeros((T, n, d))
    act_buf = torch.zeros((T, n, k))
    logp_buf, rew_buf, done_buf, val_buf, valid_buf = (torch.zeros((T, n)) for _ in range(5))
    # Running observation statistics (Welford), frozen into the export.
    count, mean, m2 = 1e-4, np.zeros(d), np.ones(d)
    obs, _ = envs.reset(seed=a.seed)
    ended = np.zeros(n, dtype=bool)
    rounds = a.total_steps // (n * T)
    t0, wins, ends = time.time(), 0, 0
    for r in range(rounds):
        opt.param_groups[0]["lr"] = 3e-4 * (1.0 - r / rounds)
        for t in range(T):
            b = obs.astype(np.float64)
            count2 = count + n
            delta = b.mean(0) - mean
            mean = mean + delta * n / count2
            m2 = m2 + b.var(0) * n + delta**2 * count * n / count2
            count = count2
            agent.mean[:] = torch.as_tensor(mean, dtype=torch.float32)
            agent.std[:] = torch.as_tensor(np.sqrt(m2 / count) + 1e-8, dtype=torch.float32)
            o = torch.as_tensor(obs)
            with torch.no_grad():
                action, logp, _, value = agent.act(o)
            obs_buf[t], act_buf[t], logp_buf[t], val_buf[t] = o, action, logp, value.flatten()
            valid_buf[t] = torch.as_tensor(~ended, dtype=torch.float32)
            obs, reward, term, trunc, info = envs.step(action.clamp(-1, 1).numpy())
            rew_buf[t] = torch.as_tensor(reward, dtype=torch.float32)
            done_buf[t] = torch.as_tensor(term | trunc, dtype=torch.float32)
            wins += int((info["outcome"] == 1).sum())
            ends += int((info["outcome"] > 0).sum())
            ended = term | trunc
        with torch.no_grad():
            next_value = agent.value(torch.as_tensor(obs)).flatten()
            adv = torch.zeros((T, n))
            last = torch.zeros(n)
            for t in reversed(range(T)):
                nv = next_value if t == T - 1 else val_buf[t + 1]
                nonterminal = 1.0 - done_buf[t]
                delta = rew_buf[t] + gamma * nv * nonterminal - val_buf[t]
                last = delta + gamma * lam * nonterminal * last
                adv[t] = last
            ret = adv + val_buf
        bo, ba, bl = obs_buf.reshape(-1, d), act_buf.reshape(-1, k), logp_buf.reshape(-1)
        badv, bret, bval = adv.reshape(-1), ret.reshape(-1), valid_buf.reshape(-1)
        idx = torch.nonzero(bval).flatten()
        # Advantages normalised over the round's valid samples (a minibatch may be small).
        nadv = torch.zeros_like(badv)
        nadv[idx] = (badv[idx] - badv[idx].mean()) / (badv[idx].std() + 1e-8)
        for _ in range(epochs):
            perm = idx[torch.randperm(len(idx))]
            for mb in torch.chunk(perm, minibatches):
                _, newlogp, entropy, newv = agent.act(bo[mb], ba[mb])
                ratio = (newlogp - bl[mb]).exp()
                madv = nadv[mb]
                pg = torch.max(-madv * ratio, -madv * ratio.clamp(1 - clip, 1 + clip)).mean()
                vloss = 0.5 * ((newv.flatten() - bret[mb]) ** 2).mean()
                loss = pg + 0.5 * vloss
                opt.zero_grad()
                loss.backward()
                nn.utils.clip_grad_norm_(agent.parameters(), 0.5)
                opt.step()
        if (r + 1) % 20 == 0 or r == rounds - 1:
            steps = (r + 1) * n * T
            print(f"round {r + 1}/{rounds} steps {steps} train success {wins / max(ends, 1):.3f} "
                  f"({steps / (time.time() - t0):.0f} steps/s)", flush=True)
            wins = ends = 0
    probe = SeadEnv(a.scenario, a.observation, a.action_frame)
    os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
    torch.onnx.export(
        Export(agent),
        (torch.zeros((1, d)),),
        a.out,
        input_names=["obs"],
        output_names=["action", "value"],
        dynamic_axes={"obs": {0: "n"}, "action": {0: "n"}, "value": {0: "n"}},
        opset_version=17,
        dynamo=False,
    )
    add_contract(
        a.out,
        a.out,
        probe,
        a.out.rsplit("/", 1)[-1].removesuffix(".onnx"),
        algorithm="ppo-torch",
        train_seed=a.seed,
        train_steps=rounds * n * T,
        log_std=agent.log_std.detach().tolist(),
    )
    print(f"exported {a.out}")
    for label, rnd, base in [("local", "local", 2_000_000), ("wide", "wide", 3_000_000)]:
        res = evaluate(a.out, list(range(base, base + a.eval_starts)), randomise=rnd)
        won = [s for _, c, s in res if c == 1]
        mean_steps = sum(won) / len(won) if won else float("nan")
        print(f"eval {label}: {len(won) / len(res):.3f} success over {len(res)} starts, mean steps {mean_steps:.1f}")


if __name__ == "__main__":
    main()
