#!/usr/bin/env bash
# Training in Python with the heavier stack (issue 27), in a venv of its own
# (.cache/venv-rllib, python/requirements-rllib.txt: torch, whose PyPI wheel pulls
# the CUDA libraries — several GB — and ray[rllib]); never run by CI or the README's
# two commands. Builds the package into it, then runs one of:
#   scripts/python-rllib.sh ppo   [args]   python/examples/ppo.py (CleanRL-style PPO,
#                                          exported to the ONNX contract, evaluated)
#   scripts/python-rllib.sh rllib [args]   python/examples/rllib_ppo.py (RLlib's PPO;
#                                          RAY_ADDRESS=… runs it on a cluster)
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
venv="${SEAD_CACHE_DIR:-$root/.cache}/venv-rllib"
# shellcheck source=lib/venv.sh
. "$root/scripts/lib/venv.sh"
ensure_venv "$venv" "$root/python/requirements-rllib.txt"
export CARGO_TARGET_DIR="$root/target"
(cd python && VIRTUAL_ENV="$venv" PATH="$venv/bin:$PATH" maturin develop --release --locked -q)
what=${1:-ppo}
shift || true
case "$what" in
  ppo) exec "$venv/bin/python" python/examples/ppo.py "$@" ;;
  rllib) exec "$venv/bin/python" python/examples/rllib_ppo.py "$@" ;;
  *) echo "ppo or rllib, not $what" >&2; exit 2 ;;
esac
