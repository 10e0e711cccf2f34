#!/usr/bin/env python3
"""The decision of run.sh, by the rule written down before its runs
(EXPERIMENTS.md section 3, "Avoiding Obstacle's inputs by side").

    decide.py OUT CONTROL.csv VARIANT.csv

OUT holds run.sh's survival runs (runs/ARM-aoS-flF-arenaA.jsonl) and
traces (turns/ARM-aoS-fl291/trace.csv); the two CSVs are the kept study
rows of seeds 311-326 (ao-cautious, the control, and ao-by-side).

1. Survival: per seed, the share of its 400 Maes runs reaching 4690 steps;
   the variant must be higher by a one-sided exact Wilcoxon signed-rank
   test over the 16 pairs (docs/tuning/confirm-121-140/decide.py's), p <
   0.025, and in its count of the 6,400.
2. The tuning arenas: seeds at the bar at least the control's minus one;
   median room collisions at most 1 point above the control's; each
   kind's median speed at most 0.05 below.
(3., the main job's time, is checked by hand.)
Reported, deciding nothing: the random policy, survival by arena, and the
sides each champion turns to in its traced run.
"""
import csv
import glob
import importlib.util
import json
import os
import statistics
import sys

PAPER = 4690
ARMS = ("ao-cautious", "ao-by-side")
SEEDS = range(311, 327)
HERE = os.path.dirname(os.path.abspath(__file__))

spec = importlib.util.spec_from_file_location("confirm", os.path.join(HERE, "..", "confirm-121-140", "decide.py"))
confirm = importlib.util.module_from_spec(spec)
spec.loader.exec_module(confirm)


def survival(out, arm, policy):
    """{seed: (reached, runs)} and {arena: (reached, runs)} of one arm."""
    by_seed, by_arena = {}, {}
    for f in sorted(glob.glob(os.path.join(out, "runs", f"{arm}-ao*-fl*-arena*.jsonl"))):
        name = os.path.basename(f)[: -len(".jsonl")]
        seed = int(name[len(arm) + 3 :].split("-")[0])
        arena = name.rsplit("-arena", 1)[1]
        for line in open(f):
            row = json.loads(line)
            if row["setting"] != policy:
                continue
            ok = row["summary"]["steps_survived"] >= PAPER
            for d, k in ((by_seed, seed), (by_arena, arena)):
                r, n = d.get(k, (0, 0))
                d[k] = (r + ok, n + 1)
    return by_seed, by_arena


def study(path):
    with open(path, newline="") as f:
        return {int(r["seed"]): r for r in csv.DictReader(f) if r.get("seed", "").strip().isdigit()}


def turns(out, arm, seed):
    """(turns one way, turns the other) of Avoiding Obstacle in the traced run."""
    path = os.path.join(out, "turns", f"{arm}-ao{seed}-fl291", "trace.csv")
    if not os.path.exists(path):
        return None
    rows = list(csv.DictReader(open(path)))
    left = right = 0
    start = None
    for r in rows:
        if r["selected"] == "avoiding_obstacle":
            start = start if start is not None else float(r["heading_deg"])
        elif start is not None:
            d = (float(r["heading_deg"]) - start + 180) % 360 - 180
            left += d > 0
            right += d < 0
            start = None
    return left, right


def main():
    out, c_csv, v_csv = sys.argv[1:4]
    maes = {a: survival(out, a, "maes") for a in ARMS}
    rand = {a: survival(out, a, "random") for a in ARMS}
    total = lambda d: (sum(r for r, _ in d.values()), sum(n for _, n in d.values()))
    for a in ARMS:
        r, n = total(maes[a][0])
        if n != 6400 or set(maes[a][0]) != set(SEEDS):
            print(f"not complete: {a} has {n} of 6400 runs")
            return
    rows = {a: study(p) for a, p in zip(ARMS, (c_csv, v_csv))}
    print("| seed | control: survival | variant: survival | control: room coll. @ speed | variant: room coll. @ speed | at the bar (c / v) | turns one way / other (c; v) |")
    print("|---|---|---|---|---|---|---|")
    diffs = []
    for s in SEEDS:
        sc, sv = (maes[a][0][s][0] / maes[a][0][s][1] for a in ARMS)
        diffs.append(sv - sc)
        rc, rv = rows[ARMS[0]][s], rows[ARMS[1]][s]
        cell = lambda r: f"{100 * float(r['room_collisions']):.1f} % @ {float(r['room_speed']):.2f}"
        tc, tv = turns(out, ARMS[0], s), turns(out, ARMS[1], s)
        print(f"| {s} | {100 * sc:.1f} % | {100 * sv:.1f} % | {cell(rc)} | {cell(rv)} | {rc['avoid_ok']} / {rv['avoid_ok']} | {tc}; {tv} |")
    print()
    for a in ARMS:
        r, n = total(maes[a][0])
        rr, rn = total(rand[a][0])
        arenas = ", ".join(f"{k}: {100 * v[0] / v[1]:.0f} %" for k, v in sorted(maes[a][1].items()))
        print(f"{a}: Maes {r}/{n} ({100 * r / n:.1f} %); random {rr}/{rn} ({100 * rr / rn:.1f} %); by arena {arenas}")
    w_plus, w_minus, p = confirm.signed_rank(diffs)
    better = total(maes[ARMS[1]][0])[0] > total(maes[ARMS[0]][0])[0]
    ok1 = p < 0.025 and better
    print(f"\n1. survival: W+ = {w_plus}, W- = {w_minus}, one-sided exact p = {p:.3g}; count higher: {better} -> {'met' if ok1 else 'not met'}")
    at_bar = {a: sum(rows[a][s]["avoid_ok"] == "true" for s in SEEDS) for a in ARMS}
    med = lambda a, k: statistics.median(float(rows[a][s][k]) for s in SEEDS)
    coll = {a: med(a, "room_collisions") for a in ARMS}
    speeds = {a: [med(a, f"{k}_speed") for k in ("room", "corridor", "maze")] for a in ARMS}
    ok2 = (
        at_bar[ARMS[1]] >= at_bar[ARMS[0]] - 1
        and coll[ARMS[1]] <= coll[ARMS[0]] + 0.01
        and all(v >= c - 0.05 for c, v in zip(speeds[ARMS[0]], speeds[ARMS[1]]))
    )
    print(
        f"2. tuning arenas: at the bar {at_bar[ARMS[0]]} / {at_bar[ARMS[1]]} of 16; median room collisions "
        f"{100 * coll[ARMS[0]]:.2f} % / {100 * coll[ARMS[1]]:.2f} %; median speeds room, corridor, maze "
        f"{speeds[ARMS[0]]} / {speeds[ARMS[1]]} -> {'met' if ok2 else 'not met'}"
    )
    print("Decision: " + ("ir_by_side goes into paper.toml (if 3. holds)." if ok1 and ok2 else "paper.toml keeps inputs = \"ir\"."))


if __name__ == "__main__":
    main()
