"""Evaluation fanned out over Ray actors, each owning a vector env (issue 27): 10,000
starts on a local Ray with two workers give the same results, start for start, as the
single-process evaluation."""

from __future__ import annotations

from pathlib import Path

import ray

from sead_gym.evaluate import evaluate, evaluate_on_ray

MODELS = Path(__file__).resolve().parents[2] / "models"
MODEL = MODELS / "fighter-jammer.onnx"


def test_a_strike_model_is_evaluated_row_by_row() -> None:
    # The `unit` layout: one row per UAV; the evaluation feeds the model rows.
    out = evaluate(str(MODELS / "strike.onnx"), list(range(500, 564)), randomise="local")
    assert len(out) == 64
    assert sum(c == 1 for _, c, _ in out) / 64 > 0.8


def test_ray_with_two_workers_matches_the_single_process_evaluation() -> None:
    seeds = list(range(1_000_000, 1_010_000))
    single = evaluate(str(MODEL), seeds, randomise="wide")
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        fanned = evaluate_on_ray(str(MODEL), seeds, workers=2, randomise="wide")
    finally:
        ray.shutdown()
    assert len(single) == len(fanned) == 10_000
    assert single == fanned
    success = sum(c == 1 for _, c, _ in single) / len(single)
    # The shipped policy wins most wide starts (its card: about 97 % deterministic).
    assert success > 0.8, success
    assert {c for _, c, _ in single} <= {1, 2, 3}
