#!/usr/bin/env bash
# The README's run command: fetches ONNX Runtime (PyPI wheel) and runs the planner
# with the shipped default models. Extra arguments go to the subcommand.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
SEAD_ORT_LIB="$(scripts/fetch-onnxruntime.sh)"
export SEAD_ORT_LIB
cargo run --release --locked --quiet -- simulate "$@"
