#!/usr/bin/env python3
"""The decision of run.sh, by the rule written down before its runs
(EXPERIMENTS.md section 5, "Avoiding Obstacle: the best of four searches,
chosen by collisions").

    decide.py OUT CONTROL.csv VARIANT.csv

OUT holds run.sh's survival runs (runs/ARM-aoS-flF-arenaA.jsonl); the two
CSVs are the kept study rows of seeds 327-342 (ao-by-side, the control,
and ao-runs4-bar).

1. The tuning arenas: more seeds at the bar than the control; room
   collisions lower by a one-sided exact Wilcoxon signed-rank test over
   the 16 pairs (docs/tuning/confirm-121-140/decide.py's), p < 0.05; each
   kind's median speed over 0.5 and at most 0.05 below the control's.
2. Survival: the variant's count of the 6,400 Maes runs reaching 4690
   steps at most 3 points below the control's.
(3., the main job's time, is checked by hand.)
Reported, deciding nothing: the random policy, survival by arena, the
champions' validation figures.
"""
import glob
import importlib.util
import json
import os
import statistics
import sys

ARMS = ("ao-by-side", "ao-runs4-bar")
SEEDS = range(327, 343)
HERE = os.path.dirname(os.path.abspath(__file__))
TUNING = os.path.dirname(HERE)


def load(name, path):
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


confirm = load("confirm", os.path.join(TUNING, "confirm-121-140", "decide.py"))
# The survival counts of an arm's runs and the study rows, read as the test
# of the inputs by side read them.
by_side = load("by_side", os.path.join(TUNING, "ao-by-side-311-326", "decide.py"))
survival, study = by_side.survival, by_side.study


def validation(arm, seed):
    """The champion's validation figure, as its artifact records it."""
    (path,) = glob.glob(os.path.join(TUNING, arm, f"seed-{seed}", "artifacts", "avoid_obstacle-*.json"))
    return json.load(open(path))["stages"][-1].get("validation")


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
    print("| seed | control: room / corridor / maze coll. @ room speed | variant: the same | at the bar (c / v) | survival (c / v) | validation (c / v) |")
    print("|---|---|---|---|---|---|")
    cell = lambda r: (
        " / ".join(f"{100 * float(r[k + '_collisions']):.1f}" for k in ("room", "corridor", "maze"))
        + f" % @ {float(r['room_speed']):.2f}"
    )
    for s in SEEDS:
        rc, rv = rows[ARMS[0]][s], rows[ARMS[1]][s]
        sc, sv = (maes[a][0][s][0] / maes[a][0][s][1] for a in ARMS)
        vc, vv = validation(ARMS[0], s), validation(ARMS[1], s)
        print(
            f"| {s} | {cell(rc)} | {cell(rv)} | {rc['avoid_ok']} / {rv['avoid_ok']} | "
            f"{100 * sc:.1f} / {100 * sv:.1f} % | {vc:.3f} / {vv:.3f} |"
        )
    print()
    for a in ARMS:
        r, n = total(maes[a][0])
        rr, rn = total(rand[a][0])
        arenas = ", ".join(f"{k}: {100 * v[0] / v[1]:.0f} %" for k, v in sorted(maes[a][1].items()))
        print(f"{a}: Maes {r}/{n} ({100 * r / n:.1f} %); random {rr}/{rn} ({100 * rr / rn:.1f} %); by arena {arenas}")
    at_bar = {a: sum(rows[a][s]["avoid_ok"] == "true" for s in SEEDS) for a in ARMS}
    diffs = [float(rows[ARMS[0]][s]["room_collisions"]) - float(rows[ARMS[1]][s]["room_collisions"]) for s in SEEDS]
    w_plus, w_minus, p = confirm.signed_rank(diffs)
    med = lambda a, k: statistics.median(float(rows[a][s][k]) for s in SEEDS)
    coll = {a: med(a, "room_collisions") for a in ARMS}
    speeds = {a: [med(a, f"{k}_speed") for k in ("room", "corridor", "maze")] for a in ARMS}
    ok1 = (
        at_bar[ARMS[1]] > at_bar[ARMS[0]]
        and p < 0.05
        and all(v > 0.5 and v >= c - 0.05 for c, v in zip(speeds[ARMS[0]], speeds[ARMS[1]]))
    )
    print(
        f"\n1. tuning arenas: at the bar {at_bar[ARMS[0]]} / {at_bar[ARMS[1]]} of 16; room collisions fewer: "
        f"W+ = {w_plus}, W- = {w_minus}, one-sided exact p = {p:.3g}; median room collisions "
        f"{100 * coll[ARMS[0]]:.2f} % / {100 * coll[ARMS[1]]:.2f} %; median speeds room, corridor, maze "
        f"{[round(x, 3) for x in speeds[ARMS[0]]]} / {[round(x, 3) for x in speeds[ARMS[1]]]} -> {'met' if ok1 else 'not met'}"
    )
    (rc, n), (rv, _) = total(maes[ARMS[0]][0]), total(maes[ARMS[1]][0])
    ok2 = rv >= rc - 0.03 * n
    print(f"2. survival: {rc} / {rv} of {n} ({100 * rc / n:.1f} % / {100 * rv / n:.1f} %) -> {'met' if ok2 else 'not met'}")
    print("Decision: " + ("the best of four searches goes into paper.toml (if 3. holds)." if ok1 and ok2 else "paper.toml keeps its Avoiding Obstacle."))


if __name__ == "__main__":
    main()
