#!/usr/bin/env bash
# Issue 27's throughput figure: the Python vector env (SeadVectorEnv, numpy actions)
# and the Rust one (sim::VecEnv, examples/vec_env_rate.rs) stepping N = 256
# environments of each paper scenario on one core each, one after the other in one
# run, so that their ratio is measured on the same machine at the same time. Builds
# the package first (scripts/python-test.sh's venv). Prints JSON lines.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
venv="${SEAD_CACHE_DIR:-$root/.cache}/venv-gym"
[ -x "$venv/bin/python" ] || { echo "run scripts/python-test.sh first" >&2; exit 1; }
export CARGO_TARGET_DIR="$root/target"
(cd python && VIRTUAL_ENV="$venv" PATH="$venv/bin:$PATH" maturin develop --release --locked -q)
cargo build --release --locked --quiet --example vec_env_rate
n=${N:-256}
secs=${SECONDS_EACH:-5}
for sc in fighter-jammer fighter-decoy fighter-jammer-fixed-wing fighter-decoy-fixed-wing; do
  taskset -c 0 "$venv/bin/python" python/bench_vector.py "$sc" "$n" "$secs"
  taskset -c 0 ./target/release/examples/vec_env_rate "$sc" "$n" "$secs"
done
