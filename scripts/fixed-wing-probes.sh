#!/usr/bin/env bash
# Issue 14: second-stage probes on the fixed-wing variants. Each starts from the
# first stage's network (runs/fixed-wing/<scenario>/seed1, from scripts/fixed-wing.sh)
# with `--init-from`, and is configured by scripts/fixed-wing/probes/<scenario>-<probe>.toml:
#   ppo128     widened to 128 + 128 (Net2Net), PPO + search-guided training on;
#   distill64  no RL update, search labels of failures plus the policy's wins (anchor);
#   distill256 the same, widened to 256 + 256;
#   rewind     distill64, searching first from the failed plan rewound 2/4/8/16 steps;
#   steps16m   not a second stage: the first stage from scratch, 16M steps instead of 8M
#              (its network, the best on the first stage's 200 + 200 set, is scored once
#              on the 500 + 500 set; the row's round is the one it was kept after).
# PROBES (default: all five) and ROUNDS (stop each after this many rounds; default: run
# to the end) choose what runs, JOBS at a time (default 2); a probe that has a run
# directory is kept (rerun it by deleting that). Writes, per probe and scenario that
# ran, the in-training evaluations (500 + 500 starts of the trainer's own seed, every 20
# rounds; the first stage's network scored on the same set as round 0) to
# docs/experiments/fixed-wing-probes.csv. Nothing here touches the held-out sets.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
jobs="${JOBS:-2}"
probes="${PROBES:-ppo128 distill64 distill256 rewind steps16m}"
. scripts/lib/runs.sh
out=runs/fixed-wing-probes
private_bin "$out"
stop=""
[ -n "${ROUNDS:-}" ] && stop="--stop-after-rounds $ROUNDS"
list=$(mktemp)
csv=docs/experiments/fixed-wing-probes.csv
tmp=$(mktemp)
trap 'rm -f "$list" "$tmp"' EXIT
for p in $probes; do
  for sc in fighter-jammer-fixed-wing fighter-decoy-fixed-wing; do
    [ -f "$out/$p/$sc/metrics.csv" ] && continue
    src=runs/fixed-wing/$sc/seed1
    init="--init-from $src"
    if [ "$p" = steps16m ]; then
      init=""
    elif [ ! -f "$src/policy.json" ]; then
      echo "no first stage at $src: run scripts/fixed-wing.sh" >&2
      exit 1
    fi
    echo "$bin train --config scripts/fixed-wing/probes/$sc-$p.toml $init --seed 1 --out $out/$p/$sc --eval-episodes 0 --quiet $stop" >>"$list"
  done
done
run_list "$list" "$jobs" $out/errors.log
# Written to a temporary file first: a failing step leaves the committed CSV as it was.
echo "probe,scenario,round,eval_success_local,eval_success_wide" >"$tmp"
for sc in fighter-jammer-fixed-wing fighter-decoy-fixed-wing; do
  # Round 0: the first stage's network on the same 500 + 500 starts.
  $bin eval --policy runs/fixed-wing/$sc/seed1/policy.json --scenario $sc --episodes 500 \
    --seed 6822243279803777026 --json | python3 -c "
import json, sys
r = {s['name']: s['success_rate'] for s in json.load(sys.stdin)['sets']}
print(f\"first-stage,$sc,0,{r['local']},{r['wide']}\")" >>"$tmp"
done
for p in ppo128 distill64 distill256 rewind; do
  for sc in fighter-jammer-fixed-wing fighter-decoy-fixed-wing; do
    [ -f "$out/$p/$sc/metrics.csv" ] || continue
    python3 - "$out/$p/$sc/metrics.csv" "$p" "$sc" >>"$tmp" <<'PY'
import csv, sys
for r in csv.DictReader(open(sys.argv[1])):
    if r["charts/eval_success_wide"]:
        print(",".join([sys.argv[2], sys.argv[3], r["round"],
                        r["charts/eval_success_local"], r["charts/eval_success_wide"]]))
PY
  done
done
for sc in fighter-jammer-fixed-wing fighter-decoy-fixed-wing; do
  run=$out/steps16m/$sc
  [ -f "$run/policy.json" ] || continue
  $bin eval --policy "$run/policy.json" --scenario $sc --episodes 500 \
    --seed 6822243279803777026 --json | python3 -c "
import json, sys
r = {s['name']: s['success_rate'] for s in json.load(sys.stdin)['sets']}
kept = json.load(open('$run/checkpoint.json'))['best']['round']
print(f\"steps16m,$sc,{kept},{r['local']},{r['wide']}\")" >>"$tmp"
done
mv "$tmp" "$csv"
python3 - "$csv" <<'PY'
import csv, sys, collections
rows = list(csv.DictReader(open(sys.argv[1])))
g = collections.defaultdict(list)
for r in rows:
    g[(r["probe"], r["scenario"])].append(r)
print(f"{'probe':12} {'scenario':28} {'rounds':>6} {'evals':>5} {'mean local':>10} {'mean wide':>9} {'best wide':>9}")
for (p, sc), rs in g.items():
    loc = [float(r["eval_success_local"]) for r in rs]
    wid = [float(r["eval_success_wide"]) for r in rs]
    print(f"{p:12} {sc:28} {rs[-1]['round']:>6} {len(rs):>5} {sum(loc)/len(loc):>10.3f} {sum(wid)/len(wid):>9.3f} {max(wid):>9.3f}")
PY
