#!/usr/bin/env bash
# Issue 27: builds the Python package (python/, PyO3 + maturin) into its own venv
# (.cache/venv-gym, from python/requirements-test.txt) and runs its tests: Gymnasium's
# and PettingZoo's API checkers on every environment, the same episodes, bit for bit,
# as the Rust simulator's (examples/episode_digests.rs), and a policy exported from
# Python loaded by the real server, which plans with it. Extra arguments go to
# pytest.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
venv="${SEAD_CACHE_DIR:-$root/.cache}/venv-gym"
# shellcheck source=lib/venv.sh
. "$root/scripts/lib/venv.sh"
ensure_venv "$venv" "$root/python/requirements-test.txt"
# The extension crate keeps the root's rules: rustfmt and clippy -D warnings.
export CARGO_TARGET_DIR="$root/target"
(cd python && cargo fmt -- --check && cargo clippy --locked --release --quiet -- -D warnings)
python3 scripts/code-size.py --root python/src
# The extension, built with the venv's maturin into the venv (one shared target/).
(cd python && VIRTUAL_ENV="$venv" PATH="$venv/bin:$PATH" maturin develop --release --locked -q)
cargo build --release --locked --quiet --example episode_digests
cargo build --release --locked --quiet --bin sead-planner
export SEAD_EPISODE_DIGESTS="$root/target/release/examples/episode_digests"
# The real planner and ONNX Runtime, for the exported policies' test.
export SEAD_PLANNER="$root/target/release/sead-planner"
SEAD_ORT_LIB="$(scripts/fetch-onnxruntime.sh)"
export SEAD_ORT_LIB ORT_DISABLE_TELEMETRY=1
"$venv/bin/python" -m pytest -q python/tests "$@"
