#!/usr/bin/env bash
# The planning-by-search experiments of docs/experiments.md ("Planning by search"):
#  1. the held-out sets (1000 local + 1000 wide, nominal, Fig. 13; the default seed no
#     search setting was chosen on) for the policy alone, policy + search (auto, best)
#     and search with no policy, at the default budget, timed;
#  2. a budget sweep on the first 200 + 200 held-out situations: success and mean steps
#     against candidates × iterations, for policy + search (best) and search alone.
# The search's settings (temperature, spreads, default budget) were chosen on the
# trainer's evaluation seed (`eval --seed 6822243279803777026`), not on these sets.
# Writes docs/experiments/search-*.json, search-budget.csv and the figures. About 30 min.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
SEAD_ORT_LIB="$(scripts/fetch-onnxruntime.sh)"
export SEAD_ORT_LIB
cargo build --release --locked --quiet
bin=target/release/sead-planner
out=docs/experiments
for sc in fighter-jammer fighter-decoy; do
  # The tables in docs/experiments.md are of the models shipped then (the clones).
  model=models/baselines/$sc-clone.onnx
  "$bin" eval --policy scripted --scenario "$sc" --json --timed >"$out/search-$sc-scripted.json"
  "$bin" eval --policy "$model" --json --timed --search none >"$out/search-$sc-none.json"
  "$bin" eval --policy "$model" --json --timed --search auto >"$out/search-$sc-auto.json"
  "$bin" eval --policy "$model" --json --timed --search best >"$out/search-$sc-best.json"
  "$bin" eval --policy "$model" --json --timed --search best --prior none >"$out/search-$sc-search-only.json"
  for budget in "8 2" "16 4" "32 8" "64 8" "128 16"; do
    set -- $budget
    "$bin" eval --policy "$model" --json --timed --episodes 200 --search best --candidates "$1" --iterations "$2" \
      >"$out/search-$sc-sweep-best-$1x$2.json"
    "$bin" eval --policy "$model" --json --timed --episodes 200 --search best --prior none --candidates "$1" --iterations "$2" \
      >"$out/search-$sc-sweep-none-$1x$2.json"
  done
  "$bin" eval --policy "$model" --json --timed --episodes 200 --search none >"$out/search-$sc-sweep-policy.json"
done
python3 scripts/summarise-search.py "$out"
