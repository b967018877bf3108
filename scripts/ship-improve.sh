#!/usr/bin/env bash
# Issue 25: ships the no-tactic networks of scripts/learn-improve.sh as the defaults.
# For each scenario, every finished seed of runs/improve/<scenario>/seed<k> is evaluated
# deterministically on 1000 + 1000 starts of the trainer's own evaluation set
# (TRAINING_EVAL_SEED: where choices are made, never the fresh seed); the seed with the
# highest local + wide success (then the fewest mean steps) is exported to
# models/<scenario>.onnx with its config and card, and the card gets the fresh seed's
# figures of every seed from the experiment CSVs. Writes
# docs/experiments/improve-selection.csv. SCENARIOS picks the scenarios.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
scenarios="${SCENARIOS:-fighter-jammer fighter-decoy fighter-jammer-fixed-wing fighter-decoy-fixed-wing}"
trainer_seed=6822243279803777026
. scripts/lib/runs.sh
out=runs/improve
if [ -n "${BIN:-}" ]; then bin=$BIN; else private_bin "$out"; fi
sel=docs/experiments/improve-selection.csv
[ -f "$sel" ] || echo "scenario,seed,set,episodes,success_rate,mean_steps,chosen" >"$sel"
for sc in $scenarios; do
  rows=$(mktemp)
  for d in "$out/$sc"/seed[0-9]*; do
    [ -f "$d/policy.json" ] || continue
    seed=${d##*seed}
    $bin eval --policy "$d/policy.json" --scenario "$sc" --episodes 1000 --seed "$trainer_seed" --search none --json \
      | python3 -c "
import json, sys
r = json.load(sys.stdin)
for s in r['sets']:
    if s['name'] in ('local', 'wide'):
        print('$sc,$seed,%s,%d,%s,%s' % (s['name'], s['episodes'], s['success_rate'], s.get('mean_steps_to_success') or ''))
" >>"$rows"
  done
  chosen=$(python3 - "$rows" <<'EOF'
import collections, sys
score = collections.defaultdict(lambda: [0, 0.0])
for line in open(sys.argv[1]):
    sc, seed, _, episodes, rate, steps = line.strip().split(',')
    score[seed][0] += round(float(rate) * int(episodes))
    score[seed][1] += float(steps or 1e9)
if not score:
    sys.exit("no finished seed (a policy.json) to choose from")
# Most successes over both sets, then the fewest summed mean steps, then the lowest seed.
print(min(score, key=lambda k: (-score[k][0], score[k][1], int(k))))
EOF
)
  # Replace any earlier selection of this scenario.
  grep -v "^$sc," "$sel" >"$sel.tmp" || true
  awk -F, -v c="$chosen" 'BEGIN{OFS=","} {print $0, ($2==c ? "yes" : "no")}' "$rows" >>"$sel.tmp"
  # Rows in one order whatever the order of the calls.
  { head -n 1 "$sel.tmp"; tail -n +2 "$sel.tmp" | sort -t, -k1,1 -k2,2n -k3,3; } >"$sel"
  rm -f "$sel.tmp"
  rm -f "$rows"
  echo "$sc: seed $chosen"
  # A finished run resumed exports its kept network (and evaluates it on the held-out
  # seed for the card). A copy without its metrics.csv is resumed, so the run is left
  # as it is and older metrics columns do not stop the resume.
  copy=$(mktemp -d)
  cp "$out/$sc/seed$chosen/checkpoint.json" "$out/$sc/seed$chosen/config.toml" "$copy/"
  $bin train --out "$copy" --resume --export "models/$sc.onnx" --model-name "$sc" --quiet
  rm -rf "$copy"
  case "$sc" in
    *fixed-wing) csv=docs/experiments/improve-final-fixed-wing.csv ;;
    *) csv=docs/experiments/improve-final-point-mass.csv ;;
  esac
  python3 - "$sc" "$chosen" "$csv" "$sel" >>"models/$sc.md" <<'EOF'
import csv, sys
sc, chosen, final, sel = sys.argv[1:]
print()
print("## Issue 25: seeds, selection and the fresh seed")
print()
print("Recipe `scripts/learn/improve/%s.toml` (no `bc`, no tactic labels: PPO with policy" % sc)
print("improvement at its own states and replayed failures), three training seeds")
print("(`scripts/learn-improve.sh`). This model is seed %s, chosen by" % chosen)
print("`scripts/ship-improve.sh` on 1000 + 1000 starts of the trainer's evaluation set:")
print()
print("| seed | local | wide | mean steps local / wide |")
print("|---|---|---|---|")
by = {}
for r in csv.DictReader(open(sel)):
    if r["scenario"] == sc:
        by.setdefault(r["seed"], {})[r["set"]] = r
for seed in sorted(by, key=int):
    l, w = by[seed]["local"], by[seed]["wide"]
    mark = " (shipped)" if seed == chosen else ""
    steps = lambda r: "%.1f" % float(r["mean_steps"]) if r["mean_steps"] else "–"
    print("| %s%s | %.1f %% | %.1f %% | %s / %s |" % (seed, mark, 100 * float(l["success_rate"]),
          100 * float(w["success_rate"]), steps(l), steps(w)))
print()
print("On the fresh seed 2512202625 (nothing was chosen on it; 1000 + 1000 starts,")
print("deterministic, then with the service's `auto` search), beside the tactic and the")
print("lower bound (`sim::bound`), from `%s`:" % final)
print()
print("| seed | search | set | success | mean steps | bound | shot down | left map | truncated | train wall s |")
print("|---|---|---|---|---|---|---|---|---|---|")
for r in csv.DictReader(open(final)):
    if r["scenario"] != sc or r["set"] not in ("local", "wide"):
        continue
    steps = "%.1f" % float(r["mean_steps"]) if r["mean_steps"] else "–"
    wall = "%.0f" % float(r["train_wall_s"]) if r["train_wall_s"] else "–"
    who = "the tactic" if r["seed"] == "scripted" else r["seed"]
    print("| %s | %s | %s | %.1f %% | %s | %.1f | %s | %s | %s | %s |" % (who, r["search"], r["set"],
          100 * float(r["success_rate"]), steps, float(r["mean_bound"]), r["shot_down"], r["left_map"],
          r["truncated"], wall))
print()
print("Wall times are of runs sharing the 2-core machine with one to three others.")
EOF
done
cat "$sel"
