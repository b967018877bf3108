"""A policy made in Python — here an ONNX graph written with ``onnx.helper``, as any
framework's export would be — given the contract by ``sead_gym.export`` loads in the
real server and plans; one without it is refused with the reason."""

from __future__ import annotations

import json
import os
import re
import subprocess
import urllib.request
from pathlib import Path

import numpy as np
import onnx
import pytest
from onnx import TensorProto, helper, numpy_helper

import gymnasium
import sead_gym  # noqa: F401  (registers the ids)
from sead_gym.export import add_contract


def linear_policy(obs_dim: int, act_dim: int, path: Path) -> None:
    """``action = tanh(obs W)``, ``value = obs v``: a trained network's shape."""
    rng = np.random.default_rng(3)
    w = numpy_helper.from_array(rng.normal(0, 0.3, (obs_dim, act_dim)).astype(np.float32), "W")
    v = numpy_helper.from_array(rng.normal(0, 0.3, (obs_dim, 1)).astype(np.float32), "V")
    graph = helper.make_graph(
        [
            helper.make_node("MatMul", ["obs", "W"], ["pre"]),
            helper.make_node("Tanh", ["pre"], ["action"]),
            helper.make_node("MatMul", ["obs", "V"], ["value"]),
        ],
        "python-policy",
        [helper.make_tensor_value_info("obs", TensorProto.FLOAT, ["n", obs_dim])],
        [
            helper.make_tensor_value_info("action", TensorProto.FLOAT, ["n", act_dim]),
            helper.make_tensor_value_info("value", TensorProto.FLOAT, ["n", 1]),
        ],
        initializer=[w, v],
    )
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 17)])
    model.ir_version = 8
    onnx.save(model, path)


def serve(models: Path) -> tuple[subprocess.Popen, int]:
    exe = os.environ["SEAD_PLANNER"]
    p = subprocess.Popen(
        [exe, "serve", "--addr", "127.0.0.1:0", "--models", str(models), "--log-format", "human"],
        stderr=subprocess.PIPE,
        stdout=subprocess.DEVNULL,
        text=True,
    )
    assert p.stderr is not None
    log = []
    for line in p.stderr:
        log.append(line)
        m = re.search(r"port=(\d+)", line)
        if "serving" in line and m:
            return p, int(m.group(1))
    raise AssertionError(f"the server did not start: {''.join(log)}")


def post(port: int, path: str, body: dict) -> tuple[int, dict]:
    req = urllib.request.Request(
        f"http://127.0.0.1:{port}{path}",
        data=json.dumps(body).encode(),
        headers={"content-type": "application/json"},
    )
    try:
        with urllib.request.urlopen(req, timeout=60) as r:
            return r.status, json.loads(r.read())
    except urllib.error.HTTPError as e:
        return e.code, json.loads(e.read())


def test_a_python_policy_with_the_contract_loads_in_the_server_and_plans(tmp_path: Path) -> None:
    env = gymnasium.make("sead/FighterJammer-v1")
    raw = tmp_path / "raw.onnx"
    linear_policy(env.observation_space.shape[0], env.action_space.shape[0], raw)
    models = tmp_path / "models"
    models.mkdir()
    add_contract(str(raw), str(models / "py-policy.onnx"), env, "py-policy", algorithm="python-test")
    check = subprocess.run(
        [os.environ["SEAD_PLANNER"], "check-model", str(models / "py-policy.onnx")],
        capture_output=True,
        text=True,
    )
    assert check.returncode == 0, check.stderr
    proc, port = serve(models)
    try:
        status, answer = post(
            port,
            "/plan",
            {
                "scenario": "fighter-jammer",
                "model": "py-policy",
                "search": {"mode": "none"},
                "situation": {
                    "uavs": [{"x_km": 40, "y_km": 40}, {"x_km": 30, "y_km": 30}],
                    "sams": [{"x_km": 80, "y_km": 80}],
                },
            },
        )
        assert status == 200, answer
        assert answer["model"]["name"] == "py-policy"
        assert answer["model"]["algorithm"] == "python-test"
        assert answer["steps"] > 0 and answer["decisions"]
    finally:
        proc.terminate()
        proc.wait(timeout=30)


def test_the_contract_of_a_vector_env_is_its_single_envs() -> None:
    from sead_gym.export import contract_metadata
    from sead_gym.vector import SeadVectorEnv

    single = gymnasium.make("sead/FighterDecoy-v1")
    vector = SeadVectorEnv(num_envs=3, scenario="fighter-decoy")
    assert contract_metadata(vector, "m") == contract_metadata(single, "m")


def test_an_export_without_the_contract_or_with_the_wrong_names_is_refused(tmp_path: Path) -> None:
    env = gymnasium.make("sead/FighterDecoy-v1")
    raw = tmp_path / "raw.onnx"
    linear_policy(env.observation_space.shape[0], env.action_space.shape[0], raw)
    out = subprocess.run(
        [os.environ["SEAD_PLANNER"], "check-model", str(raw)], capture_output=True, text=True
    )
    assert out.returncode != 0 and "sead.contract" in (out.stderr + out.stdout)
    wide = tmp_path / "wide.onnx"
    linear_policy(env.observation_space.shape[0] + 1, env.action_space.shape[0], wide)
    with pytest.raises(ValueError, match=r"`obs` is \['n', 23\]"):
        add_contract(str(wide), str(tmp_path / "x.onnx"), env, "x")
    model = onnx.load(raw)
    model.graph.output[1].name = "v"
    bad = tmp_path / "bad.onnx"
    onnx.save(model, bad)
    with pytest.raises(ValueError, match="outputs `action` and `value`"):
        add_contract(str(bad), str(tmp_path / "x.onnx"), env, "x")
