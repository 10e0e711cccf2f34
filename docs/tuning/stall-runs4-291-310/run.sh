#!/usr/bin/env bash
# The stall input and the best of four searches, on twenty fresh tuning
# seeds, 291-310 (EXPERIMENTS.md section 5, "The stall input and the best
# of four searches, on twenty fresh seeds": the procedure and its rule,
# written down before any of these runs): the control (fl-mut001-sides,
# paper.toml's Following Light) and the variant (fl-stall-runs4-bar) by
# docs/tuning/paired.sh, which says how.
#
#   bash docs/tuning/stall-runs4-291-310/run.sh [SURVIVAL]   (SURVIVAL default: out/surv)
set -eu
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../../.." && pwd)"
LABELS="sides stallruns4" SURVIVAL_OUT="$root/out/survival-stall-runs4-291-310" \
  exec bash "$here/../paired.sh" fl-mut001-sides fl-stall-runs4-bar 291 310 "$@"
