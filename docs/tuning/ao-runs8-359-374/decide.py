#!/usr/bin/env python3
"""The decision of run.sh, by the rule written down before its runs
(EXPERIMENTS.md section 5, "Eight searches for Avoiding Obstacle").

    decide.py OUT CONTROL.csv VARIANT.csv

OUT holds run.sh's measures on twenty tuning arenas of each kind
(wide-ARM/study.csv) and its survival runs (runs/ARM-aoS-flF-arenaA.jsonl);
the two CSVs are the kept study rows of seeds 359-374 (four arenas of each
kind; reported, deciding nothing).

1. On the twenty tuning rooms: more of the variant's seeds than the
   control's within 1 point of Braitenberg's room collisions (in the same
   table), or as many and lower median room collisions.
2. On the twenty arenas of each kind: no fewer seeds at the bar (under 5 %
   collisions at over 0.5 of full speed in rooms, corridors and mazes);
   each kind's median speed at most 0.05 below the control's and not
   below Braitenberg's.
3. Survival: the variant's count of the 6,400 Maes runs reaching 4690
   steps at most 3 points below the control's.
(4., the main job's time, is checked by hand.)
Reported, deciding nothing: the room collisions' one-sided exact
signed-rank test, the four-arena rows, the random policy, survival by
arena, the champions' validation figures.
"""
import importlib.util
import os
import statistics
import sys

ARMS = ("ao-runs4-bar", "ao-runs8-bar")
SEEDS = range(359, 375)
KINDS = ("room", "corridor", "maze")
HERE = os.path.dirname(os.path.abspath(__file__))
TUNING = os.path.dirname(HERE)


# The last Avoiding Obstacle test's decide.py, whose readers this one
# shares: the signed-rank test, the survival counts, the study rows and the
# champions' validation figures.
spec = importlib.util.spec_from_file_location("runs4", os.path.join(TUNING, "ao-runs4-bar-327-342", "decide.py"))
runs4 = importlib.util.module_from_spec(spec)
spec.loader.exec_module(runs4)
confirm, survival, study, validation = runs4.confirm, runs4.survival, runs4.study, runs4.validation


def braitenberg(path):
    import csv

    with open(path, newline="") as f:
        return next(r for r in csv.DictReader(f) if r["seed"] == "braitenberg")


def verdict(wide, base, kept, maes, rand):
    """The lines of the report and whether every condition but the 4th holds."""
    lines = []
    f = lambda r, k: float(r[k])
    near = {a: sum(f(wide[a][s], "room_collisions") <= f(base[a], "room_collisions") + 0.01 for s in SEEDS) for a in ARMS}
    med = lambda a, k: statistics.median(f(wide[a][s], k) for s in SEEDS)
    room = {a: med(a, "room_collisions") for a in ARMS}
    c, v = ARMS
    ok1 = near[v] > near[c] or (near[v] == near[c] and room[v] < room[c])
    lines.append(
        f"1. twenty tuning rooms: seeds within 1 point of Braitenberg's room collisions "
        f"({100 * f(base[c], 'room_collisions'):.1f} %) {near[c]} / {near[v]} of 16; median room collisions "
        f"{100 * room[c]:.2f} % / {100 * room[v]:.2f} % -> {'met' if ok1 else 'not met'}"
    )
    at_bar = {a: sum(wide[a][s]["avoid_ok"] == "true" for s in SEEDS) for a in ARMS}
    speeds = {a: [med(a, f"{k}_speed") for k in KINDS] for a in ARMS}
    floor = [f(base[c], f"{k}_speed") for k in KINDS]
    ok2 = at_bar[v] >= at_bar[c] and all(
        sv >= sc - 0.05 and sv >= b for sc, sv, b in zip(speeds[c], speeds[v], floor)
    )
    lines.append(
        f"2. twenty arenas of each kind: at the bar {at_bar[c]} / {at_bar[v]} of 16; median speeds room, corridor, "
        f"maze {[round(x, 3) for x in speeds[c]]} / {[round(x, 3) for x in speeds[v]]} (Braitenberg "
        f"{[round(x, 3) for x in floor]}) -> {'met' if ok2 else 'not met'}"
    )
    total = lambda d: (sum(r for r, _ in d.values()), sum(n for _, n in d.values()))
    (rc, n), (rv, _) = total(maes[c][0]), total(maes[v][0])
    ok3 = rv >= rc - 0.03 * n
    lines.append(
        f"3. survival: {rc} / {rv} of {n} ({100 * rc / n:.1f} % / {100 * rv / n:.1f} %) -> {'met' if ok3 else 'not met'}"
    )
    diffs = [f(wide[c][s], "room_collisions") - f(wide[v][s], "room_collisions") for s in SEEDS]
    w_plus, w_minus, p = confirm.signed_rank(diffs)
    lines.append(
        f"Reported: room collisions fewer on twenty rooms, W+ = {w_plus}, W- = {w_minus}, one-sided exact p = {p:.3g}; "
        f"at the bar on the four kept arenas {sum(kept[c][s]['avoid_ok'] == 'true' for s in SEEDS)} / "
        f"{sum(kept[v][s]['avoid_ok'] == 'true' for s in SEEDS)}"
    )
    for a in ARMS:
        r, n = total(maes[a][0])
        rr, rn = total(rand[a][0])
        arenas = ", ".join(f"{k}: {100 * x[0] / x[1]:.0f} %" for k, x in sorted(maes[a][1].items()))
        lines.append(f"{a}: Maes {r}/{n} ({100 * r / n:.1f} %); random {rr}/{rn} ({100 * rr / rn:.1f} %); by arena {arenas}")
    return lines, ok1 and ok2 and ok3


def main():
    out, c_csv, v_csv = sys.argv[1:4]
    maes = {a: survival(out, a, "maes") for a in ARMS}
    rand = {a: survival(out, a, "random") for a in ARMS}
    for a in ARMS:
        n = sum(n for _, n in maes[a][0].values())
        if n != 6400 or set(maes[a][0]) != set(SEEDS):
            print(f"not complete: {a} has {n} of 6400 runs")
            return
    wide = {a: study(os.path.join(out, f"wide-{a}", "study.csv")) for a in ARMS}
    base = {a: braitenberg(os.path.join(out, f"wide-{a}", "study.csv")) for a in ARMS}
    kept = {a: study(p) for a, p in zip(ARMS, (c_csv, v_csv))}
    print("| seed | control: room / corridor / maze coll. @ room speed (20 arenas) | variant: the same | at the bar (c / v) | survival (c / v) | validation (c / v) |")
    print("|---|---|---|---|---|---|")
    cell = lambda r: " / ".join(f"{100 * float(r[k + '_collisions']):.1f}" for k in KINDS) + f" % @ {float(r['room_speed']):.2f}"
    for s in SEEDS:
        rc, rv = wide[ARMS[0]][s], wide[ARMS[1]][s]
        sc, sv = (maes[a][0][s][0] / maes[a][0][s][1] for a in ARMS)
        vc, vv = validation(ARMS[0], s), validation(ARMS[1], s)
        print(
            f"| {s} | {cell(rc)} | {cell(rv)} | {rc['avoid_ok']} / {rv['avoid_ok']} | "
            f"{100 * sc:.1f} / {100 * sv:.1f} % | {vc:.3f} / {vv:.3f} |"
        )
    print()
    lines, ok = verdict(wide, base, kept, maes, rand)
    print("\n".join(lines))
    print("Decision: " + ("eight searches go into paper.toml's Avoiding Obstacle (if 4. holds)." if ok else "paper.toml keeps its Avoiding Obstacle."))


if __name__ == "__main__":
    main()
