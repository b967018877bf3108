"""``SeadEnv``: one single-package scenario as a ``gymnasium.Env``."""

from __future__ import annotations

import json
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

from sead_gym import _sead

#: Registered ids and the built-in scenarios they play.
SCENARIOS = {
    "sead/FighterJammer-v1": "fighter-jammer",
    "sead/FighterDecoy-v1": "fighter-decoy",
    "sead/FighterJammerFixedWing-v1": "fighter-jammer-fixed-wing",
    "sead/FighterDecoyFixedWing-v1": "fighter-decoy-fixed-wing",
}


def spaces_of(env: Any) -> tuple[spaces.Box, spaces.Box]:
    """The observation and action spaces of a ``_sead`` environment: the versioned
    contract's sizes (observations unbounded, actions in [-1, 1])."""
    obs = spaces.Box(-np.inf, np.inf, shape=(env.obs_dim,), dtype=np.float32)
    act = spaces.Box(-1.0, 1.0, shape=(env.act_dim,), dtype=np.float32)
    return obs, act


def _plain(x: Any) -> Any:
    """numpy arrays and scalars in a situation, as JSON takes them."""
    if hasattr(x, "tolist"):
        return x.tolist()
    raise TypeError(f"{type(x).__name__} in a situation")


def _info(raw: str) -> dict[str, Any]:
    """The engine's info: ``step``, ``events`` and, only once the episode has ended,
    ``outcome`` (a key of one type whenever present, as Gymnasium's vector envs need
    to merge infos)."""
    info = json.loads(raw)
    if info.get("outcome") is None:
        info.pop("outcome", None)
    return info


class SeadEnv(gymnasium.Env):
    """A built-in scenario of the crate's simulator.

    ``reset(seed=…, options={"situation": {"uavs": [[x, y], …], "sams": [[x, y]]},
    "randomise": "local" | "wide" | "none"})``: a start drawn by the randomisation
    (re-seeded by ``seed``, else its stream goes on), or the situation given (km),
    checked. ``step(action)`` returns ``(obs, reward, terminated, truncated, info)``,
    ``info`` holding ``step``, the step's ``events`` and, at the end only, the
    ``outcome``.
    ``render()`` is the project's picture of the episode so far (``rgb_array``: an
    ``[H, W, 3]`` array; ``svg``: the SVG document), its actions flown again; an
    episode under way is drawn to this step (its caption then reads "truncated").
    The first reset without a seed seeds from entropy (Gymnasium's rule); later ones
    go on with the stream. ``randomise`` in the options applies to that reset only.

    The observation layout and action frame default to the scenario's; ``layout`` and
    ``action_layout`` are the names the ONNX metadata of a model for it must carry.
    """

    metadata = {"render_modes": ["rgb_array", "svg"], "render_fps": 4}

    def __init__(
        self,
        scenario: str = "fighter-jammer",
        observation: str | None = None,
        action_frame: str | None = None,
        randomise: str | None = None,
        render_mode: str | None = None,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode is one of {self.metadata['render_modes']}")
        self._env = _sead.Env(scenario, observation, action_frame, randomise)
        #: How starts are drawn unless a reset's options say otherwise.
        self.randomise = self._env.randomise
        self._seeded = False
        self.observation_space, self.action_space = spaces_of(self._env)
        self.render_mode = render_mode
        self.scenario = self._env.scenario
        #: (name, version) of the observation layout.
        self.layout = self._env.layout
        #: The action layout string.
        self.action_layout = self._env.action_layout

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        if seed is None and not self._seeded:
            # Gymnasium's rule: the first reset without a seed seeds from entropy
            # (through `np_random`, which `super().reset` just seeded so).
            seed = int(self.np_random.integers(2**63))
        self._seeded = True
        options = dict(options or {})
        unknown = set(options) - {"situation", "randomise"}
        if unknown:
            raise ValueError(f"unknown reset options {sorted(unknown)}: situation, randomise")
        # An option for this reset only.
        self._env.set_randomise(options.get("randomise", self.randomise))
        situation = options.get("situation")
        obs, info = self._env.reset(
            seed, json.dumps(situation, default=_plain) if situation is not None else None
        )
        return obs, _info(info)

    def step(
        self, action: np.ndarray
    ) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        a = np.ascontiguousarray(action, dtype=np.float32).reshape(-1)
        obs, reward, terminated, truncated, info = self._env.step(a)
        return obs, float(reward), bool(terminated), bool(truncated), _info(info)

    def render(self) -> np.ndarray | str | None:
        if self.render_mode == "rgb_array":
            return self._env.render_rgb()
        if self.render_mode == "svg":
            return self._env.render_svg()
        return None
