#!/usr/bin/env bash
# Issue 25: what the final selection on a larger draw buys (select_episodes). The probe
# scripts/learn/improve/probes/fighter-jammer-select.toml trains exactly as the recipe
# (the selection only changes which network is exported), so its seed 3 repeats the run
# behind the shipped models/fighter-jammer.onnx (seed 3, best of the in-training
# evaluations on 200 + 200 starts) and then picks among its 5 best on 1000 + 1000 starts
# of the trainer's set. Both exports are scored on a third seed, VALIDATION_SEED, which
# is neither the trainer's set nor the fresh seed of the final figures.
# Writes docs/experiments/improve-select.csv.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
validation_seed="${VALIDATION_SEED:-2512220333}"
. scripts/lib/runs.sh
out=runs/improve/probes
if [ -n "${BIN:-}" ]; then bin=$BIN; else private_bin "$out"; fi
run=$out/fighter-jammer-select-seed3
[ -f "$run/policy.json" ] || $bin train --config scripts/learn/improve/probes/fighter-jammer-select.toml \
  --seed 3 --out "$run" --eval-episodes 0 --quiet
csv=docs/experiments/improve-select.csv
echo "probe,seed,scenario,set,episodes,success_rate,mean_steps,mean_bound,shot_down,left_map,truncated,eval_seed,note" >"$csv"
row() { # probe policy note
  $bin eval --policy "$2" --scenario fighter-jammer --episodes 1000 --seed "$validation_seed" --json | python3 -c "
import json, sys
for s in json.load(sys.stdin)['sets']:
    if s['name'] in ('local', 'wide'):
        print(','.join(str(x) for x in ['$1', 3, 'fighter-jammer', s['name'], s['episodes'], s['success_rate'],
              s.get('mean_steps_to_success') or '', s.get('mean_bound_steps') or '', s['shot_down'],
              s['left_map'], s['truncated'], '$validation_seed', '$3']))
" >>"$csv"
}
row recipe models/fighter-jammer.onnx "recipe (shipped; round 1250; best on 200+200)"
round=$(python3 -c "import json; print(json.load(open('$run/checkpoint.json'))['best']['round'])")
row fighter-jammer-select "$run/policy.json" "fighter-jammer-select (round $round; best of 5 on 1000+1000)"
cat "$csv"
