#!/usr/bin/env bash
# Eight searches for Following Light, on sixteen fresh tuning seeds,
# 343-358 (EXPERIMENTS.md section 5, "Eight searches for Following Light":
# the procedure and its rule, written down before any of these runs): the
# control (fl-stall-runs4-bar, paper.toml's Following Light) and the
# variant (fl-runs8-bar) by docs/tuning/paired.sh, which says how. Its
# survival step pairs each champion with the Avoiding Obstacle modules of
# tuning runs 101 and 102 of today's paper.toml, made in SURVIVAL if
# missing (default out/surv-runs8, not an older folder whose runs
# another paper.toml made).
#
#   bash docs/tuning/fl-runs8-343-358/run.sh [SURVIVAL]
#   UNTIL=HH:MM bash docs/tuning/fl-runs8-343-358/run.sh   (starts no seed after then)
set -eu
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../../.." && pwd)"
LABELS="runs4 runs8" SURVIVAL_OUT="$root/out/survival-runs8-343-358" \
  exec bash "$here/../paired.sh" fl-stall-runs4-bar fl-runs8-bar 343 358 "${1:-$root/out/surv-runs8}"
