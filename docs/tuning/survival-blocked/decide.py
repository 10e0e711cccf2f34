#!/usr/bin/env python3
"""The decision of run.sh, by the rule written down before its runs
(EXPERIMENTS.md section 3, "A blocked move as an obstacle close").

    decide.py OUT

The change (`--obstacles ir-or-blocked`) becomes the default only if its
Maes network reaches 4690 steps in more of the 3,200 runs than the paper's
states (`ir`) and a one-sided exact sign test on the pairs (same modules,
arena and seed) where only one of the two reaches 4690 gives p < 0.05.
The random and priority policies are reported, deciding nothing.
"""
import glob
import json
import math
import os
import sys

PAPER = 4690


def runs(out, arm, policy):
    """{(modules, arena, seed): steps survived} of one arm and policy."""
    by = {}
    for f in sorted(glob.glob(os.path.join(out, "runs", f"{arm}-fl*.jsonl"))):
        _, mods, arena = os.path.basename(f)[: -len(".jsonl")].rsplit("-", 2)
        for line in open(f):
            row = json.loads(line)
            if row["setting"] == policy:
                by[(mods, arena, row["summary"]["seed"])] = row["summary"]["steps_survived"]
    return by


def sign_p(b, c):
    """One-sided exact sign test: P(X >= b) for X ~ Bin(b + c, 1/2)."""
    n = b + c
    return 1.0 if n == 0 else sum(math.comb(n, k) for k in range(b, n + 1)) / 2**n


def main():
    out = sys.argv[1]
    print("| policy | --obstacles ir (the paper) | --obstacles ir-or-blocked |\n|---|---|---|")
    for policy in ("maes", "random", "priority"):
        a, b = runs(out, "ir", policy), runs(out, "ir-or-blocked", policy)
        cell = lambda r: f"{sum(v >= PAPER for v in r.values())}/{len(r)}"
        print(f"| {policy} | {cell(a)} | {cell(b)} |")
    d, v = runs(out, "ir", "maes"), runs(out, "ir-or-blocked", "maes")
    if len(d) != 3200 or d.keys() != v.keys():
        print(f"\nnot complete: {len(d)} and {len(v)} of 3200 runs")
        return
    better = sum(v[k] >= PAPER > d[k] for k in d)
    worse = sum(d[k] >= PAPER > v[k] for k in d)
    p = sign_p(better, worse)
    print(f"\nMaes network: better in {better} pairs, worse in {worse}; one-sided sign test p = {p:.2g}")
    ok = sum(x >= PAPER for x in v.values()) > sum(x >= PAPER for x in d.values()) and p < 0.05
    print("Decision: " + ("ir-or-blocked becomes the default." if ok else "the paper's states stay the default."))


if __name__ == "__main__":
    main()
