"""Evaluation of an ONNX policy over many starts, in one process or fanned out over
Ray actors that each own a vector env (issue 27). The starts are seeds; they are
flown in chunks of ``chunk`` environments, the same chunks whoever flies them, so the
results are the same, start for start, on one process, on a local Ray or on a
cluster (``ray.init(address=…)``, or ``RAY_ADDRESS``). The policy runs in ONNX
Runtime with one thread (its actions do not depend on the batch; the project's
contract: input ``obs``, output ``action``).
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from sead_gym import _sead

#: Environments flown together.
CHUNK = 256


def _session(model: bytes) -> Any:
    import onnxruntime as ort

    opts = ort.SessionOptions()
    opts.intra_op_num_threads = 1
    opts.inter_op_num_threads = 1
    return ort.InferenceSession(model, opts, providers=["CPUExecutionProvider"])


def fly_chunk(model: bytes, seeds: Sequence[int], randomise: str | None) -> list[tuple[int, int, int]]:
    """Flies the policy from the starts of ``seeds`` (one environment each) to their
    ends, in the scenario, observation layout and action frame its metadata names (as
    the server's loader reads them): ``(seed, outcome code, steps)`` per start (1
    success, 2 failure, 3 truncated)."""
    session = _session(model)
    meta = session.get_modelmeta().custom_metadata_map
    n = len(seeds)
    venv = _sead.VecEnv.for_model(meta, n, randomise)
    # One row per UAV under the `unit` layouts: the model takes rows, not packages.
    row = int(meta["sead.obs_dim"])
    obs = venv.reset_each(list(seeds))
    done = np.zeros(n, dtype=bool)
    code = np.zeros(n, dtype=np.int8)
    steps = np.zeros(n, dtype=np.int64)
    t = 0
    while not done.all():
        rows = np.ascontiguousarray(obs.reshape(-1, row))
        action = session.run(["action"], {"obs": rows})[0].reshape(n, venv.act_dim)
        obs, _, term, trunc, outcome = venv.step(np.ascontiguousarray(action, dtype=np.float32))
        t += 1
        now = (term | trunc) & ~done
        code[now] = outcome[now]
        steps[now] = t
        done |= now
    return [(int(s), int(c), int(k)) for s, c, k in zip(seeds, code, steps)]


def chunks(seeds: Sequence[int], chunk: int) -> list[list[int]]:
    return [list(seeds[i : i + chunk]) for i in range(0, len(seeds), chunk)]


def evaluate(
    model_path: str, seeds: Sequence[int], randomise: str | None = None, chunk: int = CHUNK
) -> list[tuple[int, int, int]]:
    """One process: every chunk in turn."""
    model = open(model_path, "rb").read()
    out: list[tuple[int, int, int]] = []
    for c in chunks(seeds, chunk):
        out.extend(fly_chunk(model, c, randomise))
    return out


def evaluate_on_ray(
    model_path: str,
    seeds: Sequence[int],
    workers: int = 2,
    randomise: str | None = None,
    chunk: int = CHUNK,
) -> list[tuple[int, int, int]]:
    """The same evaluation fanned out over ``workers`` Ray actors, each owning its
    vector env and its ONNX session, the chunks dealt round robin; results in the
    starts' order. Uses the Ray the caller initialised (``ray.init()``: local, or a
    cluster's address), else starts a local one."""
    import ray

    if not ray.is_initialized():
        ray.init(include_dashboard=False, log_to_driver=False)

    @ray.remote(num_cpus=1)
    class Evaluator:
        def __init__(self, model: bytes) -> None:
            self.model = model

        def fly(self, seeds: list[int]) -> list[tuple[int, int, int]]:
            return fly_chunk(self.model, seeds, randomise)

    model = open(model_path, "rb").read()
    actors = [Evaluator.remote(model) for _ in range(workers)]
    parts = chunks(seeds, chunk)
    futures = [actors[k % workers].fly.remote(c) for k, c in enumerate(parts)]
    out: list[tuple[int, int, int]] = []
    for r in ray.get(futures):
        out.extend(r)
    return out
