#!/usr/bin/env bash
# A screen of a variant, one tuning seed at a time: runs
# experiments/variants/VARIANT.toml for each seed of FIRST..LAST with
# `cambrain study --material tuning` (tuning seeds and arenas; never the
# study's test material) and keeps each finished seed's one-row study.csv
# as docs/tuning/VARIANT/seed-N.csv and its champions (2 KB each; Following
# Light's, Avoiding Obstacle's, or both) as docs/tuning/VARIANT/seed-N/artifacts/,
# so that docs/tuning/survival.sh
# can take docs/tuning/VARIANT as its FOLDER on any machine. A kept seed is
# not run again, so a screen can go on across sessions and machines. The
# rule a screen is judged by is written down in EXPERIMENTS.md section 5
# before its runs; this only runs it. Once all are kept, the kept rows one
# after another are the screen's table, to be read beside the control's:
#
#   cat docs/tuning/VARIANT/seed-{FIRST..LAST}.csv > docs/tuning/VARIANT.csv
#   python3 docs/tuning/compare.py CONTROL.csv docs/tuning/VARIANT.csv
#
#   bash docs/tuning/screen.sh VARIANT FIRST LAST [OUT]   (OUT default: out/VARIANT)
set -u
[ $# -ge 3 ] || { sed -n '2,17p' "$0" | sed 's/^# \{0,1\}//'; exit 2; }
variant="$1" first="$2" last="$3"
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
experiment="$root/experiments/variants/$variant.toml"
[ -f "$experiment" ] || { echo "no experiment $experiment" >&2; exit 2; }
out="${4:-$root/out/$variant}"
keep="$here/$variant"
cambrain="${CAMBRAIN:-$root/target/release/cambrain}"
[ -x "$cambrain" ] || (cd "$root" && cargo build --release -p cambrain) || exit 1
mkdir -p "$out" "$keep"
for seed in $(seq "$first" "$last"); do
  kept="$keep/seed-$seed.csv"
  [ -f "$kept" ] && continue
  echo "$(date +%T) $variant seed $seed"
  if "$cambrain" study --seeds "$seed" --material tuning \
      --experiment "$experiment" --out "$out" >"$out.log" 2>&1; then
    mkdir -p "$keep/seed-$seed/artifacts"
    cp "$out/seed-$seed"/artifacts/*.json "$keep/seed-$seed/artifacts/"
    cp "$out/study.csv" "$kept"
  else
    echo "seed $seed failed: see $out.log" >&2
  fi
done
n=$(ls "$keep"/seed-*.csv 2>/dev/null | wc -l)
echo "$(date +%T) $variant: $n seeds kept"
