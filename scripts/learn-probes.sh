#!/usr/bin/env bash
# Issue 12's single-run probes behind the tables of docs/experiments.md ("What each
# step contributed", the mission-time probes, `init_speed`): each is the recipe
# (scripts/learn/<scenario>.toml) with a few settings changed, evaluated
# deterministically on the trainer's own evaluation seed (never the held-out or the
# fresh one). JOBS runs at a time (default 2); runs go to runs/learn-probes/.
# The fighter-decoy rows "mixed starts" and "wide starts, no search" ran on 2026-12-15
# before `stop_unwinnable` was fixed (it never fired then), so on this build their
# numbers differ; the first of them was also evaluated by mistake on the held-out seed.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
jobs="${JOBS:-2}"
train_seed=6822243279803777026 # eval::TRAINING_EVAL_SEED
. scripts/lib/runs.sh
out=runs/learn-probes
mkdir -p "$out/configs"
private_bin "$out"

# probe NAME SCENARIO STEPS SEEDS EPISODES SED-SCRIPT: the recipe through SED-SCRIPT.
list=$(mktemp)
evals=()
probe() {
  local cfg="$out/configs/$1.toml" s
  sed -e "$6" "scripts/learn/$2.toml" >"$cfg"
  for s in $4; do
    [ -f "$out/$1/seed$s/policy.json" ] && continue
    echo "$bin train --config $cfg --seed $s --total-steps $3 --out $out/$1/seed$s --eval-episodes 0 --quiet" >>"$list"
  done
  for s in $4; do evals+=("$1/seed$s:$5"); done
}
no_exit='/^# Search-guided/,$d'
probe fd-mixed-no-exit fighter-decoy 1000000 1 300 "$no_exit; s/^randomisation = .*/randomisation = \"mixed\"/"
probe fd-wide-no-exit fighter-decoy 2000000 1 300 "$no_exit"
probe fj-best-labels fighter-jammer 2000000 "1 2" 200 \
  's/^starts = .*/starts = 8/; s/^candidates = .*/candidates = 32/; s/^iterations = .*/iterations = 4/; s/^minibatches = .*/minibatches = 16\nbest = true\nslow_factor = 1.2/'
probe fj-step-cost fighter-jammer 1200000 1 500 's/^stop_unwinnable = true/&\nstep_cost = 0.005/'
probe fj-gamma-098 fighter-jammer 1200000 1 500 's/^ent_coef = 0.0/&\ngamma = 0.98/'
probe fj-init-speed fighter-jammer 1200000 1 500 's/^ent_coef = 0.0/&\ninit_speed = 1.0/'
probe fd-init-speed fighter-decoy 1200000 1 500 's/^ent_coef = 0.0/&\ninit_speed = 1.0/'
probe fd-init-speed-2m fighter-decoy 2000000 1 500 's/^ent_coef = 0.0/&\ninit_speed = 1.0/'
probe fj-ppo-init-speed fighter-jammer 1000000 "1 2 3" 500 "$no_exit; s/^ent_coef = 0.0/&\ninit_speed = 1.0/"
probe fj-ppo-init-speed-2m fighter-jammer 2000000 1 500 "$no_exit; s/^ent_coef = 0.0/&\ninit_speed = 1.0/"
echo "learn-probes: $(wc -l <"$list") runs, $jobs at a time"
run_list "$list" "$jobs" "$out/errors.log"
rm -f "$list"
for e in "${evals[@]}"; do
  run=${e%%:*} n=${e##*:}
  echo "== $run ($n + $n starts of the trainer's evaluation seed)"
  $bin eval --policy "$out/$run/policy.json" --episodes "$n" --seed "$train_seed" 2>&1 | tail -n 4
done | tee "$out/summary.txt"
