#!/usr/bin/env bash
# The screen of fl-mut001-diversity written down in EXPERIMENTS.md section 5
# ("Behavioural diversity with the lower mutation rate"): tuning seeds
# 101-110, one at a time. Each finished seed's one-row study.csv is kept
# here as seed-N.csv, and a kept seed is not run again, so the screen can go
# on across sessions. Its rows are read against docs/tuning/fl-mut001.csv
# by compare.py only when all ten are here.
#
#   bash docs/tuning/fl-mut001-diversity/run.sh [OUT]   (OUT default: out/fl-mut001-diversity)
set -u
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../../.." && pwd)"
out="${1:-$root/out/fl-mut001-diversity}"
cambrain="${CAMBRAIN:-$root/target/release/cambrain}"
[ -x "$cambrain" ] || (cd "$root" && cargo build --release -p cambrain) || exit 1
mkdir -p "$out"
for seed in $(seq 101 110); do
  kept="$here/seed-$seed.csv"
  [ -f "$kept" ] && continue
  echo "$(date +%T) seed $seed"
  if "$cambrain" study --seeds "$seed" --material tuning \
      --experiment "$root/experiments/variants/fl-mut001-diversity.toml" --out "$out" >"$out.log" 2>&1; then
    cp "$out/study.csv" "$kept"
  else
    echo "seed $seed failed: see $out.log" >&2
  fi
done
n=$(ls "$here"/seed-*.csv 2>/dev/null | wc -l)
echo "$(date +%T) $n of 10 seeds kept"
