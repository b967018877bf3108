"""The Python environments (issue 27): Gymnasium's and PettingZoo's own API checkers,
and the same episodes, bit for bit, as the Rust simulator flies
(``examples/episode_digests.rs``, run as a subprocess)."""

from __future__ import annotations

import hashlib
import json
import os
import struct
import subprocess

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import sead_gym
from sead_gym import _sead
from sead_gym.vector import SeadVectorEnv

EPISODES = int(os.environ.get("SEAD_SAME_BITS_EPISODES", "1000"))
M = 2**64


def action_value(seed: int, t: int, j: int) -> np.float32:
    """``examples/episode_digests.rs``'s action, in Python integers."""
    x = (
        seed * 0x9E3779B97F4A7C15 + t * 0xBF58476D1CE4E5B9 + j * 0x94D049BB133111EB + 1
    ) % M
    x ^= x >> 30
    x = (x * 0xBF58476D1CE4E5B9) % M
    x ^= x >> 27
    x = (x * 0x94D049BB133111EB) % M
    x ^= x >> 31
    return np.float32((x >> 40) / 2**24 * 2.0 - 1.0)


def rust_episodes(scenario: str, n: int, seed0: int, randomise: str) -> list[dict]:
    exe = os.environ["SEAD_EPISODE_DIGESTS"]
    out = subprocess.run(
        [exe, scenario, str(n), str(seed0), randomise],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    return [json.loads(line) for line in out.splitlines()]


def python_episode(env: gymnasium.Env, seed: int) -> dict:
    obs, _ = env.reset(seed=seed)
    h = hashlib.sha256(np.asarray(obs, dtype="<f4").tobytes())
    act_dim = env.action_space.shape[0]
    t = 0
    while True:
        a = np.array([action_value(seed, t, j) for j in range(act_dim)], dtype=np.float32)
        obs, reward, terminated, truncated, info = env.step(a)
        h.update(np.asarray(obs, dtype="<f4").tobytes())
        h.update(struct.pack("<d", reward))
        h.update(bytes([terminated, truncated]))
        t += 1
        if terminated or truncated:
            return {"seed": seed, "steps": t, "outcome": info["outcome"], "digest": h.hexdigest()}


@pytest.mark.parametrize("env_id", sorted(sead_gym.SCENARIOS))
def test_every_registered_env_passes_gymnasiums_checker(env_id: str) -> None:
    env = gymnasium.make(env_id, render_mode="rgb_array")
    check_env(env.unwrapped)
    obs, info = env.reset(seed=3)
    assert env.observation_space.contains(obs)
    assert info["step"] == 0 and "outcome" not in info
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    svg = gymnasium.make(env_id, render_mode="svg")
    svg.reset(seed=3)
    svg.step(svg.action_space.sample())
    assert svg.render().startswith("<svg")


@pytest.mark.parametrize(
    "env_id,randomise",
    [(i, r) for i in sorted(sead_gym.SCENARIOS) for r in ("local", "wide")],
)
def test_the_same_episodes_bit_for_bit_as_the_rust_simulator(env_id: str, randomise: str) -> None:
    scenario = sead_gym.SCENARIOS[env_id]
    n = EPISODES // 2
    seed0 = 10_000 if randomise == "local" else 20_000
    want = rust_episodes(scenario, n, seed0, randomise)
    env = gymnasium.make(env_id, randomise=randomise).unwrapped
    got = [python_episode(env, seed0 + k) for k in range(n)]
    assert len(want) == n
    for w, g in zip(want, got):
        assert w == g, f"{env_id} {randomise} seed {w['seed']}"
    # Not all alike: the episodes end in more than one way.
    assert len({json.dumps(w["outcome"], sort_keys=True) for w in want}) > 1


@pytest.mark.parametrize("scenario", ["strike", "strike-fixed-wing"])
def test_the_strike_family_bit_for_bit_and_its_agents_see_their_rows(scenario: str) -> None:
    from sead_gym.strike import StrikeParallelEnv

    n = EPISODES
    want = rust_episodes(scenario, n, 30_000, "wide")
    env = sead_gym.SeadEnv(scenario=scenario, randomise="wide")
    got = [python_episode(env, 30_000 + k) for k in range(n)]
    assert len(want) == len(got) == n
    for w, g in zip(want, got):
        assert w == g, f"{scenario} seed {w['seed']}"
    assert len({json.dumps(w["outcome"], sort_keys=True) for w in want}) > 1
    # The PettingZoo env's agents see the rows of the same observation.
    par = StrikeParallelEnv(scenario=scenario, randomise="wide")
    obs, _ = par.reset(seed=30_000)
    full, _ = env.reset(seed=30_000)
    rows = full.reshape(len(par.possible_agents), -1)
    for i, agent in enumerate(par.possible_agents):
        np.testing.assert_array_equal(obs[agent], rows[i])


def test_the_vector_env_steps_as_single_envs_and_autoresets_next_step() -> None:
    n, steps = 8, 1100
    venv = SeadVectorEnv(num_envs=n, scenario="fighter-decoy")
    singles = [gymnasium.make("sead/FighterDecoy-v1").unwrapped for _ in range(n)]
    obs = venv.reset(seed=5)[0]
    for i, e in enumerate(singles):
        o, _ = e.reset(seed=_sead.derived_seed(5, i))
        np.testing.assert_array_equal(obs[i], o)
    rng = np.random.default_rng(0)
    ended = np.zeros(n, dtype=bool)
    saw_reset = False
    for _ in range(steps):
        a = rng.uniform(-1, 1, size=(n, venv.single_action_space.shape[0])).astype(np.float32)
        obs, rew, term, trunc, info = venv.step(a)
        for i, e in enumerate(singles):
            if ended[i]:
                # NEXT_STEP: this call reset it (its stream going on), reward 0.
                o, _ = e.reset()
                assert rew[i] == 0.0 and not term[i] and not trunc[i]
                saw_reset = True
            else:
                o, r, te, tr, inf = e.step(a[i])
                assert (rew[i], term[i], trunc[i]) == (r, te, tr)
                assert info["outcome"][i] == {None: 0, "success": 1, "failure": 2, "truncated": 3}[
                    inf.get("outcome", {}).get("status")
                ]
            np.testing.assert_array_equal(obs[i], o)
        ended = term | trunc
    assert saw_reset
    assert venv.observation_space.shape == (n, venv.single_observation_space.shape[0])


def test_the_picture_is_the_episode_so_far() -> None:
    env = gymnasium.make("sead/FighterJammer-v1", render_mode="svg")
    env.reset(seed=4)
    at_start = env.render()
    for _ in range(10):
        env.step(np.array([1.0, -1.0, 1.0, -1.0], dtype=np.float32))
    ten = env.render()
    for _ in range(10):
        env.step(np.array([1.0, -1.0, 1.0, -1.0], dtype=np.float32))
    twenty = env.render()
    assert len({at_start, ten, twenty}) == 3
    assert "after 40 s" in ten and "after 80 s" in twenty and "after 0 s" in at_start


def test_unseeded_starts_differ_and_options_apply_to_one_reset() -> None:
    a = gymnasium.make("sead/FighterJammer-v1").unwrapped
    b = gymnasium.make("sead/FighterJammer-v1").unwrapped
    assert not np.array_equal(a.reset()[0], b.reset()[0]), "seeded from entropy"
    v = SeadVectorEnv(num_envs=4, randomise="wide")
    rows = v.reset()[0]
    assert len({r.tobytes() for r in rows}) == 4
    # `randomise` for one reset: the next one draws as the env was made to.
    nominal = a.reset(seed=2, options={"randomise": "none"})[0]
    assert np.array_equal(nominal, a.reset(seed=3, options={"randomise": "none"})[0])
    assert not np.array_equal(a.reset(seed=2)[0], a.reset(seed=3)[0])
    # A seed with a situation seeds the starts after it.
    sit = {"uavs": np.array([[40.0, 40.0], [30.0, 30.0]]), "sams": [[80.0, 80.0]]}
    a.reset(seed=5, options={"situation": sit})
    after = a.reset()[0]
    a.reset(seed=5, options={"situation": sit})
    assert np.array_equal(after, a.reset()[0])
    with pytest.raises(ValueError, match="unknown reset options"):
        a.reset(options={"randomize": "wide"})
    with pytest.raises(TypeError):
        SeadVectorEnv(num_envs=2, randomize="wide")
    seeds = [11, 12, 13, 14]
    each = v.reset(seed=seeds)[0]
    for i, s in enumerate(seeds):
        np.testing.assert_array_equal(each[i], b.reset(seed=s, options={"randomise": "wide"})[0])


def test_make_vec_builds_the_rust_vector_env() -> None:
    venv = gymnasium.make_vec("sead/FighterJammer-v1", num_envs=4, vectorization_mode="vector_entry_point")
    obs, _ = venv.reset(seed=1)
    assert obs.shape == (4, venv.single_observation_space.shape[0])
    obs, *_ = venv.step(venv.action_space.sample())
    assert obs.dtype == np.float32


def test_bad_arguments_are_clear_errors() -> None:
    with pytest.raises(ValueError, match="unknown scenario"):
        _sead.Env("fighter-fighter")
    with pytest.raises(ValueError, match="unknown observation layout"):
        _sead.Env("fighter-jammer", "compass")
    with pytest.raises(ValueError, match="randomise"):
        _sead.Env("fighter-jammer", None, None, "everywhere")
    env = _sead.Env("fighter-jammer")
    with pytest.raises(ValueError, match="reset"):
        env.step(np.zeros(4, dtype=np.float32))
    env.reset(0, None)
    with pytest.raises(ValueError, match="action"):
        env.step(np.zeros(3, dtype=np.float32))
    with pytest.raises(ValueError, match="situation"):
        env.reset(None, "{\"uavs\": 1}")
    venv = _sead.VecEnv("fighter-jammer", 2)
    venv.reset(0)
    with pytest.raises(ValueError, match=r"actions must be \[2, 4\]"):
        venv.step(np.zeros((3, 4), dtype=np.float32))
