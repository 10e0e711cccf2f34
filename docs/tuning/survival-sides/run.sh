#!/usr/bin/env bash
# Survival with Following Light in sensor order and ordered by side: a
# report beside the by-side screen (EXPERIMENTS.md section 5), written
# after it, deciding nothing. Training material only. It is
# docs/tuning/survival.sh with two columns, which gives results.md here.
#
#   bash docs/tuning/survival-sides/run.sh CONTROL SIDES SURVIVAL [OUT]
#
# CONTROL and SIDES hold the screens' run folders seed-101 ... seed-110
# (docs/tuning/screen.sh fl-mut001 / fl-mut001-sides 101 110 makes them;
# default OUT folders out/fl-mut001 and out/fl-mut001-sides), SURVIVAL the
# folder of docs/tuning/survival-2026-12-21/run.sh (its tuning runs 101
# and 102 and its arenas 904-907).
set -eu
[ $# -ge 3 ] || { sed -n '2,13p' "$0" | sed 's/^# \{0,1\}//'; exit 2; }
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../../.." && pwd)"
exec bash "$here/../survival.sh" "$3" "${4:-$root/out/survival-sides}" control="$1" sides="$2"
