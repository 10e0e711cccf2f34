#!/usr/bin/env bash
# The broad validation choice's test over forty fresh tuning seeds, 251-290
# (EXPERIMENTS.md section 5, "The choice on a broad validation round, on
# forty fresh seeds": the procedure and its rule, written down before any
# of these runs): the control (fl-mut001-sides, paper.toml's Following
# Light) and the variant (fl-bar-choice) by docs/tuning/paired.sh, which
# says how.
#
#   bash docs/tuning/bar-choice-251-290/run.sh [SURVIVAL]   (SURVIVAL default: out/surv)
set -eu
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../../.." && pwd)"
LABELS="sides bar" SURVIVAL_OUT="$root/out/survival-bar-251-290" \
  exec bash "$here/../paired.sh" fl-mut001-sides fl-bar-choice 251 290 "$@"
