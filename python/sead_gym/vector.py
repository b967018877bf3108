"""``SeadVectorEnv``: N environments stepped in one Rust call."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.vector import VectorEnv
from gymnasium.vector.utils import batch_space

from sead_gym import _sead
from sead_gym.env import spaces_of

try:  # Gymnasium ≥ 1.1
    from gymnasium.vector import AutoresetMode

    _NEXT_STEP: Any = AutoresetMode.NEXT_STEP
except ImportError:  # pragma: no cover - Gymnasium 1.0
    _NEXT_STEP = "NextStep"

#: ``info["outcome"]`` codes.
OUTCOMES = {0: None, 1: "success", 2: "failure", 3: "truncated"}


class SeadVectorEnv(VectorEnv):
    """``num_envs`` environments of one built-in scenario, stepped together in Rust
    with the GIL released: ``step(actions [N, act_dim])`` returns numpy arrays, no
    per-environment Python work. Autoreset is Gymnasium 1.x's default, ``NEXT_STEP``:
    the step after an episode's end resets that environment and ignores its action.
    ``reset(seed=s)`` seeds environment ``i`` with a seed derived from ``(s, i)``, a
    list of seeds one environment each, and the first reset without a seed from
    entropy; ``options={"randomise": …}`` applies to that reset.
    ``info["outcome"]`` codes each environment's end this step (0 going on, 1
    success, 2 failure, 3 truncated)."""

    metadata = {"autoreset_mode": _NEXT_STEP, "render_modes": []}

    def __init__(
        self,
        num_envs: int = 1,
        scenario: str = "fighter-jammer",
        observation: str | None = None,
        action_frame: str | None = None,
        randomise: str | None = None,
        render_mode: str | None = None,
    ) -> None:
        if render_mode is not None:
            raise ValueError("the vector env renders nothing: render one SeadEnv instead")
        self._env = _sead.VecEnv(scenario, num_envs, observation, action_frame, randomise)
        self.num_envs = num_envs
        #: A single environment of the same scenario: the contract's names
        #: (``sead_gym.export`` reads them).
        self._probe = _sead.Env(scenario, observation, action_frame, randomise)
        self.randomise = self._env.randomise
        self._seeded = False
        self.single_observation_space, self.single_action_space = spaces_of(self._probe)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self.scenario = scenario

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        options = dict(options or {})
        unknown = set(options) - {"randomise"}
        if unknown:
            raise ValueError(f"unknown reset options {sorted(unknown)}: randomise")
        self._env.set_randomise(options.get("randomise", self.randomise))
        if isinstance(seed, (list, tuple)):
            if len(seed) != self.num_envs:
                raise ValueError(f"{len(seed)} seeds for {self.num_envs} environments")
            self._seeded = True
            return self._env.reset_each([int(s) for s in seed]), {}
        if seed is None and not self._seeded:
            # The first reset without a seed seeds from entropy, as Gymnasium's.
            seed = int(np.random.SeedSequence().generate_state(1, np.uint64)[0] >> 1)
        self._seeded = True
        return self._env.reset(seed), {}

    def step(
        self, actions: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        a = np.ascontiguousarray(actions, dtype=np.float32)
        obs, rewards, terminated, truncated, outcome = self._env.step(a)
        return obs, rewards, terminated, truncated, {"outcome": outcome}
