"""The ``strike`` family as a PettingZoo ``ParallelEnv`` (issue 27)."""

from __future__ import annotations

import numpy as np
from pettingzoo.test import parallel_api_test

from sead_gym.strike import StrikeParallelEnv


def test_parallel_api_test_passes_for_every_package() -> None:
    for package, side in [(None, None), ((3, 1, 2, 4), 200.0), ((10, 4, 8, 10), 300.0)]:
        env = StrikeParallelEnv(package=package, map_size_km=side, randomise="wide")
        parallel_api_test(env, num_cycles=300)


def test_agents_are_the_units_and_leave_as_they_are_lost() -> None:
    env = StrikeParallelEnv(package=(3, 1, 2, 4), map_size_km=200.0, randomise="wide")
    obs, infos = env.reset(seed=2)
    assert env.possible_agents == [
        "fighter_0", "fighter_1", "fighter_2", "jammer_0", "decoy_0", "decoy_1"
    ]
    assert set(obs) == set(env.agents) == set(infos)
    assert all(o.shape == (102,) for o in obs.values())
    rng = np.random.default_rng(1)
    left_mid_episode = 0
    for seed in range(40):
        env.reset(seed=seed)
        while env.agents:
            before = list(env.agents)
            # Decoys straight at their nearest SAM at full speed (the `sam_relative`
            # frame's heading 0), so that one is shot while the package flies on.
            actions = {
                a: np.array([0.0, 1.0], dtype=np.float32)
                if a.startswith("decoy")
                else rng.uniform(-1, 1, 2).astype(np.float32)
                for a in before
            }
            obs, rew, term, trunc, info = env.step(actions)
            assert set(rew) == set(term) == set(trunc) == set(before)
            if env.agents:
                gone = [a for a in before if a not in env.agents]
                # Lost this step: terminated, and out of `agents`, while the rest fly on.
                assert all(term[a] for a in gone)
                assert not any(term[a] or trunc[a] for a in env.agents)
                assert set(obs) == set(before)
                left_mid_episode += len(gone)
            else:
                assert all(term[a] or trunc[a] for a in before)
    assert left_mid_episode > 0
