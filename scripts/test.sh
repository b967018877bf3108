#!/usr/bin/env bash
# The README's test command. Installs what the tests need (ONNX Runtime from the PyPI
# wheel, the Python `onnx` checker in a venv), then runs the whole test suite.
# Extra arguments go to `cargo test`.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
SEAD_ORT_LIB="$(scripts/fetch-onnxruntime.sh)"
SEAD_PYTHON="$(scripts/setup-python.sh)"
export SEAD_ORT_LIB SEAD_PYTHON
# ONNX Runtime writes nothing under the home and sends nothing (see policy::runtime).
export ORT_DISABLE_TELEMETRY=1
cargo test --locked "$@"
