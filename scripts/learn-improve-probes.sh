#!/usr/bin/env bash
# Issue 25's probes (scripts/learn/improve/probes/*.toml; SEEDS, default "1"; seed 1 in
# runs/improve/probes/<probe>, seed k in <probe>-seed<k>), JOBS at a time (default 2),
# each evaluated on the trainer's own evaluation set (1000 + 1000 starts of
# TRAINING_EVAL_SEED, where recipes are chosen), beside the recipe's seeds 1-3
# (runs/improve/<scenario>/seed<k>, from scripts/learn-improve.sh) and the tactic.
# Writes docs/experiments/improve-probes.csv. A finished probe is kept; PROBES="a b"
# trains and evaluates only those probes, keeping the CSV's rows of the others (and
# the recipe's, when its run is not here).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
jobs="${JOBS:-2}"
seed_list="${SEEDS:-1}"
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
dir_of() { # probe seed
  if [ "$2" = 1 ]; then echo "$out/$1"; else echo "$out/$1-seed$2"; fi
}
for cfg in $cfgs; do
  name=$(basename "$cfg" .toml)
  for seed in $seed_list; do
    d=$(dir_of "$name" "$seed")
    [ -f "$d/policy.json" ] && continue
    echo "$bin train --config $cfg --seed $seed --out $d --eval-episodes 0 --quiet" >>"$list"
  done
done
run_list "$list" "$jobs" "$out/errors.log"
rm -f "$list"
csv=docs/experiments/improve-probes.csv
old=$(mktemp)
[ -f "$csv" ] && cp "$csv" "$old"
echo "probe,seed,scenario,set,episodes,success_rate,mean_steps,mean_bound,train_wall_s,shot_down,left_map,truncated" >"$csv"
keep() { # the old CSV's rows of probe $1, seed $2, on scenario $3
  awk -F, -v p="$1" -v k="$2" -v s="$3" 'NR>1 && $1==p && $2==k && $3==s' "$old" >>"$csv"
}
row() { # name seed scenario policy wall
  $bin eval --policy "$4" --scenario "$3" --episodes 1000 --seed "$eval_seed" --json | python3 -c "
import json, sys
for s in json.load(sys.stdin)['sets']:
    if s['name'] in ('local', 'wide'):
        print(','.join(str(x) for x in ['$1', '$2', '$3', s['name'], s['episodes'], s['success_rate'],
              s.get('mean_steps_to_success') or '', s.get('mean_bound_steps') or '', '$5',
              s['shot_down'], s['left_map'], s['truncated']]))
" >>"$csv"
}
wall() { awk -F, 'NR==1{for(i=1;i<=NF;i++) if($i=="wall_time_s") c=i} END{print $c}' "$1/metrics.csv"; }
for cfg in scripts/learn/improve/probes/*.toml; do
  name=$(basename "$cfg" .toml)
  sc=$(sed -n 's/^scenario = "\(.*\)"/\1/p' "$cfg")
  for seed in 1 2 3; do
    d=$(dir_of "$name" "$seed")
    if echo "$cfgs" | grep -qx "$cfg" && [ -f "$d/policy.json" ]; then
      row "$name" "$seed" "$sc" "$d/policy.json" "$(wall "$d")"
    else
      keep "$name" "$seed" "$sc"
    fi
  done
done
for sc in fighter-jammer fighter-decoy; do
  for seed in 1 2 3; do
    d=runs/improve/$sc/seed$seed
    if [ -f "$d/policy.json" ]; then
      row recipe "$seed" "$sc" "$d/policy.json" "$(wall "$d")"
    else
      keep recipe "$seed" "$sc"
    fi
  done
  row tactic "" "$sc" scripted ""
done
rm -f "$old"
cat "$csv"
