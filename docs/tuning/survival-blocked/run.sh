#!/usr/bin/env bash
# A blocked move as an obstacle close, tested on fresh training material
# (EXPERIMENTS.md section 3, "A blocked move as an obstacle close": the
# procedure and its rule were written down before any of these runs).
#
#   bash docs/tuning/survival-blocked/run.sh [OUT]   (OUT default: out/survival-blocked)
#
# Modules: the Following Light champions kept in docs/tuning/fl-stall-runs4-bar
# (tuning seeds 291-310), each with the Avoiding Obstacle module of tuning
# runs 101 and 102 (made in OUT if missing). Arenas: training survival
# arenas from seeds 2^63 + 908 ... 911, used by nothing before. Each pair
# of modules runs 20 seeds in each arena with `--obstacles ir` (the paper's
# states) and `--obstacles ir-or-blocked`: 3,200 runs an arm, paired by
# modules, arena and seed. decide.py prints the counts and the decision.
# JOBS=N runs N survival-study calls at once (default 2).
set -eu
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../../.." && pwd)"
out="${1:-$root/out/survival-blocked}"
kept="$here/../fl-stall-runs4-bar"
cambrain="${CAMBRAIN:-$root/target/release/cambrain}"
jobs="${JOBS:-2}"
[ -x "$cambrain" ] || (cd "$root" && cargo build --release -p cambrain)
mkdir -p "$out/modules" "$out/runs"
# shellcheck source=../survival-common.sh
. "$here/../survival-common.sh"
tuning_runs
training_arenas 908 909 910 911
module_pairs "$kept" 291 310
one() { # obstacles modules arena
  local f="$OUT/runs/$1-$2-arena$3.jsonl"
  [ -f "$f" ] && return 0
  "$CAMBRAIN" survival-study --modules "$OUT/modules/$2" --world "$OUT/arena-$3.world" \
    --obstacles "$1" --seeds 20 --jsonl "$f.part" >/dev/null
  mv "$f.part" "$f"
}
export -f one
export CAMBRAIN="$cambrain" OUT="$out"
for o in ir ir-or-blocked; do
  for s in $(seq 291 310); do
    for ao in 101 102; do
      for a in 908 909 910 911; do echo "$o fl${s}ao$ao $a"; done
    done
  done
done | xargs -r -P "$jobs" -L 1 bash -c 'one "$@"' _
python3 "$here/decide.py" "$out"
