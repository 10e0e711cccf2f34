#!/usr/bin/env bash
# Maes's parameters chosen a third time, on training material only, with
# the Following Light modules of the default since 2026-12-24
# (EXPERIMENTS.md section 3, "The parameters a third time, with the
# modules of four searches": the procedure and its rule were written down
# before any of these runs).
#
#   bash docs/tuning/survival-2026-12-24/run.sh [OUT]   (OUT default: out/survival-tuning3)
#
# 1. Following Light: the champions kept in docs/tuning/fl-stall-runs4-bar
#    (tuning seeds 291-310); Avoiding Obstacle: tuning runs 101 and 102
#    (`cambrain run --seed S --no-survive`, made in OUT if missing).
# 2. Training survival arenas from seeds 2^63 + 901 ... 907 (top bit set:
#    the training seed space; the study's test arenas never come from it).
# 3. Step 1: 162 parameter sets (theta x pi x phi x gamma, delta 50), the
#    modules of seeds 291-300 with both Avoiding Obstacle modules, 10 seeds
#    in each of arenas 901-903 (600 runs a set).
# 4. Step 2: the default and step 1's best two other sets, the modules of
#    seeds 301-310 with both Avoiding Obstacle modules, 20 seeds in each of
#    arenas 904-907 (1,600 runs a set).
# 5. After the decision, deciding nothing: one more set on step 2's
#    material (OUT/after; see the end of this file).
# JOBS=N runs N survival-study calls at once (default 2). Every call's JSON
# lines are kept in OUT; ../survival-2026-12-21/decide.py reads them and
# prints the tables and the decision. Nothing here reads a test arena.
set -eu
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../../.." && pwd)"
out="${1:-$root/out/survival-tuning3}"
decide="$here/../survival-2026-12-21/decide.py"
kept="$here/../fl-stall-runs4-bar"
cambrain="${CAMBRAIN:-$root/target/release/cambrain}"
jobs="${JOBS:-2}"
[ -x "$cambrain" ] || (cd "$root" && cargo build --release -p cambrain)
mkdir -p "$out/nets" "$out/modules" "$out/step1" "$out/step2"

# shellcheck source=../survival-common.sh
. "$here/../survival-common.sh"
tuning_runs
training_arenas 901 902 903 904 905 906 907
# A folder per pair of modules: fl<SEED>ao<RUN>.
module_pairs "$kept" 291 310

# The calls of one step, one per line: network step arena seeds modules...
calls() { # network step seeds first last arenas...
  local n="$1" step="$2" seeds="$3" first="$4" last="$5"
  shift 5
  local name; name=$(basename "$n" .toml)
  for s in $(seq "$first" "$last"); do
    for ao in 101 102; do
      for a in "$@"; do
        local f="$out/$step/$name-fl${s}ao$ao-arena$a.jsonl"
        [ -f "$f" ] || echo "$n $f $a $seeds fl${s}ao$ao"
      done
    done
  done
}
one() { # network file arena seeds modules
  "$CAMBRAIN" survival-study --modules "$OUT/modules/$5" --world "$OUT/arena-$3.world" \
    --network "$1" --seeds "$4" --jsonl "$2.part" >/dev/null
  mv "$2.part" "$2"
}
export -f one
export CAMBRAIN="$cambrain" OUT="$out"

echo "$(date +%T) step 1"
for theta in 45 60 70 85 100 120; do
  for pi in 10 20 40; do
    for phi in 20 40 80; do
      for gamma in 35 70 140; do
        n=$(net "pi$pi-theta$theta-phi$phi-gamma$gamma" "$pi" "$theta" "$phi" "$gamma" 50)
        calls "$n" step1 10 291 300 901 902 903
      done
    done
  done
done | xargs -r -P "$jobs" -L 1 bash -c 'one "$@"' _

echo "$(date +%T) step 2"
for name in $(python3 "$decide" "$out" --candidates); do
  calls "$out/nets/$name.toml" step2 20 301 310 904 905 906 907
done | xargs -r -P "$jobs" -L 1 bash -c 'one "$@"' _
python3 "$decide" "$out"

# After the decision, deciding nothing (EXPERIMENTS.md: step 1's two best
# sets behave the same, since with pi = 10 theta makes no difference): the
# best set of step 1 that behaves differently, on step 2's material, in
# OUT/after (decide.py does not read it).
mkdir -p "$out/after"
calls "$out/nets/pi20-theta100-phi20-gamma140.toml" after 20 301 310 904 905 906 907 |
  xargs -r -P "$jobs" -L 1 bash -c 'one "$@"' _
echo "$(date +%T) done"
