#!/usr/bin/env bash
# Issue 12's reruns of the paper's experiments with the settings that learn without the
# scripted tactic (scripts/learn/<scenario>.toml, search-guided training off unless a
# row says so), 3 seeds, STEPS steps (default 1M), JOBS runs at a time (default 2):
#   1. PPO vs A2C vs TRPO on both scenarios (paper Figs. 8, 10);
#   2. on fighter-decoy, the recipe with each of its switches undone in turn (Fig. 14
#      extended), search-guided training added, and the `paper` reward (eq. 22), on the
#      seeds ABL_SEEDS (default 1 2 3).
# Numbers are the trainer's last in-training evaluation (200 + 200 starts of its own
# evaluation seed); runs go to runs/learn-abl/, curves and tables to docs/experiments/.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
jobs="${JOBS:-2}"
steps="${STEPS:-1000000}"
. scripts/lib/runs.sh
out=runs/learn-abl
mkdir -p "$out/configs" docs/experiments
if [ -n "${DRY:-}" ]; then bin=./$out/sead-planner; else private_bin "$out"; fi

# The recipe without its [exit] section, plus overrides ($3: top-level lines, $4: lines
# of extra sections).
variant() {
  local sc=$1 name=$2 top=$3 extra=$4
  local cfg="$out/configs/$sc-$name.toml"
  {
    printf '%s\n' "$top"
    sed '/^\[exit\]/,$d' "scripts/learn/$sc.toml" | grep -v '^total_steps' \
      | awk -v top="$top" 'BEGIN{n=split(top, t, "\n"); for(i=1;i<=n;i++){split(t[i], kv, " = "); if(kv[1]!="") skip[kv[1]]=1}}
             /^\[/{sec=1} { split($0, kv, " = "); if(!sec && (kv[1] in skip)) next; print }'
    printf '%s\n' "$extra"
  } >"$cfg"
  echo "$cfg"
}
# A section's key replaced inside the generated file: set FILE SECTION KEY VALUE.
set_key() {
  python3 - "$@" <<'PY'
import sys
path, section, key, value = sys.argv[1:]
lines = open(path).read().split("\n")
out, sec, done = [], "", False
for l in lines:
    if l.startswith("["):
        if sec == section and not done:
            out.append(f"{key} = {value}"); done = True
        sec = l.strip("[]")
    if sec == section and l.split(" = ")[0] == key:
        if not done:
            out.append(f"{key} = {value}"); done = True
        continue
    out.append(l)
if not done:
    if sec != section:
        out.append(f"[{section}]")
    out.append(f"{key} = {value}")
open(path, "w").write("\n".join(out))
PY
}

list=$(mktemp)
add() { for seed in ${3:-1 2 3}; do
  [ -f "$out/$2/seed$seed/policy.json" ] && continue
  echo "$bin train --config $1 --seed $seed --total-steps $steps --out $out/$2/seed$seed --eval-episodes 0 --quiet" >>"$list"
done; }

for sc in fighter-jammer fighter-decoy; do
  add "$(variant "$sc" ppo "" "")" "alg/$sc/ppo"
  cfg=$(variant "$sc" a2c $'algorithm = "a2c"\nnum_steps = 16\nepochs = 1\nlr = 0.0007\neval_every = 80' "")
  add "$cfg" "alg/$sc/a2c"
  cfg=$(variant "$sc" trpo $'algorithm = "trpo"\nepochs = 1' "")
  set_key "$cfg" tricks shared_trunk false
  add "$cfg" "alg/$sc/trpo"
done
sc=fighter-decoy
add "$(variant $sc recipe "" "$(sed -n '/^\[exit\]/,$p' scripts/learn/$sc.toml)")" "abl/with_exit" "${ABL_SEEDS:-1 2 3}"
add "$(variant $sc absolute_markov $'observation = "markov"\naction_frame = "absolute"' "")" "abl/absolute_markov" "${ABL_SEEDS:-1 2 3}"
add "$(variant $sc paper_exploration $'init_log_std = -0.5\nlog_std_max = 0.5\nent_coef = 0.01' "")" "abl/paper_exploration" "${ABL_SEEDS:-1 2 3}"
set_key "$out/configs/$sc-paper_exploration.toml" tricks entropy true
cfg=$(variant $sc no_rules "" "")
set_key "$cfg" rules exact_failure false
set_key "$cfg" rules stop_unwinnable false
add "$cfg" "abl/no_rules" "${ABL_SEEDS:-1 2 3}"
add "$(variant $sc no_floors $'lr_floor = 0.0\nclip_floor = 0.0' "")" "abl/no_floors" "${ABL_SEEDS:-1 2 3}"
add "$(variant $sc mixed_starts $'randomisation = "mixed"' "")" "abl/mixed_starts" "${ABL_SEEDS:-1 2 3}"
add "$(variant $sc paper_reward $'reward = "paper"' "")" "abl/paper_reward" "${ABL_SEEDS:-1 2 3}"
echo "learn-ablation: $(wc -l <"$list") runs, $jobs at a time"
if [ -n "${DRY:-}" ]; then cat "$list"; rm -f "$list"; exit 0; fi
run_list "$list" "$jobs" runs/learn-abl/errors.log
rm -f "$list"

dir_of() { if [ "$1" = base ]; then echo "$out/alg/fighter-decoy/ppo"; else echo "$out/abl/$1"; fi; }
for sc in fighter-jammer fighter-decoy; do
  for metric in charts/eval_success_local charts/eval_success_wide; do
    name=$(basename "$metric")
    $bin plot --metric "$metric" --title "$sc, no tactic, new settings: $name (mean ± std, 3 seeds)" \
      --out "docs/experiments/learn-alg-$sc-$name" \
      --curve "PPO=$(seeds $out/alg/$sc/ppo)" --curve "A2C=$(seeds $out/alg/$sc/a2c)" --curve "TRPO=$(seeds $out/alg/$sc/trpo)"
  done
done
# `base` is the fighter-decoy PPO run of the algorithm comparison.
labels=(base with_exit absolute_markov paper_exploration no_rules no_floors mixed_starts paper_reward)
for metric in charts/eval_success_local charts/eval_success_wide; do
  name=$(basename "$metric")
  args=()
  for l in "${labels[@]}"; do args+=(--curve "$l=$(seeds "$(dir_of "$l")")"); done
  $bin plot --metric "$metric" --title "fighter-decoy, switches undone one at a time: $name (seeds: ${ABL_SEEDS:-1 2 3})" \
    --out "docs/experiments/learn-ablation-$name" "${args[@]}"
done
{
  for sc in fighter-jammer fighter-decoy; do
    echo "### $sc: algorithms, new settings"
    python3 scripts/summarise-runs.py "docs/experiments/learn-summary-alg-$sc.csv" \
      "PPO=$(seeds $out/alg/$sc/ppo)" "A2C=$(seeds $out/alg/$sc/a2c)" "TRPO=$(seeds $out/alg/$sc/trpo)"
  done
  echo "### fighter-decoy: ablation of the new switches"
  args=()
  for l in "${labels[@]}"; do args+=("$l=$(seeds "$(dir_of "$l")")"); done
  python3 scripts/summarise-runs.py docs/experiments/learn-summary-ablation.csv "${args[@]}"
} | tee docs/experiments/learn-summary.md
echo "learn-ablation: done"
