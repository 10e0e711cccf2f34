#!/usr/bin/env python3
"""Best of R independent Avoiding Obstacle runs, chosen on validation: what
it would buy (tuning material only; Python's standard library only).

    ACROSS_RUNS_MODULE=avoid_obstacle cargo run --release -p cambrain-core \
        --example across_runs -- 384 ao-cautious ao-by-side > FILE.csv
    python3 docs/tuning/ao-choice/sizing.py FILE.csv [--rows STUDY.csv]

For each variant the example measured (its kept Avoiding Obstacle
champions, docs/tuning/VARIANT/seed-N/, each on one common set of
validation arenas), this sets the validation figures beside the kept
tuning rows (docs/tuning/VARIANT/seed-N.csv: collisions and speed in the
tuning rooms, corridors and mazes) and prints, in markdown, the rank
correlation of validation collisions with the tuning rooms' collisions,
and for R = 1, 2, 4, 8 the chance that the best of R runs drawn at random
by each rule meets Avoiding Obstacle's bar on the tuning arenas (under 5 %
collisions at over 0.5 of full speed in all three kinds), with its median
room collisions, exactly over all R-subsets (across_runs.py's best_of).

`--rows STUDY.csv` takes the tuning figures from that study table instead
of the kept rows (a wider measure of the same champions: `cambrain study
--material tuning --arenas 20` on their folders), and adds, for each rule,
the median room collisions of the choice (what the median of many run
seeds would show) and how often the choice's room collisions are at most
1 point above the Braitenberg row's in the same table.
"""

import csv
import importlib.util
import sys
from math import comb
from pathlib import Path

TUNING = Path(__file__).resolve().parent.parent
spec = importlib.util.spec_from_file_location("across_runs", TUNING / "across_runs.py")
across = importlib.util.module_from_spec(spec)
spec.loader.exec_module(across)

# Rules of choice: name -> key(validation fitness, collisions, speed); the
# highest key is chosen. The speed term is capped at the cautious fitness's
# 0.75 of full speed, as that fitness rewards no more.
RULES = {
    "validation fitness": lambda f, c, v: f,
    "fewest collisions": lambda f, c, v: -c,
    "speed - 2 x coll.": lambda f, c, v: min(v / 0.75, 1) - 2 * c,
    "speed - 5 x coll.": lambda f, c, v: min(v / 0.75, 1) - 5 * c,
    "speed - 10 x coll.": lambda f, c, v: min(v / 0.75, 1) - 10 * c,
    "speed - 40 x coll.": lambda f, c, v: min(v / 0.75, 1) - 40 * c,
}


def chosen(key, r):
    """The chance that each run is the best of r by key, over all r-subsets
    (ties broken by position, as best_of does)."""
    n = len(key)
    order = sorted(range(n), key=lambda i: (key[i], -i))
    p = [0.0] * n
    for pos, i in enumerate(order):
        p[i] = comb(pos, r - 1) / comb(n, r)
    return p


def median_of(p, value):
    """The median of value under the chances p."""
    acc = 0.0
    for v, q in sorted(zip(value, p)):
        acc += q
        if acc >= 0.5 - 1e-12:
            return v
    return max(value)


def main():
    args = sys.argv[1:]
    rows = None
    if len(args) == 3 and args[1] == "--rows":
        rows = {r["seed"]: r for r in csv.DictReader(open(args[2]))}
        args = args[:1]
    if len(args) != 1:
        raise SystemExit(__doc__)
    validation = {}
    for row in csv.DictReader(open(args[0])):
        validation.setdefault(row["variant"], {})[int(row["seed"])] = (
            float(row["validation_fitness"]),
            float(row["validation_collisions"]),
            float(row["validation_speed"]),
        )
    for variant, by_seed in validation.items():
        runs = []
        for seed, v in sorted(by_seed.items()):
            if rows is not None:
                r = rows[str(seed)]
            else:
                kept = TUNING / variant / f"seed-{seed}.csv"
                r = next(r for r in csv.DictReader(open(kept)) if r["seed"] == str(seed))
            room = float(r["room_collisions"])
            runs.append((v, room, r["avoid_ok"] == "true"))
        n = len(runs)
        val = [v for v, _, _ in runs]
        room = [x for _, x, _ in runs]
        bar = [1.0 if ok else 0.0 for _, _, ok in runs]
        print(f"### `{variant}`: {n} runs, {int(sum(bar))} at the bar on the tuning arenas\n")
        print(
            f"Spearman, validation collisions against tuning room collisions: "
            f"{across.spearman([c for _, c, _ in val], room):.2f}; validation fitness against "
            f"tuning room collisions: {across.spearman([f for f, _, _ in val], room):.2f}\n"
        )
        print("| R | " + " | ".join(RULES) + " | any of the R at the bar |")
        print("|---|" + "---|" * (len(RULES) + 1))
        for k in (1, 2, 4, 8):
            cells = []
            for rule in RULES.values():
                key = [rule(*v) for v in val]
                cells.append(
                    f"{100 * across.best_of(key, bar, k):.0f} % / {100 * across.best_of(key, room, k):.1f} %"
                )
            anyone = 1 - comb(n - int(sum(bar)), k) / comb(n, k)
            print(f"| {k} | " + " | ".join(cells) + f" | {100 * anyone:.0f} % |")
        print("\n(each cell: the share of choices at the bar / their mean room collisions)\n")
        if rows is None:
            continue
        base = float(rows["braitenberg"]["room_collisions"])
        near = [1.0 if x <= base + 0.01 else 0.0 for x in room]
        print(f"Braitenberg's room collisions in the same table: {100 * base:.1f} %\n")
        print("| R | " + " | ".join(RULES) + " |")
        print("|---|" + "---|" * len(RULES))
        for k in (1, 2, 4, 8):
            cells = []
            for rule in RULES.values():
                p = chosen([rule(*v) for v in val], k)
                cells.append(
                    f"{100 * median_of(p, room):.1f} % / {100 * sum(a * b for a, b in zip(p, near)):.0f} %"
                )
            print(f"| {k} | " + " | ".join(cells) + " |")
        print(
            "\n(each cell: the median room collisions of the choice / how often they are at most"
            " 1 point above Braitenberg's)\n"
        )


if __name__ == "__main__":
    main()
