"""Policies trained in Python, served by the planner: the project's ONNX contract
(``src/policy/contract.rs``, ``sead-policy/1``) written into any framework's export.

The graph must take ``obs`` float32 ``[N, obs_dim]`` (raw observations: normalise
inside the graph) and give ``action`` float32 ``[N, act_dim]`` (the deterministic
action in [-1, 1]) and ``value`` float32 ``[N, 1]``; ``torch.onnx.export(…,
input_names=["obs"], output_names=["action", "value"], dynamic_axes={"obs": {0: "n"}})``
gives that. :func:`add_contract` adds the metadata the server's loader reads — the
scenario, the observation layout's name and version and the action layout, taken from
the environment the policy was trained on — so that the loader can refuse what does
not fit, and says why.
"""

from __future__ import annotations

import json
from typing import Any

CONTRACT = "sead-policy/1"


def contract_metadata(
    env: Any,
    model_name: str,
    model_version: str = "1",
    algorithm: str = "python",
    train_seed: int = 0,
    train_steps: int = 0,
    log_std: list[float] | None = None,
    config: dict[str, Any] | None = None,
) -> dict[str, str]:
    """The contract's metadata for a policy of ``env`` (a ``SeadEnv``, its vector env
    or a ``StrikeParallelEnv``: anything over a ``_sead.Env``)."""
    inner = _inner(env)
    name, version = inner.layout
    rows = inner.rows
    meta = {
        "sead.contract": CONTRACT,
        "sead.model_name": model_name,
        "sead.model_version": model_version,
        "sead.scenario": inner.scenario,
        "sead.obs_layout": name,
        "sead.obs_layout_version": str(version),
        "sead.obs_dim": str(inner.obs_dim // rows),
        "sead.action_layout": inner.action_layout,
        "sead.act_dim": str(inner.act_dim // rows),
        "sead.algorithm": algorithm,
        "sead.train_seed": str(train_seed),
        "sead.train_steps": str(train_steps),
    }
    if log_std is not None:
        meta["sead.log_std"] = json.dumps([float(x) for x in log_std])
    if config is not None:
        meta["sead.config"] = json.dumps(config)
    return meta


def add_contract(src: str, dst: str, env: Any, model_name: str, **kw: Any) -> None:
    """Writes ``src``'s ONNX model to ``dst`` with the contract's metadata (needs the
    ``onnx`` package); checks the graph's input and output names first."""
    import onnx

    model = onnx.load(src)
    inputs = [i.name for i in model.graph.input]
    outputs = [o.name for o in model.graph.output]
    if "obs" not in inputs or not {"action", "value"} <= set(outputs):
        raise ValueError(
            f"the graph takes {inputs} and gives {outputs}: the contract needs input "
            "`obs` and outputs `action` and `value`"
        )
    meta = contract_metadata(env, model_name, **kw)
    want = {
        "obs": int(meta["sead.obs_dim"]),
        "action": int(meta["sead.act_dim"]),
        "value": 1,
    }
    shapes = {v.name: _dims(v) for v in list(model.graph.input) + list(model.graph.output)}
    for name, width in want.items():
        dims = shapes[name]
        if len(dims) != 2 or dims[1] != width or isinstance(dims[0], int) and dims[0] > 0:
            raise ValueError(
                f"`{name}` is {dims}: the contract needs [N, {width}] with N dynamic"
            )
    keep = [p for p in model.metadata_props if p.key not in meta]
    del model.metadata_props[:]
    model.metadata_props.extend(keep)
    for k, v in meta.items():
        model.metadata_props.add(key=k, value=v)
    onnx.checker.check_model(model)
    onnx.save(model, dst)


def _inner(env: Any) -> Any:
    e = getattr(env, "unwrapped", env)
    # A vector env: its probe, a single env of the same scenario, carries the contract.
    for attr in ("_env", "_probe"):
        inner = getattr(e, attr, None)
        if inner is not None and hasattr(inner, "layout"):
            return inner
    raise TypeError("pass a SeadEnv, a SeadVectorEnv or a StrikeParallelEnv (or their wrappers)")


def _dims(value_info: Any) -> list[Any]:
    """A graph input's or output's dimensions: an int, or a name when dynamic."""
    return [d.dim_param or d.dim_value for d in value_info.type.tensor_type.shape.dim]
