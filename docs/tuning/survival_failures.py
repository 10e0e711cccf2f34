#!/usr/bin/env python3
"""Where survival runs fail: the survival-study JSONL files that
survival.sh leaves in its output folder, split by how each run ended.

    python3 docs/tuning/survival_failures.py OUT [LABEL ...] [--seeds A-B]

OUT holds LABEL-SEED-aoAO-aARENA.jsonl files (survival.sh's names). For
each label and policy, every run is one of:
  reached  - alive at 4690 steps (the paper's figure);
  never    - died without once entering the recharge area (at 2500 steps);
  after    - entered it at least once, and died before 4690 steps.
For the Maes network it also gives the shares by arena, and the share of
steps each behaviour had in runs that never recharged and in the others.
"""
import collections
import glob
import json
import os
import re
import sys

PAPER_STEPS = 4690


def table(first, counts):
    """A Markdown table: a row per key of `counts` (how runs ended)."""
    print(f"| {first} | runs | reached 4690 | never recharged | died after recharging |")
    print("|---|---|---|---|---|")
    for key in sorted(counts):
        c = counts[key]
        n = sum(c.values())
        cells = " | ".join(f"{100 * c[e] / n:.1f} %" for e in ("reached", "never", "after"))
        print(f"| {key} | {n} | {cells} |")
    print()


def main(argv):
    args = [a for a in argv if not a.startswith("--seeds")]
    seeds = None
    for a in argv:
        if a.startswith("--seeds"):
            lo, hi = a.split("=", 1)[1].split("-")
            seeds = (int(lo), int(hi))
    if not args:
        print(__doc__.strip())
        return 2
    out, labels = args[0], args[1:]
    name = re.compile(r"^([A-Za-z0-9]+)-(\d+)-ao(\d+)-a(\d+)\.jsonl$")
    runs = collections.defaultdict(list)
    for path in sorted(glob.glob(os.path.join(out, "*.jsonl"))):
        m = name.match(os.path.basename(path))
        if not m:
            continue
        label, seed, _ao, arena = m.group(1), int(m.group(2)), m.group(3), m.group(4)
        if labels and label not in labels:
            continue
        if seeds and not seeds[0] <= seed <= seeds[1]:
            continue
        with open(path) as f:
            for line in f:
                row = json.loads(line)
                runs[label].append((row["setting"], arena, row["summary"]))
    if not runs:
        print(f"no runs in {out}", file=sys.stderr)
        return 1
    for label in sorted(runs):
        print(f"## {label}")
        ends = collections.defaultdict(collections.Counter)
        arenas = collections.defaultdict(collections.Counter)
        shares = {"never": collections.Counter(), "other": collections.Counter()}
        counted = collections.Counter()
        for setting, arena, s in runs[label]:
            if s["steps_survived"] >= PAPER_STEPS:
                end = "reached"
            elif s["recharge_visits"] == 0:
                end = "never"
            else:
                end = "after"
            ends[setting][end] += 1
            if setting != "maes":
                continue
            arenas[arena][end] += 1
            total = sum(s["selections"].values()) or 1
            kind = "never" if end == "never" else "other"
            counted[kind] += 1
            for b, n in s["selections"].items():
                shares[kind][b] += n / total
        table("policy", ends)
        table("Maes, arena", arenas)
        for kind, what in (("never", "runs that never recharged"), ("other", "the other runs")):
            if counted[kind]:
                mean = {b: x / counted[kind] for b, x in sorted(shares[kind].items())}
                print(f"Maes, share of steps in {what}: " + ", ".join(f"{b} {v:.2f}" for b, v in mean.items()))
        print()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
