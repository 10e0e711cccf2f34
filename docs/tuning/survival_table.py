#!/usr/bin/env python3
"""The survival counts of docs/tuning/survival.sh's JSON lines.

    python3 docs/tuning/survival_table.py OUT LABEL ...
    python3 docs/tuning/survival_table.py OUT LABEL=KEPT.csv LABEL ...

Prints, in markdown, for each Following Light run seed the runs of the Maes
network that reach 4690 steps (of 160: 2 Avoiding Obstacle modules x 4
arenas x 20 seeds) with each label's module, the totals, and for each label
after the first the run seeds it is better and worse for than the first,
with the paired one-sided Wilcoxon signed-rank test of its counts over the
first's (`confirm-121-140/decide.py`'s exact test, ties kept). A label
given as LABEL=KEPT.csv takes its counts from that file (columns seed,
reached, runs: counts kept from earlier runs whose JSON lines are not at
hand) instead of OUT. Only the run seeds that every column has are compared.
Python's standard library only.
"""

import csv
import json
import sys
from collections import defaultdict
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent / "confirm-121-140"))
from decide import signed_rank  # noqa: E402


def main():
    if len(sys.argv) < 3:
        raise SystemExit(__doc__)
    out, labels = Path(sys.argv[1]), []
    count = defaultdict(lambda: [0, 0])
    kept = set()
    for arg in sys.argv[2:]:
        label, _, path = arg.partition("=")
        labels.append(label)
        if path:
            kept.add(label)
            for row in csv.DictReader(open(path)):
                count[(label, int(row["seed"]))] = [int(row["reached"]), int(row["runs"])]
    for f in sorted(out.glob("*.jsonl")):
        label, seed, _ao, _arena = f.stem.rsplit("-", 3)
        if label not in labels or label in kept:
            continue
        for line in f.open():
            d = json.loads(line)
            if d["setting"] != "maes":
                continue
            c = count[(label, int(seed))]
            c[0] += d["summary"]["steps_survived"] >= 4690
            c[1] += 1
    # The seeds every column has (a kept file may hold more).
    seeds = sorted(set.intersection(*({s for w, s in count if w == v} for v in labels)))
    if not seeds:
        have = {v: sorted({s for w, s in count if w == v}) for v in labels}
        raise SystemExit(f"no run seed has counts in every column: {have} (OUT: {out})")
    print("| Following Light of run seed | " + " | ".join(f"`{v}`" for v in labels) + " |")
    print("|---" * (len(labels) + 1) + "|")
    for s in seeds:
        print(f"| {s} | " + " | ".join("{} / {}".format(*count[(v, s)]) for v in labels) + " |")
    cells = []
    for v in labels:
        k = sum(count[(v, s)][0] for s in seeds)
        n = sum(count[(v, s)][1] for s in seeds)
        cells.append(f"**{k} / {n} ({100 * k / max(n, 1):.1f} %)**")
    print("| all | " + " | ".join(cells) + " |")
    first = labels[0]
    for v in labels[1:]:
        better = sum(count[(v, s)][0] > count[(first, s)][0] for s in seeds)
        worse = sum(count[(v, s)][0] < count[(first, s)][0] for s in seeds)
        w_plus, w_minus, p = signed_rank([count[(v, s)][0] - count[(first, s)][0] for s in seeds])
        print(
            f"\n`{v}` better than `{first}` for {better} run seeds, worse for {worse}; "
            f"W+ {w_plus:g} / W- {w_minus:g}, one-sided p = {p:.4f}."
        )


if __name__ == "__main__":
    main()
