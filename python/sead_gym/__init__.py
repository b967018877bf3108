"""The SEAD planner's simulator in Python (issue 27).

The engine is the crate's own ``sim::Env`` (``sead_gym._sead``, built from
``python/src/lib.rs`` with PyO3), not a re-implementation, behind the conventions of
the Python RL ecosystems:

* :class:`SeadEnv` — a ``gymnasium.Env`` per single-package scenario, registered as
  ``sead/FighterJammer-v1``, ``sead/FighterDecoy-v1`` and their ``…FixedWing-v1``
  variants (``gymnasium.make`` and ``gymnasium.make_vec``);
* :class:`SeadVectorEnv` — a ``gymnasium.vector.VectorEnv`` stepping N environments in
  one Rust call, numpy in and out, ``NEXT_STEP`` autoreset;
* :class:`StrikeParallelEnv` (``sead_gym.strike``, needs ``pettingzoo``) — the
  ``strike`` family as a PettingZoo ``ParallelEnv``, one agent per UAV.
"""

import gymnasium

from sead_gym.env import SCENARIOS, SeadEnv
from sead_gym.vector import SeadVectorEnv

__all__ = ["SCENARIOS", "SeadEnv", "SeadVectorEnv", "register_envs"]


def register_envs() -> None:
    """Registers every scenario's id with Gymnasium (done on import)."""
    for env_id, scenario in SCENARIOS.items():
        if env_id in gymnasium.registry:
            continue
        gymnasium.register(
            id=env_id,
            entry_point="sead_gym.env:SeadEnv",
            vector_entry_point="sead_gym.vector:SeadVectorEnv",
            kwargs={"scenario": scenario},
        )


register_envs()
