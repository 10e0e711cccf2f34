#!/usr/bin/env python3
"""The survival counts of docs/tuning/survival-sides/run.sh's JSON lines.

    python3 docs/tuning/survival-sides/table.py OUT

Prints, in markdown, for each Following Light run seed the runs of the Maes
network that reach 4690 steps (of 160: 2 Avoiding Obstacle modules x 4
arenas x 20 seeds) with the control's module and the by-side one, and the
totals. Python's standard library only.
"""

import json
import sys
from collections import defaultdict
from pathlib import Path


def main():
    if len(sys.argv) != 2:
        raise SystemExit(__doc__)
    count = defaultdict(lambda: [0, 0])
    for f in sorted(Path(sys.argv[1]).glob("*.jsonl")):
        variant, seed, _ao, _arena = f.stem.split("-")
        for line in f.open():
            d = json.loads(line)
            if d["setting"] != "maes":
                continue
            c = count[(variant, int(seed))]
            c[0] += d["summary"]["steps_survived"] >= 4690
            c[1] += 1
    seeds = sorted({s for _, s in count})
    print("| Following Light of run seed | sensor order (`fl-mut001`) | by side (`fl-mut001-sides`) |")
    print("|---|---|---|")
    total = {"control": [0, 0], "sides": [0, 0]}
    for s in seeds:
        cells = []
        for v in ("control", "sides"):
            k, n = count[(v, s)]
            total[v][0] += k
            total[v][1] += n
            cells.append(f"{k} / {n}")
        print(f"| {s} | {cells[0]} | {cells[1]} |")
    cells = [f"**{k} / {n} ({100 * k / n:.1f} %)**" for k, n in (total["control"], total["sides"])]
    print(f"| all | {cells[0]} | {cells[1]} |")
    better = sum(count[("sides", s)][0] > count[("control", s)][0] for s in seeds)
    worse = sum(count[("sides", s)][0] < count[("control", s)][0] for s in seeds)
    print(f"\nBy-side module better for {better} run seeds, worse for {worse}.")


if __name__ == "__main__":
    main()
