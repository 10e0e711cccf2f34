#!/usr/bin/env python3
"""Best of R independent runs, chosen on validation: what it would buy.

    cargo run --release -p cambrain-core --example across_runs -- 384 VARIANT ... > FILE.csv
    python3 docs/tuning/across_runs.py FILE.csv

For each variant the example measured (its kept Following Light champions
of docs/tuning/VARIANT/seed-N/, each on one common set of validation
arenas), this sets the validation figures beside the kept tuning rows
(docs/tuning/VARIANT/seed-N.csv: reach and collisions on the way on the
tuning lamp arenas) and prints, in markdown:

- the rank correlation (Spearman) of validation and tuning figures over
  the runs;
- for R = 1, 2, 4, 8: if a run's R independent trajectories were these
  runs, drawn at random, and the one with the best validation figure
  chosen, the chance the choice meets Following Light's bar on the tuning
  arenas (reach >= 80 %, collisions on the way < 5 %) and its mean reach;
  exactly, over all R-subsets, for two rules of choosing (the validation
  fitness; validation reach minus twice validation collisions on the
  way), and beside them the chance that any of the R meets the bar.

Tuning material only: nothing here touches test arenas. Python's standard
library only.
"""

import csv
import sys
from math import comb
from pathlib import Path

TUNING = Path(__file__).resolve().parent


def ranks(xs):
    """Average ranks (1-based), ties sharing their mean rank."""
    order = sorted(range(len(xs)), key=lambda i: xs[i])
    r = [0.0] * len(xs)
    i = 0
    while i < len(order):
        j = i
        while j + 1 < len(order) and xs[order[j + 1]] == xs[order[i]]:
            j += 1
        for k in range(i, j + 1):
            r[order[k]] = (i + j) / 2 + 1
        i = j + 1
    return r


def spearman(a, b):
    ra, rb = ranks(a), ranks(b)
    ma, mb = sum(ra) / len(ra), sum(rb) / len(rb)
    num = sum((x - ma) * (y - mb) for x, y in zip(ra, rb))
    den = (sum((x - ma) ** 2 for x in ra) * sum((y - mb) ** 2 for y in rb)) ** 0.5
    return num / den


def best_of(key, value, r):
    """E[value of the run with the highest key] over all r-subsets: a run
    is chosen when the other r - 1 all rank below it (ties broken by
    position, as any fixed order would)."""
    n = len(key)
    order = sorted(range(n), key=lambda i: (key[i], -i))
    total = comb(n, r)
    return sum(value[i] * comb(pos, r - 1) for pos, i in enumerate(order)) / total


def cell(key, bar, reach, r):
    """A table cell: the chance that the best of r by key is at the bar, and
    its mean reach."""
    return f"{100 * best_of(key, bar, r):.0f} % / {100 * best_of(key, reach, r):.1f} %"


def weights_of(args):
    """The weights after `--weights`, or none."""
    if not args:
        return []
    if len(args) != 2 or args[0] != "--weights":
        raise SystemExit(__doc__)
    try:
        return [float(w) for w in args[1].split(",")]
    except ValueError:
        raise SystemExit(f"--weights {args[1]}: numbers, comma-separated")


def main():
    if len(sys.argv) < 2:
        raise SystemExit(__doc__)
    weights = weights_of(sys.argv[2:])
    validation = {}
    for row in csv.DictReader(open(sys.argv[1])):
        validation.setdefault(row["variant"], {})[int(row["seed"])] = (
            float(row["validation_fitness"]),
            float(row["validation_reach"]),
            float(row["validation_collisions_on_way"]),
        )
    for variant, by_seed in validation.items():
        runs = []
        for seed, (vf, vr, vc) in sorted(by_seed.items()):
            kept = TUNING / variant / f"seed-{seed}.csv"
            rows = [r for r in csv.DictReader(open(kept)) if r["seed"] == str(seed)]
            if not rows:
                raise SystemExit(f"{kept}: no row for seed {seed}")
            r = rows[0]
            reach, col = float(r["follow_reach"]), float(r["follow_collisions_on_way"])
            runs.append((vf, vr, vc, reach, col, reach >= 0.8 and col < 0.05))
        n = len(runs)
        vf, vr, vc, reach, col, ok = (list(c) for c in zip(*runs))
        bar = [1.0 if o else 0.0 for o in ok]
        print(f"### `{variant}`: {n} runs, {sum(ok)} at the bar on the tuning arenas\n")
        print(
            f"Spearman, validation against tuning: fitness and reach {spearman(vf, reach):.2f}, "
            f"reach and reach {spearman(vr, reach):.2f}, collisions and collisions {spearman(vc, col):.2f}\n"
        )
        print("| R | by validation fitness: at the bar / mean reach | by reach - 2 x collisions | any of the R at the bar |")
        print("|---|---|---|---|")
        score = [r - 2 * c for r, c in zip(vr, vc)]
        for r in (1, 2, 4, 8):
            cells = [cell(key, bar, reach, r) for key in (vf, score)]
            anyone = 1 - comb(n - sum(ok), r) / comb(n, r)
            print(f"| {r} | {cells[0]} | {cells[1]} | {100 * anyone:.0f} % |")
        print()
        if weights:
            head = " | ".join(f"reach - {w:g} x collisions" for w in weights)
            print(f"| R | {head} |")
            print("|---|" + "---|" * len(weights))
            for r in (1, 2, 4, 8):
                keys = ([a - w * c for a, c in zip(vr, vc)] for w in weights)
                cells = [cell(key, bar, reach, r) for key in keys]
                print(f"| {r} | " + " | ".join(cells) + " |")
            print()


if __name__ == "__main__":
    main()
