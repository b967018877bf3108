"""``StrikeParallelEnv``: the ``strike`` family as a PettingZoo ``ParallelEnv``.

One agent per UAV, named as the project names units (``fighter_0``, ``jammer_0``,
``decoy_0``, …, counted per role); each sees its own row of the ``unit`` observation
layout (its own UAV, the nearest SAMs and UAVs as tokens) and commands its own heading
and speed. Every live agent is paid the package's reward. An agent shot down (or a
decoy spent) is terminated that step and removed from ``agents``; the episode's end
terminates (or truncates) all that remain. The contract has no action masks: every
action in [-1, 1]² is valid.
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from sead_gym import _sead
from sead_gym.env import _info, _plain


class StrikeParallelEnv(ParallelEnv):
    """A ``strike`` package: ``package=(fighters, jammers, decoys, sams)`` on a map of
    ``map_size_km`` (defaults: the built-in 4v2 on 200 km); ``scenario`` may be
    ``strike-fixed-wing``. ``reset(seed=…, options={"randomise": …, "situation": …})``
    as ``SeadEnv``'s."""

    metadata = {"name": "sead_strike_v1", "render_modes": ["rgb_array", "svg"]}

    def __init__(
        self,
        package: tuple[int, int, int, int] | None = None,
        map_size_km: float | None = None,
        scenario: str = "strike",
        observation: str | None = None,
        randomise: str | None = None,
        render_mode: str | None = None,
    ) -> None:
        if not scenario.startswith("strike"):
            raise ValueError("the strike family: `strike` or `strike-fixed-wing`")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode is one of {self.metadata['render_modes']}")
        self._env = _sead.Env(scenario, observation, None, randomise, package, map_size_km)
        self.randomise = self._env.randomise
        self.render_mode = render_mode
        roles = self._env.roles
        counts: dict[str, int] = {}
        names = []
        for r in roles:
            names.append(f"{r}_{counts.get(r, 0)}")
            counts[r] = counts.get(r, 0) + 1
        self.possible_agents = names
        self.agents: list[str] = []
        rows = self._env.rows
        if rows != len(names):
            raise ValueError("a strike layout has one row per UAV")
        self._row = self._env.obs_dim // rows
        self._obs_space = spaces.Box(-np.inf, np.inf, shape=(self._row,), dtype=np.float32)
        self._act_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self._index = {a: i for i, a in enumerate(names)}

    def observation_space(self, agent: str) -> spaces.Box:
        return self._obs_space

    def action_space(self, agent: str) -> spaces.Box:
        return self._act_space

    def _split(self, obs: np.ndarray) -> dict[str, np.ndarray]:
        rows = obs.reshape(len(self.possible_agents), self._row)
        return {a: rows[self._index[a]].copy() for a in self.agents}

    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, dict[str, Any]]]:
        # Other keys are ignored: PettingZoo's API test passes options of its own.
        options = dict(options or {})
        self._env.set_randomise(options.get("randomise", self.randomise))
        situation = options.get("situation")
        obs, info = self._env.reset(
            seed, json.dumps(situation, default=_plain) if situation is not None else None
        )
        self.agents = list(self.possible_agents)
        info = _info(info)
        return self._split(obs), {a: dict(info) for a in self.agents}

    def step(self, actions: dict[str, np.ndarray]) -> tuple[
        dict[str, np.ndarray],
        dict[str, float],
        dict[str, bool],
        dict[str, bool],
        dict[str, dict[str, Any]],
    ]:
        a = np.zeros(2 * len(self.possible_agents), dtype=np.float32)
        for agent, act in actions.items():
            i = self._index[agent]
            a[2 * i : 2 * i + 2] = np.asarray(act, dtype=np.float32).reshape(2)
        obs, reward, terminated, truncated, info = self._env.step(a)
        info = _info(info)
        alive = self._env.alive()
        ended = terminated or truncated
        live = self.agents
        rewards = {ag: float(reward) for ag in live}
        terms = {
            ag: bool(terminated) or not alive[self._index[ag]] for ag in live
        }
        truncs = {ag: bool(truncated) and alive[self._index[ag]] for ag in live}
        observations = self._split(obs)
        infos = {ag: dict(info) for ag in live}
        self.agents = [] if ended else [ag for ag in live if alive[self._index[ag]]]
        return observations, rewards, terms, truncs, infos

    def render(self) -> np.ndarray | str | None:
        if self.render_mode == "rgb_array":
            return self._env.render_rgb()
        if self.render_mode == "svg":
            return self._env.render_svg()
        return None

    def close(self) -> None:
        pass
