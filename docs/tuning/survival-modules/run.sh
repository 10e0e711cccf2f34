#!/usr/bin/env bash
# Which module limits survival? A diagnostic on training material only
# (EXPERIMENTS.md section 3, "Which module limits survival"); it decides no
# default.
#
#   bash docs/tuning/survival-modules/run.sh [OUT]   (OUT default: out/survival-modules)
#
# Modules: the Following Light champions kept in docs/tuning/fl-stall-runs4-bar
# (tuning seeds 291-310), each with the Avoiding Obstacle module of tuning
# runs 101 and 102 (made in OUT if missing): 40 pairs. Arenas: the training
# survival arenas 2^63 + 904 ... 911 that the last two survival tests used.
# Each pair runs 20 seeds in each arena with the paper's network, once as
# evolved (`ee`) and once with one module swapped for a hand-written one:
#   eb  evolved Avoiding Obstacle, Braitenberg light-follower (circles in the dark)
#   es  evolved Avoiding Obstacle, Braitenberg light-follower searching straight
#   be  Braitenberg obstacle avoider, evolved Following Light
# and both hand-written (`bb`, `bs`) as the reference. summary.py prints the
# table. JOBS=N runs N survival-study calls at once (default 2).
set -eu
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../../.." && pwd)"
out="${1:-$root/out/survival-modules}"
kept="$here/../fl-stall-runs4-bar"
cambrain="${CAMBRAIN:-$root/target/release/cambrain}"
jobs="${JOBS:-2}"
[ -x "$cambrain" ] || (cd "$root" && cargo build --release -p cambrain)
mkdir -p "$out/modules" "$out/runs"
# shellcheck source=../survival-common.sh
. "$here/../survival-common.sh"
tuning_runs
training_arenas $(seq 904 911)
module_pairs "$kept" 291 310
one() { # arm modules arena
  local f="$OUT/runs/$1-$2-arena$3.jsonl" flags
  [ -f "$f" ] && return 0
  case "$1" in
    ee) flags="" ;;
    eb) flags="--follow braitenberg" ;;
    es) flags="--follow braitenberg-straight" ;;
    be) flags="--avoid braitenberg" ;;
    bb) flags="--controllers braitenberg" ;;
    bs) flags="--controllers braitenberg-straight" ;;
  esac
  # shellcheck disable=SC2086
  "$CAMBRAIN" survival-study --modules "$OUT/modules/$2" --world "$OUT/arena-$3.world" \
    $flags --steps 5000 --seeds 20 --jsonl "$f.part" >/dev/null
  mv "$f.part" "$f"
}
export -f one
export CAMBRAIN="$cambrain" OUT="$out"
# A swapped-out module does not matter, so eb and es need one pair per
# Avoiding Obstacle run, be one per Following Light champion, bb and bs one.
for a in $(seq 904 911); do
  for s in $(seq 291 310); do
    for ao in 101 102; do echo "ee fl${s}ao$ao $a"; done
    echo "be fl${s}ao101 $a"
  done
  for ao in 101 102; do echo "eb fl291ao$ao $a"; echo "es fl291ao$ao $a"; done
  echo "bb fl291ao101 $a"
  echo "bs fl291ao101 $a"
done | xargs -r -P "$jobs" -L 1 bash -c 'one "$@"' _
python3 "$here/summary.py" "$out"
