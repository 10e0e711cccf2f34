#!/usr/bin/env python3
"""The decision of run.sh, by the rule written down before its runs
(EXPERIMENTS.md section 3, "The parameters again, with today's modules";
the same rule decides docs/tuning/survival-2026-12-24/run.sh, "The
parameters a third time").

    decide.py OUT               the tables of both steps and the decision
    decide.py OUT --candidates  step 2's sets: the default and step 1's best two

Step 1 ranks the 40 sets by the runs of Maes's network that reach 4690
steps (ties: more runs at the cap, then the name). Step 2 decides on its own
fresh arenas alone: a candidate replaces the default only if it reaches 4690
in more of the 160 runs and a one-sided exact sign test on the pairs (same
modules, arena and seed) where one reaches and the other does not gives
p < 0.025 (0.05 shared by two candidates). Otherwise the default stays.
"""
import glob
import json
import math
import os
import sys

PAPER = 4690
DEFAULT = "pi20-theta60-phi20-gamma70"


def runs(out, step, policy="maes"):
    """{set name: {(run, arena, seed index): steps}} of one step."""
    by = {}
    for f in sorted(glob.glob(os.path.join(out, step, "*.jsonl"))):
        base = os.path.basename(f)[: -len(".jsonl")]
        name, run, arena = base.rsplit("-", 2)
        i = 0
        for line in open(f):
            row = json.loads(line)
            if row["setting"] != policy:
                continue
            by.setdefault(name, {})[(run, arena, i)] = row["summary"]
            i += 1
    return by


def score(rs):
    ok = sum(s["steps_survived"] >= PAPER for s in rs.values())
    capped = sum(bool(s.get("capped")) for s in rs.values())
    return ok, capped


def ranked(step1):
    return sorted(step1, key=lambda n: (-score(step1[n])[0], -score(step1[n])[1], n))


def sign_p(b, c):
    """One-sided exact sign test: P(X >= b) for X ~ Bin(b + c, 1/2)."""
    n = b + c
    if n == 0:
        return 1.0
    return sum(math.comb(n, k) for k in range(b, n + 1)) / 2**n


def main():
    out = sys.argv[1]
    step1 = runs(out, "step1")
    order = ranked(step1)
    cands = [n for n in order if n != DEFAULT][:2]
    if "--candidates" in sys.argv:
        print("\n".join([DEFAULT] + cands))
        return
    print("Step 1 (the arenas, seeds and modules of run.sh's step 1): runs reaching 4690")
    print("\n| set | reach 4690 | at the cap (20,000) |\n|---|---|---|")
    for n in order:
        ok, cap = score(step1[n])
        mark = " (default)" if n == DEFAULT else ""
        print(f"| {n}{mark} | {ok}/{len(step1[n])} | {cap} |")
    rnd = runs(out, "step1", "random").get(DEFAULT, {})
    if rnd:
        print(f"| random policy | {score(rnd)[0]}/{len(rnd)} | |")
    step2 = runs(out, "step2")
    if DEFAULT not in step2 or any(c not in step2 for c in cands):
        print(f"\nStep 2 not complete: {sorted(step2)}")
        return
    d = step2[DEFAULT]
    print("\nStep 2 (the fresh arenas, seeds and modules of run.sh's step 2)")
    print("\n| set | reach 4690 | better / worse than the default | one-sided p |\n|---|---|---|---|")
    print(f"| {DEFAULT} (default) | {score(d)[0]}/{len(d)} | | |")
    best = None
    for c in cands:
        r = step2[c]
        assert r.keys() == d.keys(), "step 2's runs pair up"
        b = sum(r[k]["steps_survived"] >= PAPER > d[k]["steps_survived"] for k in d)
        w = sum(d[k]["steps_survived"] >= PAPER > r[k]["steps_survived"] for k in d)
        p = sign_p(b, w)
        print(f"| {c} | {score(r)[0]}/{len(r)} | {b} / {w} | {p:.4f} |")
        if score(r)[0] > score(d)[0] and p < 0.025 and (best is None or p < best[1]):
            best = (c, p)
    rnd = runs(out, "step2", "random").get(DEFAULT, {})
    if rnd:
        print(f"| random policy | {score(rnd)[0]}/{len(rnd)} | | |")
    if best:
        print(f"\nDecision: {best[0]} replaces the default (p = {best[1]:.4f}).")
    else:
        print(f"\nDecision: the default ({DEFAULT}) stays.")


if __name__ == "__main__":
    main()
