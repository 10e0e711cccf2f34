#!/usr/bin/env bash
# The stall input's test on training survival over seventy fresh tuning
# seeds, 141-210 (EXPERIMENTS.md section 5, "The stall input on seventy
# fresh seeds": the procedure and its rule, written down before any of
# these runs): the control (fl-mut001-sides, paper.toml's Following Light)
# and the variant (fl-sides-stall) by docs/tuning/paired.sh, which says how.
#
#   bash docs/tuning/stall-141-210/run.sh [SURVIVAL]   (SURVIVAL default: out/surv)
set -eu
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../../.." && pwd)"
LABELS="sides stall" SURVIVAL_OUT="$root/out/survival-stall-141-210" \
  exec bash "$here/../paired.sh" fl-mut001-sides fl-sides-stall 141 210 "$@"
