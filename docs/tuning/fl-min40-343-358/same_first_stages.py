#!/usr/bin/env python3
"""Checks that each kept run of a variant gives its control's figures, to
the bit, for the stages before the one it changes: the control's kept runs
then stand for runs of today's code.

    python3 same_first_stages.py CONTROL_DIR VARIANT_DIR STAGES

STAGES: how many leading stages must match. Prints one line a seed kept in
both and exits 1 on any difference."""
import glob
import json
import sys


def stages(folder, seed):
    files = glob.glob(f"{folder}/seed-{seed}/artifacts/follow_light-*.json")
    if len(files) != 1:
        return None
    return json.load(open(files[0]))["stages"]


def main():
    control, variant, n = sys.argv[1], sys.argv[2], int(sys.argv[3])
    seeds = sorted(
        int(p.rsplit("-", 1)[1][:-4]) for p in glob.glob(f"{variant}/seed-*.csv")
    )
    bad = 0
    for s in seeds:
        a, b = stages(control, s), stages(variant, s)
        if a is None or b is None:
            print(f"seed {s}: no artifact in both")
            bad += 1
            continue
        same = a[:n] == b[:n]
        bad += not same
        print(f"seed {s}: first {n} stages {'the same' if same else 'DIFFER'}; "
              f"last stage {a[-1]['generations']} generations in the control, {b[-1]['generations']} here")
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
