#!/usr/bin/env python3
"""A Following Light screen's table: a variant's study.csv beside the control's.

    python3 docs/tuning/compare.py docs/tuning/fl-default.csv VARIANT.csv

Prints, in markdown, each seed's reach and collisions on the way for both,
their mean reach (range), median reach and collisions, seeds at the bar
(reach >= 80 %, collisions < 5 %), and the paired one-sided Wilcoxon
signed-rank tests, on the seeds both have, that the variant's reach is
higher than the control's and that its collisions on the way are lower
(the exact test of `confirm-121-140/decide.py`, ties kept), and the
one-sided exact McNemar test that more of the variant's seeds are at the
bar (of the seeds at the bar for one of the two only, how many are the
variant's, against a fair coin). The
rule a screen is judged by is written down in EXPERIMENTS.md before its
runs; this only computes.
"""

import importlib.util
import statistics
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent / "confirm-121-140"))
from decide import rows, signed_rank  # noqa: E402


def pct(x):
    return f"{100 * x:.1f} %"


def at_bar(reach, collisions):
    return reach >= 0.8 and collisions < 0.05


def _sign_p():
    """The exact one-sided sign test of `survival-2026-12-21/decide.py`
    (a module of the same name as the one above, so loaded by its path):
    on the discordant seeds it is the exact McNemar test."""
    path = Path(__file__).resolve().parent / "survival-2026-12-21" / "decide.py"
    spec = importlib.util.spec_from_file_location("survival_decide", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.sign_p


mcnemar = _sign_p()


def main():
    if len(sys.argv) != 3:
        raise SystemExit(__doc__)
    control, variant = rows(sys.argv[1]), rows(sys.argv[2])
    seeds = sorted(set(control) & set(variant))
    if not seeds:
        raise SystemExit("the two tables share no seed")
    name = Path(sys.argv[2]).stem
    print(f"| run seed | control | `{name}` |")
    print("|---|---|---|")
    for n in seeds:
        print(f"| {n} | {pct(control[n][0])} / {pct(control[n][1])} | {pct(variant[n][0])} / {pct(variant[n][1])} |")
    cols = []
    for t in (control, variant):
        reach = [t[n][0] for n in seeds]
        coll = [t[n][1] for n in seeds]
        n_bar = sum(1 for n in seeds if at_bar(*t[n][:2]))
        cols.append(
            (
                f"{pct(statistics.mean(reach))} ({100 * min(reach):.1f}-{100 * max(reach):.1f})",
                f"{pct(statistics.median(reach))}; {pct(statistics.median(coll))}",
                f"{n_bar} of {len(seeds)}",
            )
        )
    for k, label in enumerate(["mean reach (range)", "median reach; median collisions", "seeds at the bar (>= 80 %, < 5 %)"]):
        print(f"| {label} | {cols[0][k]} | {cols[1][k]} |")
    diffs = [round(variant[n][0] - control[n][0], 9) for n in seeds]
    w_plus, w_minus, p = signed_rank(diffs)
    better = sum(1 for d in diffs if d > 0)
    worse = sum(1 for d in diffs if d < 0)
    print(f"| paired: better / worse; W+ / W-; one-sided p | | {better} / {worse}; {w_plus:g} / {w_minus:g}; **{p:.4g}** |")
    # Collisions: a difference control - variant > 0 is fewer collisions.
    diffs = [round(control[n][1] - variant[n][1], 9) for n in seeds]
    w_plus, w_minus, p = signed_rank(diffs)
    fewer = sum(1 for d in diffs if d > 0)
    more = sum(1 for d in diffs if d < 0)
    print(
        f"| collisions on the way: fewer / more; W+ / W-; one-sided p | | "
        f"{fewer} / {more}; {w_plus:g} / {w_minus:g}; **{p:.4g}** |"
    )
    only_v = sum(1 for n in seeds if at_bar(*variant[n][:2]) and not at_bar(*control[n][:2]))
    only_c = sum(1 for n in seeds if at_bar(*control[n][:2]) and not at_bar(*variant[n][:2]))
    print(
        f"| the bar: seeds the variant's only / the control's only; one-sided exact McNemar p | | "
        f"{only_v} / {only_c}; **{mcnemar(only_v, only_c):.4g}** |"
    )


if __name__ == "__main__":
    main()
