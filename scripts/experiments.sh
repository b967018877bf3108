#!/usr/bin/env bash
# Reruns every experiment behind docs/experiments.md and redraws its figures:
#   1. PPO vs A2C vs TRPO, both scenarios, 3 seeds, 1M steps (paper Figs. 8, 10);
#   2. the ablation of Fig. 14 on fighter-jammer: all tricks vs each one removed,
#      3 seeds, 500k steps;
#   3. `paper` vs `shaped` reward on fighter-jammer, 3 seeds, 500k steps.
# All from scratch (no behaviour-cloning warm start), JOBS runs at a time (default 2).
# Runs go to runs/exp/ (git-ignored); curves (CSV + SVG) to docs/experiments/.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
jobs="${JOBS:-2}"
steps_alg="${STEPS_ALG:-1000000}"
steps_abl="${STEPS_ABL:-500000}"
. scripts/lib/runs.sh
exp=runs/exp
mkdir -p "$exp/configs" docs/experiments
private_bin "$exp"

list=$(mktemp)
for sc in fighter-jammer fighter-decoy; do
  for alg in ppo a2c trpo; do
    for seed in 1 2 3; do
      echo "$bin train --algorithm $alg --scenario $sc --seed $seed --total-steps $steps_alg --out $exp/alg/$sc/$alg/seed$seed --eval-episodes 0 --quiet" >>"$list"
    done
  done
done
tricks="shared_trunk entropy domain_randomisation obs_norm adv_norm value_norm orthogonal_init lr_decay clip_decay"
for variant in all $tricks paper_reward; do
  cfg="$exp/configs/$variant.toml"
  {
    echo 'scenario = "fighter-jammer"'
    [ "$variant" = paper_reward ] && echo 'reward = "paper"'
    if [ "$variant" != all ] && [ "$variant" != paper_reward ]; then
      printf '[tricks]\n%s = false\n' "$variant"
    fi
  } >"$cfg"
  for seed in 1 2 3; do
    echo "$bin train --config $cfg --seed $seed --total-steps $steps_abl --out $exp/abl/$variant/seed$seed --eval-episodes 0 --quiet" >>"$list"
  done
done
echo "experiments: $(wc -l <"$list") runs, $jobs at a time"
run_list "$list" "$jobs" runs/exp/errors.log
rm -f "$list"

for sc in fighter-jammer fighter-decoy; do
  for metric in charts/episodic_return charts/eval_success_local charts/eval_success_wide; do
    name=$(basename "$metric")
    $bin plot --metric "$metric" --title "$sc: $name (mean ± std, 3 seeds)" --out "docs/experiments/alg-$sc-$name" \
      --curve "PPO=$(seeds $exp/alg/$sc/ppo)" --curve "A2C=$(seeds $exp/alg/$sc/a2c)" --curve "TRPO=$(seeds $exp/alg/$sc/trpo)"
  done
done
for metric in charts/episodic_return charts/eval_success_wide; do
  name=$(basename "$metric")
  args=(--curve "all tricks=$(seeds $exp/abl/all)")
  for t in $tricks; do args+=(--curve "no $t=$(seeds $exp/abl/$t)"); done
  $bin plot --metric "$metric" --title "fighter-jammer ablation: $name" --out "docs/experiments/ablation-$name" "${args[@]}"
done
for metric in charts/eval_success_local charts/eval_success_wide; do
  name=$(basename "$metric")
  $bin plot --metric "$metric" --title "fighter-jammer: paper vs shaped reward, $name" --out "docs/experiments/reward-$name" \
    --curve "shaped=$(seeds $exp/abl/all)" --curve "paper (eq. 13)=$(seeds $exp/abl/paper_reward)"
done
# Final numbers behind the tables of docs/experiments.md.
{
  for sc in fighter-jammer fighter-decoy; do
    echo "### $sc: algorithms"
    python3 scripts/summarise-runs.py "docs/experiments/summary-alg-$sc.csv" \
      "PPO=$(seeds $exp/alg/$sc/ppo)" "A2C=$(seeds $exp/alg/$sc/a2c)" "TRPO=$(seeds $exp/alg/$sc/trpo)"
  done
  echo "### fighter-jammer: ablation and reward"
  args=("all tricks=$(seeds $exp/abl/all)")
  for t in $tricks; do args+=("no $t=$(seeds $exp/abl/$t)"); done
  args+=("paper reward=$(seeds $exp/abl/paper_reward)")
  python3 scripts/summarise-runs.py docs/experiments/summary-ablation.csv "${args[@]}"
} | tee docs/experiments/summary.md
echo "experiments: done"
