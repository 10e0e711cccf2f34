#!/usr/bin/env bash
# The confirmatory run written down in EXPERIMENTS.md section 5 ("The two
# leads together, and the confirmatory run"; `fl-diversity` joined after its
# screen, "Behavioural diversity"): tuning seeds 121-140. The control and
# fl-diversity go first, seed by seed, then the two mutation-rate variants
# (reordered on 2026-12-20 so that one variant can be decided sooner; each
# row is a deterministic run of its own seed and setting, so the order
# changes none). Each finished run's one-row study.csv is
# kept here as <setting>/seed-N.csv; a seed already kept is not run again,
# so the run can go on across sessions and machines.
#
#   bash docs/tuning/confirm-121-140/run.sh [OUT]     (OUT: the run folders, default out/confirm)
#
# Nothing is decided on part of a variant's twenty pairs (decide.py).
#
# `nice` below orders the runs only within their session: where the kernel
# schedules by autogroup (/proc/sys/kernel/sched_autogroup_enabled is 1),
# each session takes an equal share of the cores whatever its nice. To keep
# the run out of the way of other work, start it in a session of its own
# (`setsid`) and lower that: `echo 19 > /proc/PID/autogroup`.
set -u
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../../.." && pwd)"
out="${1:-$root/out/confirm}"
cambrain="${CAMBRAIN:-$root/target/release/cambrain}"
mkdir -p "$out"
[ -x "$cambrain" ] || (cd "$root" && cargo build --release -p cambrain) || exit 1
for pass in "fl-default fl-diversity" "fl-mut001 fl-direct-mut001"; do
  for seed in $(seq 121 140); do
    for x in $pass; do
      kept="$here/$x/seed-$seed.csv"
      [ -f "$kept" ] && continue
      mkdir -p "$here/$x"
      echo "$(date +%T) seed $seed $x"
      if nice -n 19 "$cambrain" study --seeds "$seed" --material tuning \
          --experiment "$root/experiments/variants/$x.toml" --out "$out/$x" >"$out-$x.log" 2>&1; then
        cp "$out/$x/study.csv" "$kept"
      else
        echo "seed $seed $x failed: see $out-$x.log" >&2
      fi
    done
  done
done
