#!/usr/bin/env bash
# Issue 25: the no-tactic recipe (scripts/learn/improve/<scenario>.toml: PPO with policy
# improvement at its own states and replayed failures), 3 seeds per scenario, JOBS runs
# at a time (default 2). Each run keeps the network that scored best on the trainer's
# own evaluation set; the finals are then evaluated once, deterministically and without
# search, on 1000 + 1000 starts of FINAL_SEED, a seed nothing was chosen on, and with
# the service's `auto` search. Writes docs/experiments/improve-final.csv.
# SCENARIOS picks the scenarios (default all four); a finished run is kept (delete its
# directory to rerun it).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
jobs="${JOBS:-2}"
seed_list="${SEEDS:-1 2 3}"
scenarios="${SCENARIOS:-fighter-jammer fighter-decoy fighter-jammer-fixed-wing fighter-decoy-fixed-wing}"
# Fresh for issue 25: never used to choose anything.
final_seed="${FINAL_SEED:-2512202625}"
. scripts/lib/runs.sh
out=runs/improve
mkdir -p docs/experiments
# BIN=path evaluates with a binary already built (e.g. while runs still train with it).
if [ -n "${BIN:-}" ]; then bin=$BIN; else private_bin "$out"; fi
list=$(mktemp)
for sc in $scenarios; do
  for seed in $seed_list; do
    [ -f "$out/$sc/seed$seed/policy.json" ] && continue
    echo "$bin train --config scripts/learn/improve/$sc.toml --seed $seed --out $out/$sc/seed$seed --eval-episodes 0 --quiet" >>"$list"
  done
done
run_list "$list" "$jobs" "$out/errors.log"
rm -f "$list"
csv=${CSV:-docs/experiments/improve-final.csv}
echo "scenario,policy,seed,search,set,episodes,success_rate,mean_steps,mean_bound,train_wall_s,shot_down,left_map,truncated,failed_by_uav,hold_starts,hold_solved" >"$csv"
for sc in $scenarios; do
  for seed in $seed_list scripted; do
    if [ "$seed" = scripted ]; then
      policy=scripted; wall=
    else
      policy=$out/$sc/seed$seed/policy.json
      wall=$(awk -F, 'NR==1{for(i=1;i<=NF;i++) if($i=="wall_time_s") c=i} END{print $c}' "$out/$sc/seed$seed/metrics.csv")
    fi
    for search in none auto; do
      [ "$seed" = scripted ] && [ "$search" = auto ] && continue
      $bin eval --policy "$policy" --scenario "$sc" --episodes 1000 --seed "$final_seed" --search "$search" --json \
        | python3 -c "
import json, sys
r = json.load(sys.stdin)
for s in r['sets']:
    print(','.join(str(x) for x in ['$sc', '$policy', '$seed', '$search', s['name'], s['episodes'],
          s['success_rate'], s.get('mean_steps_to_success') or '', s.get('mean_bound_steps') or '', '$wall',
          s['shot_down'], s['left_map'], s['truncated'], ';'.join(str(n) for n in s.get('failed_by_uav', [])),
          s.get('hold_starts', 0), s.get('hold_solved', 0)]))
" >>"$csv"
    done
  done
done
cat "$csv"
