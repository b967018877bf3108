"""Issue 27's throughput figure, the Python side: ``SeadVectorEnv`` stepping N
environments with numpy actions (random, drawn beforehand, cycled) for a few seconds
on one core; prints env steps per second as JSON. ``scripts/python-bench.sh`` runs it
beside ``examples/vec_env_rate.rs`` (the Rust vector env) on the same machine.

``python bench_vector.py SCENARIO [N] [SECONDS]``
"""

import json
import sys
import time

import numpy as np

from sead_gym.vector import SeadVectorEnv


def main() -> None:
    scenario = sys.argv[1] if len(sys.argv) > 1 else "fighter-jammer"
    n = int(sys.argv[2]) if len(sys.argv) > 2 else 256
    secs = float(sys.argv[3]) if len(sys.argv) > 3 else 3.0
    venv = SeadVectorEnv(num_envs=n, scenario=scenario)
    venv.reset(seed=1)
    rng = np.random.default_rng(7)
    a = venv.single_action_space.shape[0]
    batches = [rng.uniform(-1, 1, size=(n, a)).astype(np.float32) for _ in range(64)]
    steps = 0
    t0 = time.perf_counter()
    while time.perf_counter() - t0 < secs:
        for b in batches:
            venv.step(b)
        steps += 64 * n
    rate = steps / (time.perf_counter() - t0)
    print(json.dumps({"side": "python", "scenario": scenario, "num_envs": n, "env_steps_per_s": round(rate)}))


if __name__ == "__main__":
    main()
