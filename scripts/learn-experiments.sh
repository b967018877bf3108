#!/usr/bin/env bash
# Issue 12: the recipe that learns both missions without the scripted tactic
# (scripts/learn/<scenario>.toml), 3 seeds per scenario, JOBS runs at a time (default 2).
# Each run keeps the network that scored best on the trainer's own evaluation set; the
# finals are then evaluated once, deterministically and without search, on 1000 + 1000
# starts of FINAL_SEED, a seed no recipe or checkpoint was chosen on. Writes
# docs/experiments/learn-final.csv and the learning curves docs/experiments/learn-*.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
jobs="${JOBS:-2}"
seed_list="${SEEDS:-1 2 3}"
# Fresh for issue 12: never used to choose anything.
final_seed="${FINAL_SEED:-6822243278730035203}"
. scripts/lib/runs.sh
out=runs/learn
mkdir -p docs/experiments
private_bin "$out"
list=$(mktemp)
for sc in fighter-jammer fighter-decoy; do
  for seed in $seed_list; do
    # A finished run is kept (rerun it by deleting its directory).
    [ -f "$out/$sc/seed$seed/policy.json" ] && continue
    echo "$bin train --config scripts/learn/$sc.toml --seed $seed --out $out/$sc/seed$seed --eval-episodes 0 --quiet" >>"$list"
  done
done
run_list "$list" "$jobs" runs/learn/errors.log
rm -f "$list"
csv=docs/experiments/learn-final.csv
echo "scenario,policy,seed,set,episodes,success_rate,mean_steps,mean_bound,train_wall_s,shot_down,left_map,truncated,failed_by_uav,hold_starts,hold_solved" >"$csv"
for sc in fighter-jammer fighter-decoy; do
  for seed in $seed_list scripted; do
    if [ "$seed" = scripted ]; then
      policy=scripted; wall=
    else
      policy=$out/$sc/seed$seed/policy.json
      wall=$(awk -F, 'NR==1{for(i=1;i<=NF;i++) if($i=="wall_time_s") c=i} END{print $c}' "$out/$sc/seed$seed/metrics.csv")
    fi
    $bin eval --policy "$policy" --scenario "$sc" --episodes 1000 --seed "$final_seed" --json \
      | python3 -c "
import json, sys
r = json.load(sys.stdin)
for s in r['sets']:
    print(','.join(str(x) for x in ['$sc', '$policy', '$seed', s['name'], s['episodes'],
          s['success_rate'], s.get('mean_steps_to_success') or '', s.get('mean_bound_steps') or '', '$wall',
          s['shot_down'], s['left_map'], s['truncated'], ';'.join(str(n) for n in s.get('failed_by_uav', [])),
          s.get('hold_starts', 0), s.get('hold_solved', 0)]))
" >>"$csv"
  done
done
cat "$csv"
for sc in fighter-jammer fighter-decoy; do
  for metric in charts/eval_success_local charts/eval_success_wide; do
    name=$(basename "$metric")
    $bin plot --metric "$metric" --title "$sc, PPO + search-guided, no tactic: $name (3 seeds)" \
      --out "docs/experiments/learn-$sc-$name" --curve "recipe=$(seeds "$out/$sc")"
  done
done
