#!/usr/bin/env python3
"""The confirmatory run's decision, by the rule written down before it ran.

    python3 docs/tuning/confirm-121-140/decide.py [DIR] [--svg FILE]

DIR (default: this script's folder) holds <setting>/seed-N.csv for the
control `fl-default` and the variants, seeds 121-140. A variant is decided
once its twenty rows and the control's are kept; until then the script
prints only how many are, and no statistic of it: nothing is decided, or
looked at, on part of the twenty pairs. For a variant with all twenty it
prints each pair, the paired one-sided Wilcoxon signed-rank test on mean
reach (`follow_reach`), the median collisions on the way
(`follow_collisions_on_way`), and the rule's verdict:

- `fl-mut001` is adopted only for p < 0.05 with median collisions at most a
  point above the control's;
- `fl-direct-mut001` only for p < 0.025 with the same bound;
- `fl-diversity` (joined 2026-12-19, after its screen) only for p < 0.025
  with the same bound.

The test is the exact one: zero differences are dropped, tied absolute
differences share their mean rank, and p is the share of the 2^n sign
assignments whose W+ is at least the observed one (`--check` recomputes
the earlier screens of EXPERIMENTS.md section 5 from their kept tables).
With `--svg FILE` it also draws each decided variant's twenty pairs: per
seed, the control's reach and the variant's joined by a line (green where
the variant is better, red where worse), seeds in the order of the
control's reach, with the issue's bar of 80 %. Nothing is drawn for a
variant that is not decided. Python's standard library only.
"""

import csv
import statistics
import sys
from pathlib import Path

CONTROL = "fl-default"
RULES = {"fl-mut001": 0.05, "fl-direct-mut001": 0.025, "fl-diversity": 0.025}
SEEDS = range(121, 141)
COLLISION_BOUND = 0.01  # a point above the control's median (the tables hold fractions)


def signed_rank(diffs):
    """(W+, W-, one-sided exact p that the differences are positive)."""
    d = [x for x in diffs if x != 0]
    order = sorted(range(len(d)), key=lambda i: abs(d[i]))
    ranks = [0.0] * len(d)
    i = 0
    while i < len(order):
        j = i
        while j + 1 < len(order) and abs(d[order[j + 1]]) == abs(d[order[i]]):
            j += 1
        for k in range(i, j + 1):
            ranks[order[k]] = (i + j) / 2 + 1
        i = j + 1
    w_plus = sum(r for r, x in zip(ranks, d) if x > 0)
    w_minus = sum(ranks) - w_plus
    # Ranks are whole or half numbers: count sign assignments by twice W+.
    twice = [round(2 * r) for r in ranks]
    counts = {0: 1}
    for t in twice:
        nxt = dict(counts)
        for s, c in counts.items():
            nxt[s + t] = nxt.get(s + t, 0) + c
        counts = nxt
    observed = round(2 * w_plus)
    p = sum(c for s, c in counts.items() if s >= observed) / 2 ** len(d)
    return w_plus, w_minus, p


def rows(path):
    """{seed: (reach, collisions on the way)} of a study.csv (fractions)."""
    with open(path, newline="") as f:
        out = {}
        for r in csv.DictReader(f):
            if r.get("seed", "").strip().isdigit():
                out[int(r["seed"])] = (float(r["follow_reach"]), float(r["follow_collisions_on_way"]))
    return out


def row(path):
    found = rows(path)
    if len(found) != 1:
        raise SystemExit(f"{path}: expected one seed's row, found {len(found)}")
    return next(iter(found.values()))


def check():
    """The screens of seeds 101-110 recomputed from their kept tables
    (docs/tuning/<variant>.csv) beside what EXPERIMENTS.md says of them.

    Reach is a whole number of trials out of 120, so equal differences are
    true ties; they are compared after rounding to 9 decimals. The first
    analyses of `fl-mut001` and `fl-tour4` let floating-point noise break
    two such ties (W+ 37, p 0.18 and p 0.12); with the ties kept the
    figures are those expected below, and neither decision changes."""
    tuning = Path(__file__).resolve().parent.parent
    control = rows(tuning / "fl-default.csv")
    expected = {
        "fl-direct-mut001": (40.5, 0.1025, "W+ 40.5, p 0.1025"),
        "fl-mut001": (36, 0.2148, "W+ 37, p 0.18"),
        "fl-tour4": (40, 0.1123, "W+ 40, p 0.12"),
        "fl-islands": (17, 0.5781, "W+ 17, p 0.58"),
        "fl-lexicase": (29.5, 0.4326, "p 0.43"),
        "fl-explore": (33.5, 0.2891, "p 0.29"),
    }
    ok = True
    for name, (w_want, p_want, said) in expected.items():
        variant = rows(tuning / f"{name}.csv")
        seeds = sorted(set(variant) & set(control))
        w_plus, w_minus, p = signed_rank([round(variant[n][0] - control[n][0], 9) for n in seeds])
        good = w_plus == w_want and abs(p - p_want) < 5e-5
        ok &= good
        print(f"{name}, seeds {seeds[0]}-{seeds[-1]}: W+ {w_plus:g}, W- {w_minus:g}, p {p:.4f} "
              f"(EXPERIMENTS.md: {said}) {'ok' if good else 'DIFFERS'}")
    return 0 if ok else 1


def svg(pairs, bar=0.8):
    """A paired chart, one panel per decided variant: `pairs` is
    [(variant, seeds, control reach, variant reach, p)], reach as fractions."""
    w, h, left, top, gap = 720, 260, 56, 34, 40
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{(h + gap) * len(pairs) + 10}" '
           'font-family="sans-serif" font-size="12">', '<rect width="100%" height="100%" fill="white"/>']
    for k, (name, seeds, control, variant, p) in enumerate(pairs):
        y0 = k * (h + gap) + top
        ph, pw = h - top, w - left - 64
        y = lambda v: y0 + ph * (1 - v)
        order = sorted(range(len(seeds)), key=lambda i: (control[i], seeds[i]))
        x = lambda j: left + pw * (j + 0.5) / len(order)
        out.append(f'<text x="{left}" y="{y0 - 14}" font-size="14">{CONTROL} (grey) against {name} '
                   f'(black), mean reach per run seed; one-sided p = {p:.4f}</text>')
        for v in (0, 0.25, 0.5, 0.75, 1.0):
            out.append(f'<line x1="{left}" x2="{left + pw}" y1="{y(v):.1f}" y2="{y(v):.1f}" stroke="#eee"/>')
            out.append(f'<text x="{left - 6}" y="{y(v) + 4:.1f}" text-anchor="end">{100 * v:.0f} %</text>')
        out.append(f'<line x1="{left}" x2="{left + pw}" y1="{y(bar):.1f}" y2="{y(bar):.1f}" '
                   'stroke="#36c" stroke-dasharray="4 3"/>')
        out.append(f'<text x="{left + pw + 6}" y="{y(bar) + 4:.1f}" fill="#36c">the bar</text>')
        for j, i in enumerate(order):
            c, v = control[i], variant[i]
            colour = "#2a2" if v > c else "#c22" if v < c else "#888"
            out.append(f'<line x1="{x(j):.1f}" x2="{x(j):.1f}" y1="{y(c):.1f}" y2="{y(v):.1f}" '
                       f'stroke="{colour}" stroke-width="2"/>')
            out.append(f'<circle cx="{x(j):.1f}" cy="{y(c):.1f}" r="4" fill="#aaa"/>')
            out.append(f'<circle cx="{x(j):.1f}" cy="{y(v):.1f}" r="4" fill="black"/>')
            out.append(f'<text x="{x(j):.1f}" y="{y0 + ph + 14}" text-anchor="middle" font-size="9">{seeds[i]}</text>')
    out.append("</svg>")
    return "\n".join(out) + "\n"


def main():
    args = sys.argv[1:]
    if args == ["--check"]:
        return check()
    picture = None
    if "--svg" in args:
        i = args.index("--svg")
        if i + 1 >= len(args):
            raise SystemExit("--svg needs a file")
        picture = Path(args[i + 1])
        del args[i:i + 2]
    folder = Path(args[0]) if args else Path(__file__).resolve().parent
    settings = [CONTROL, *RULES]
    paths = {(s, n): folder / s / f"seed-{n}.csv" for s in settings for n in SEEDS}
    kept = {k for k, p in paths.items() if p.is_file()}
    count = {s: sum(1 for k in kept if k[0] == s) for s in settings}
    print(f"{len(kept)} of {len(paths)} rows kept (" + ", ".join(f"{s} {count[s]}" for s in settings) + ")")
    full = len(SEEDS)
    if count[CONTROL] < full:
        print("the control is not complete: no variant is decided on part of the twenty pairs")
        return 2
    data = {k: row(paths[k]) for k in kept}
    reach = {s: [data[(s, n)][0] for n in SEEDS] for s in settings if count[s] == full}
    coll = {s: [data[(s, n)][1] for n in SEEDS] for s in settings if count[s] == full}
    c_med = statistics.median(coll[CONTROL])
    print(f"{CONTROL}: mean reach {100 * statistics.mean(reach[CONTROL]):.1f} %, median collisions {100 * c_med:.2f} %")
    undecided, drawn = 0, []
    for s, alpha in RULES.items():
        if count[s] < full:
            print(f"{s}: {count[s]} of {full} rows kept; not decided on part of the twenty pairs")
            undecided += 1
            continue
        print(f"seed | {CONTROL} | {s}")
        for i, n in enumerate(SEEDS):
            print(f"{n} | {100 * reach[CONTROL][i]:.1f} % / {100 * coll[CONTROL][i]:.1f} % | "
                  f"{100 * reach[s][i]:.1f} % / {100 * coll[s][i]:.1f} %")
        diffs = [round(v - c, 9) for v, c in zip(reach[s], reach[CONTROL])]
        w_plus, w_minus, p = signed_rank(diffs)
        med = statistics.median(coll[s])
        better = sum(1 for x in diffs if x > 0)
        worse = sum(1 for x in diffs if x < 0)
        adopted = p < alpha and med <= c_med + COLLISION_BOUND
        print(
            f"{s}: mean reach {100 * statistics.mean(reach[s]):.1f} %; better {better} / worse {worse}; "
            f"W+ {w_plus:g}, W- {w_minus:g}, one-sided p {p:.4f} (rule: < {alpha}); "
            f"median collisions {100 * med:.2f} % (bound {100 * (c_med + COLLISION_BOUND):.2f} %): "
            f"{'ADOPTED' if adopted else 'not adopted'}"
        )
        drawn.append((s, list(SEEDS), reach[CONTROL], reach[s], p))
    if picture is not None and drawn:
        picture.write_text(svg(drawn))
        print(f"wrote {picture}")
    return 2 if undecided else 0


if __name__ == "__main__":
    sys.exit(main())
