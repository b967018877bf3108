#!/usr/bin/env bash
# Trains the shipped `strike` and `strike-fixed-wing` models (issue 26): the `unit`
# layout's one network per UAV, issue 25's learner (PPO + policy improvement at its own
# states, failed starts replayed), no hand tactic, on a curriculum over package sizes —
# 4v2, then fine-tuned on 6v4, then on 12v8 (scripts/learn/strike/improve*.toml) — and
# the fixed-wing model on 4v2. Each stage starts from the one before (`--init-from`).
# Runs go to runs/strike-*; the models to models/. Single-threaded and seeded: the same
# commands give the same models on the same build.
# ALLOCATION=1 then trains the allocation level's policy (the `unit_target` layout, not
# shipped): 4v2 from the 4v2 run, then the 6v4 mixture of package sizes, to
# runs/strike-target-4v2 and runs/strike-mix-6v4 (docs/experiments.md, "(c′)").
#   STAGES="4v2 6v4 12v8" FIXED_WING=1 ALLOCATION=0 scripts/learn-strike.sh
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
cargo build --release --locked --quiet
bin=./target/release/sead-planner
stages=${STAGES:-"4v2 6v4 12v8"}
prev=""
last=""
for s in $stages; do
  cfg=scripts/learn/strike/improve-$s.toml
  [ "$s" = 4v2 ] && cfg=scripts/learn/strike/improve.toml
  out=runs/strike-$s
  init=()
  [ -n "$prev" ] && init=(--init-from "$prev")
  "$bin" train --config "$cfg" --out "$out" "${init[@]}" --quiet
  prev=$out
  last=$out
done
"$bin" train --out "$last" --resume --eval-episodes 200 --export models/strike.onnx --model-name strike
if [ "${FIXED_WING:-1}" = 1 ]; then
  "$bin" train --config scripts/learn/strike/improve-fixed-wing.toml --out runs/strike-fixed-wing-4v2 --quiet --eval-episodes 200 \
    --export models/strike-fixed-wing.onnx --model-name strike-fixed-wing
fi
if [ "${ALLOCATION:-0}" = 1 ]; then
  "$bin" train --config scripts/learn/strike/target-4v2.toml --out runs/strike-target-4v2 \
    --init-from runs/strike-4v2 --quiet
  "$bin" train --config scripts/learn/strike/target-mix-6v4.toml --out runs/strike-mix-6v4 \
    --init-from runs/strike-target-4v2 --quiet
fi
