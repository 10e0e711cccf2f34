#!/usr/bin/env bash
# Survival with Following Light in sensor order and ordered by side: a
# report beside the by-side screen (EXPERIMENTS.md section 5), written
# after it, deciding nothing. Training material only.
#
#   bash docs/tuning/survival-sides/run.sh CONTROL SIDES SURVIVAL [OUT]
#
# CONTROL and SIDES hold the screens' run folders seed-101 ... seed-110
# (docs/tuning/screen.sh fl-mut001 / fl-mut001-sides 101 110 makes them;
# default OUT folders out/fl-mut001 and out/fl-mut001-sides), SURVIVAL the
# folder of docs/tuning/survival-2026-12-21/run.sh (its tuning runs 101
# and 102 and its arenas 904-907). Each of the 20 Following Light modules
# is paired with the Avoiding Obstacle module of each of runs 101 and 102,
# and the default network runs 20 seeds in each of arenas 904-907: 160 runs
# a Following Light module. table.py prints the counts.
set -eu
[ $# -ge 3 ] || { sed -n '2,15p' "$0" | sed 's/^# \{0,1\}//'; exit 2; }
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../../.." && pwd)"
control="$1" sides="$2" surv="$3" out="${4:-$root/out/survival-sides}"
cambrain="${CAMBRAIN:-$root/target/release/cambrain}"
[ -x "$cambrain" ] || (cd "$root" && cargo build --release -p cambrain)
mkdir -p "$out"
for v in control sides; do
  src=$control; [ $v = sides ] && src=$sides
  for s in $(seq 101 110); do
    for ao in 101 102; do
      d="$out/$v-$s-ao$ao"
      mkdir -p "$d"
      cp "$surv"/run-$ao/artifacts/avoid_obstacle-*.json "$d/"
      cp "$src"/seed-$s/artifacts/follow_light-*.json "$d/"
      for k in 904 905 906 907; do
        f="$out/$v-$s-ao$ao-a$k.jsonl"
        [ -f "$f" ] || "$cambrain" survival-study --modules "$d" --world "$surv/arena-$k.world" \
          --seeds 20 --jsonl "$f" >/dev/null
      done
    done
  done
done
python3 "$here/table.py" "$out"
