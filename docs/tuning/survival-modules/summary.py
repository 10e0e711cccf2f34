#!/usr/bin/env python3
"""The table of run.sh: survival with each module swapped for a
hand-written one (EXPERIMENTS.md section 3, "Which module limits
survival"). A diagnostic; it decides nothing.

    summary.py OUT

Every arm is weighed over the same 40 module pairs x 8 arenas x 20 seeds
(6,400 runs): an arm that swaps a module out reuses its one run per
remaining module for each pair that shares it. Sign tests are paired on
(modules, arena, seed) against the evolved pair.
"""
import glob
import json
import math
import os
import sys

PAPER = 4690
ARMS = [
    ("ee", "evolved + evolved (the default's)"),
    ("eb", "evolved AO + Braitenberg FL (circles in the dark)"),
    ("es", "evolved AO + Braitenberg FL searching straight"),
    ("be", "Braitenberg AO + evolved FL"),
    ("bb", "Braitenberg AO + Braitenberg FL"),
    ("bs", "Braitenberg AO + Braitenberg FL searching straight"),
]


def runs(out, arm, policy="maes"):
    """{(fl, ao, arena, seed): steps} as stored (only the modules the arm uses)."""
    by = {}
    for f in sorted(glob.glob(os.path.join(out, "runs", f"{arm}-fl*.jsonl"))):
        _, mods, arena = os.path.basename(f)[: -len(".jsonl")].rsplit("-", 2)
        fl, ao = mods[2:].split("ao")
        for line in open(f):
            row = json.loads(line)
            if row["setting"] == policy:
                by[(fl, ao, arena, row["summary"]["seed"])] = row["summary"]["steps_survived"]
    return by


def spread(arm, by, pairs):
    """The arm's run for every (fl, ao, arena, seed) of the full design."""
    full = {}
    for fl, ao, arena, seed in pairs:
        key = {
            "ee": (fl, ao),
            "eb": ("291", ao),
            "es": ("291", ao),
            "be": (fl, "101"),
            "bb": ("291", "101"),
            "bs": ("291", "101"),
        }[arm]
        v = by.get(key + (arena, seed))
        if v is not None:
            full[(fl, ao, arena, seed)] = v
    return full


def sign_p(b, c):
    """Two-sided exact sign test on b against c discordant pairs."""
    n = b + c
    if n == 0:
        return 1.0
    k = min(b, c)
    return min(1.0, 2 * sum(math.comb(n, i) for i in range(0, k + 1)) / 2**n)


def main():
    out = sys.argv[1]
    ee = runs(out, "ee")
    pairs = sorted(ee)
    arenas = sorted({k[2] for k in pairs})
    base = {k: v >= PAPER for k, v in ee.items()}
    print("| modules | >= 4690 of runs | " + " | ".join(arenas) + " | better / worse than evolved, p |")
    print("|---|---|" + "---|" * len(arenas) + "---|")
    for arm, label in ARMS:
        full = spread(arm, runs(out, arm), pairs)
        if len(full) != len(pairs):
            print(f"| {label} | incomplete: {len(full)} of {len(pairs)} | |")
            continue
        ok = {k: v >= PAPER for k, v in full.items()}
        n = sum(ok.values())
        per = []
        for a in arenas:
            ks = [k for k in pairs if k[2] == a]
            per.append(f"{100 * sum(ok[k] for k in ks) / len(ks):.0f} %")
        better = sum(ok[k] and not base[k] for k in pairs)
        worse = sum(base[k] and not ok[k] for k in pairs)
        cmp = "" if arm == "ee" else f"{better} / {worse}, p = {sign_p(better, worse):.2g}"
        print(f"| {label} | {n}/{len(pairs)} ({100 * n / len(pairs):.1f} %) | " + " | ".join(per) + f" | {cmp} |")


if __name__ == "__main__":
    main()
