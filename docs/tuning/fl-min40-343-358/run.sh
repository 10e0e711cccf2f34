#!/usr/bin/env bash
# Following Light's last stage for at least 40 generations, on the sixteen
# tuning seeds 343-358 (EXPERIMENTS.md section 5, "Following Light's last
# stage for at least 40 generations": the procedure and its rule, written
# down before any of these runs). The control is fl-stall-runs4-bar
# (paper.toml's Following Light), whose sixteen runs on these seeds are kept
# from the test of eight searches; the variant is fl-min40. Both by
# docs/tuning/paired.sh, which runs only what is not kept. Its survival step
# pairs each champion with the Avoiding Obstacle modules of tuning runs 101
# and 102 in SURVIVAL (default out/surv-runs8, the folder the control's
# survival runs used), and takes the control's finished survival files from
# out/survival-runs8-343-358 where they are. It first checks, by
# same_first_stages.py, that every kept variant run's first two stages
# gave the control's figures.
#
#   bash docs/tuning/fl-min40-343-358/run.sh [SURVIVAL]
#   UNTIL=HH:MM bash docs/tuning/fl-min40-343-358/run.sh   (starts no seed after then)
set -eu
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../../.." && pwd)"
out="$root/out/survival-min40-343-358" before="$root/out/survival-runs8-343-358"
if [ -d "$before" ] && [ ! -d "$out" ]; then
  mkdir -p "$out"
  cp -r "$before"/runs4-* "$out/"
fi
# The variant's first two stages are the control's to the bit (the change
# is in the last one), so the kept control runs stand for today's code.
python3 "$here/same_first_stages.py" "$root/docs/tuning/fl-stall-runs4-bar" "$root/docs/tuning/fl-min40" 2
LABELS="runs4 min40" SURVIVAL_OUT="$out" \
  exec bash "$here/../paired.sh" fl-stall-runs4-bar fl-min40 343 358 "${1:-$root/out/surv-runs8}"
