#!/usr/bin/env python3
"""Summarises finished training runs for docs/experiments.md.

Usage: summarise-runs.py OUT.csv LABEL=DIR[,DIR...] ...  (one DIR per seed)

For every label: seeds, steps, and mean ± std over seeds of the final held-out success
on `local` and `wide` (the last periodic evaluation, 100 episodes each), the mean
episodic return and training success rate over the last 10 updates, and the wall time.
Writes a CSV and prints a Markdown table. Standard library only.
"""
import csv
import statistics
import sys


def last(rows, key):
    vals = [float(r[key]) for r in rows if r.get(key) not in (None, "", "nan")]
    return vals[-1] if vals else float("nan")


def tail_mean(rows, key, n=10):
    vals = [float(r[key]) for r in rows if r.get(key) not in (None, "", "nan")]
    vals = vals[-n:]
    return sum(vals) / len(vals) if vals else float("nan")


def ms(xs):
    xs = [x for x in xs if x == x]
    if not xs:
        return float("nan"), float("nan")
    return statistics.mean(xs), (statistics.stdev(xs) if len(xs) > 1 else 0.0)


def main():
    out = sys.argv[1]
    table = []
    for arg in sys.argv[2:]:
        label, dirs = arg.split("=", 1)
        per = []
        for d in dirs.split(","):
            with open(f"{d}/metrics.csv") as f:
                rows = list(csv.DictReader(f))
            per.append({
                "steps": last(rows, "global_step"),
                "local": last(rows, "charts/eval_success_local"),
                "wide": last(rows, "charts/eval_success_wide"),
                "ret": tail_mean(rows, "charts/episodic_return"),
                "succ": tail_mean(rows, "charts/success_rate"),
                "wall": last(rows, "wall_time_s"),
            })
        row = {"label": label, "seeds": len(per), "steps": int(min(p["steps"] for p in per))}
        for k in ("local", "wide", "ret", "succ", "wall"):
            m, s = ms([p[k] for p in per])
            row[f"{k}_mean"], row[f"{k}_std"] = round(m, 4), round(s, 4)
        table.append(row)
    with open(out, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(table[0].keys()))
        w.writeheader()
        w.writerows(table)
    print("| run | seeds | steps | eval local | eval wide | return (last 10) | train success (last 10) | wall s |")
    print("|---|---|---|---|---|---|---|---|")
    for r in table:
        print(f"| {r['label']} | {r['seeds']} | {r['steps']:,} | {100*r['local_mean']:.0f} ± {100*r['local_std']:.0f} % "
              f"| {100*r['wide_mean']:.0f} ± {100*r['wide_std']:.0f} % | {r['ret_mean']:.2f} ± {r['ret_std']:.2f} "
              f"| {100*r['succ_mean']:.0f} ± {100*r['succ_std']:.0f} % | {r['wall_mean']:.0f} |")


if __name__ == "__main__":
    main()
