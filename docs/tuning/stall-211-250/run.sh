#!/usr/bin/env bash
# The stall input's test on collisions on the way over forty fresh tuning
# seeds, 211-250 (EXPERIMENTS.md section 5, "The stall input on forty fresh
# seeds, by collisions": the procedure and its rule, written down before
# any of these runs): the control (fl-mut001-sides, paper.toml's Following
# Light) and the variant (fl-sides-stall) by docs/tuning/paired.sh, which
# says how.
#
#   bash docs/tuning/stall-211-250/run.sh [SURVIVAL]   (SURVIVAL default: out/surv)
set -eu
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../../.." && pwd)"
LABELS="sides stall" SURVIVAL_OUT="$root/out/survival-stall-211-250" \
  exec bash "$here/../paired.sh" fl-mut001-sides fl-sides-stall 211 250 "$@"
