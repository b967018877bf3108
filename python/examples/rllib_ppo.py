"""RLlib's PPO on the Python environment — the path to a cluster: the same script
runs on a local Ray or, with ``RAY_ADDRESS`` set (``ray start --head`` on one machine,
``ray start --address=HEAD:6379`` on the others), on a real cluster, its env runners
spread over the nodes. Needs torch and ``ray[rllib]`` (``scripts/python-rllib.sh``).

``python rllib_ppo.py [--iterations 20] [--runners 1] [--envs-per-runner 8]``
"""

from __future__ import annotations

import argparse
import time

import ray
from ray.rllib.algorithms.ppo import PPOConfig
from ray.tune.registry import register_env


def make_env(cfg: dict):
    from sead_gym import SeadEnv

    return SeadEnv(**cfg)


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--scenario", default="fighter-jammer")
    p.add_argument("--iterations", type=int, default=20)
    p.add_argument("--runners", type=int, default=1)
    p.add_argument("--envs-per-runner", type=int, default=8)
    a = p.parse_args()
    ray.init(include_dashboard=False)  # RAY_ADDRESS, when set, joins that cluster
    register_env("sead", make_env)
    config = (
        PPOConfig()
        .environment(
            "sead",
            env_config={
                "scenario": a.scenario,
                "observation": "ego",
                "action_frame": "sam_relative",
                "randomise": "local",
            },
        )
        .env_runners(num_env_runners=a.runners, num_envs_per_env_runner=a.envs_per_runner)
        .training(
            lr=3e-4,
            gamma=0.99,
            lambda_=0.95,
            train_batch_size_per_learner=4096,
            minibatch_size=256,
            num_epochs=10,
        )
    )
    algo = config.build_algo()
    t0 = time.time()
    for i in range(a.iterations):
        r = algo.train()
        er = r.get("env_runners", {})
        print(
            f"iteration {i + 1}: env steps {r.get('num_env_steps_sampled_lifetime', er.get('num_env_steps_sampled_lifetime'))} "
            f"episode return mean {er.get('episode_return_mean')} "
            f"episode length mean {er.get('episode_len_mean')} ({time.time() - t0:.0f} s)",
            flush=True,
        )
    algo.stop()
    ray.shutdown()


if __name__ == "__main__":
    main()
