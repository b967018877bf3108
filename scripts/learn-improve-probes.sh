#!/usr/bin/env bash
# Issue 25's single-seed probes (scripts/learn/improve/probes/*.toml, seed 1), JOBS at a
# time (default 2), each evaluated on the trainer's own evaluation set (1000 + 1000
# starts of TRAINING_EVAL_SEED, where recipes are chosen), beside the recipe's seed 1
# (runs/improve/<scenario>/seed1, from scripts/learn-improve.sh) and the tactic.
# Writes docs/experiments/improve-probes.csv. A finished probe is kept; PROBES="a b"
# trains and evaluates only those probes, keeping the CSV's rows of the others (and
# the recipe's, when its run is not here).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
jobs="${JOBS:-2}"
eval_seed=6822243279803777026 # TRAINING_EVAL_SEED
. scripts/lib/runs.sh
out=runs/improve/probes
if [ -n "${BIN:-}" ]; then bin=$BIN; else private_bin "$out"; fi
if [ -n "${PROBES:-}" ]; then
  cfgs=$(for p in $PROBES; do echo "scripts/learn/improve/probes/$p.toml"; done)
else
  cfgs=$(ls scripts/learn/improve/probes/*.toml)
fi
list=$(mktemp)
for cfg in $cfgs; do
  name=$(basename "$cfg" .toml)
  [ -f "$out/$name/policy.json" ] && continue
  echo "$bin train --config $cfg --seed 1 --out $out/$name --eval-episodes 0 --quiet" >>"$list"
done
run_list "$list" "$jobs" "$out/errors.log"
rm -f "$list"
csv=docs/experiments/improve-probes.csv
old=$(mktemp)
[ -f "$csv" ] && cp "$csv" "$old"
echo "probe,scenario,set,episodes,success_rate,mean_steps,mean_bound,train_wall_s,shot_down,left_map,truncated" >"$csv"
keep() { # the old CSV's rows of probe $1 on scenario $2
  awk -F, -v p="$1" -v s="$2" 'NR>1 && $1==p && $2==s' "$old" >>"$csv"
}
row() { # name scenario policy wall
  $bin eval --policy "$3" --scenario "$2" --episodes 1000 --seed "$eval_seed" --json | python3 -c "
import json, sys
for s in json.load(sys.stdin)['sets']:
    if s['name'] in ('local', 'wide'):
        print(','.join(str(x) for x in ['$1', '$2', s['name'], s['episodes'], s['success_rate'],
              s.get('mean_steps_to_success') or '', s.get('mean_bound_steps') or '', '$4',
              s['shot_down'], s['left_map'], s['truncated']]))
" >>"$csv"
}
wall() { awk -F, 'NR==1{for(i=1;i<=NF;i++) if($i=="wall_time_s") c=i} END{print $c}' "$1/metrics.csv"; }
for cfg in scripts/learn/improve/probes/*.toml; do
  name=$(basename "$cfg" .toml)
  sc=$(sed -n 's/^scenario = "\(.*\)"/\1/p' "$cfg")
  if echo "$cfgs" | grep -qx "$cfg"; then
    row "$name" "$sc" "$out/$name/policy.json" "$(wall "$out/$name")"
  else
    keep "$name" "$sc"
  fi
done
for sc in fighter-jammer fighter-decoy; do
  if [ -f "runs/improve/$sc/seed1/policy.json" ]; then
    row recipe "$sc" "runs/improve/$sc/seed1/policy.json" "$(wall "runs/improve/$sc/seed1")"
  else
    keep recipe "$sc"
  fi
  row tactic "$sc" scripted ""
done
rm -f "$old"
cat "$csv"
