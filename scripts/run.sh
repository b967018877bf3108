#!/usr/bin/env bash
# The README's run command: fetches ONNX Runtime (PyPI wheel) and runs the planning
# service with the shipped default models in models/. Extra arguments go to `serve`
# (e.g. --addr 0.0.0.0:8080); every flag also has a SEAD_* environment variable.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
SEAD_ORT_LIB="$(scripts/fetch-onnxruntime.sh)"
export SEAD_ORT_LIB
exec cargo run --release --locked --quiet -- serve "$@"
