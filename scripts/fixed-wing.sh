#!/usr/bin/env bash
# Issue 14: the fixed-wing variants' policies, trained with issue 12's recipe (no
# scripted tactic: scripts/fixed-wing/<scenario>.toml, PPO + search-guided training),
# seed SEED (default 1), JOBS runs at a time (default 2). Each run keeps the network that
# scored best on the trainer's own evaluation set. Then, once each:
#   - exports it to models/baselines/<scenario>-exit.onnx with its card (held-out 1000 + 1000,
#     deterministic, from `train --export`);
#   - evaluates it on the same held-out sets with the default `auto` search, and the
#     scripted tactic (limited the same way) and the unlimited clones (models/baselines/*-clone) beside it;
# and writes docs/experiments/fixed-wing.csv and the learning curves.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
jobs="${JOBS:-2}"
seed="${SEED:-1}"
. scripts/lib/runs.sh
out=runs/fixed-wing
mkdir -p docs/experiments
private_bin "$out"
list=$(mktemp)
for sc in fighter-jammer-fixed-wing fighter-decoy-fixed-wing; do
  # A finished run is kept (rerun it by deleting its directory).
  [ -f "$out/$sc/seed$seed/policy.json" ] && continue
  echo "$bin train --config scripts/fixed-wing/$sc.toml --seed $seed --out $out/$sc/seed$seed --eval-episodes 0 --quiet" >>"$list"
done
run_list "$list" "$jobs" $out/errors.log
rm -f "$list"
for sc in fighter-jammer-fixed-wing fighter-decoy-fixed-wing; do
  # The finished run, evaluated on the held-out sets and exported with its card.
  # Since issue 25 these are the named baselines, not the defaults.
  # A copy without its metrics.csv is resumed (older runs' columns would stop it).
  copy=$(mktemp -d)
  cp "$out/$sc/seed$seed/checkpoint.json" "$out/$sc/seed$seed/config.toml" "$copy/"
  $bin train --resume --out "$copy" --export "models/baselines/$sc-exit.onnx" --eval-episodes 1000 --quiet
  rm -rf "$copy"
done
csv=docs/experiments/fixed-wing.csv
echo "scenario,policy,search,set,episodes,success_rate,mean_steps,mean_bound" >"$csv"
row() { # scenario policy search
  $bin eval --policy "$2" --scenario "$1" --episodes 1000 --search "$3" --json \
    | python3 -c "
import json, sys
r = json.load(sys.stdin)
for s in r['sets']:
    print(','.join(str(x) for x in ['$1', '$2', '$3', s['name'], s['episodes'], s['success_rate'],
          s.get('mean_steps_to_success') or '', s.get('mean_bound_steps') or '']))
" >>"$csv"
}
for base in fighter-jammer fighter-decoy; do
  sc=$base-fixed-wing
  row "$sc" "models/baselines/$sc-exit.onnx" none
  row "$sc" "models/baselines/$sc-exit.onnx" auto
  row "$sc" scripted none
  row "$base" "models/baselines/$base-clone.onnx" none
  row "$base" scripted none
done
cat "$csv"
for sc in fighter-jammer-fixed-wing fighter-decoy-fixed-wing; do
  for metric in charts/eval_success_local charts/eval_success_wide; do
    name=$(basename "$metric")
    $bin plot --metric "$metric" --title "$sc, PPO + search-guided, no tactic: $name" \
      --out "docs/experiments/fixed-wing-$sc-$name" --curve "recipe=$out/$sc/seed$seed"
  done
done
