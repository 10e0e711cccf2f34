#!/usr/bin/env bash
# Eight searches for Avoiding Obstacle, on sixteen fresh tuning seeds
# (EXPERIMENTS.md section 5, "Eight searches for Avoiding Obstacle": the
# procedure and its rule were written down before any of these runs).
#
#   bash docs/tuning/ao-runs8-359-374/run.sh [OUT]   (OUT default: out/ao-runs8-359-374)
#
# 1. For each tuning seed 359-374 in turn, the control
#    (experiments/variants/ao-runs4-bar.toml, paper.toml's module) and then
#    the variant (ao-runs8-bar.toml), by docs/tuning/screen.sh, which keeps
#    each seed's study row and champion in docs/tuning/NAME/ (UNTIL=HH:MM
#    stops before a seed after then; a later call goes on).
# 2. Until all 32 are kept it prints how many are, and nothing else.
# 3. Then both arms' champions on twenty tuning rooms, corridors and mazes
#    (`cambrain study --champions`, --arenas 20), survival on training
#    material (each seed's Avoiding Obstacle with each Following Light
#    champion kept in docs/tuning/fl-stall-runs4-bar for seeds 291-300, 10
#    survival seeds in each of the fresh training survival arenas 2^63 +
#    920 ... 923: 400 runs a module, 6,400 an arm), and decide.py prints
#    the tables and the decision.
set -eu
here="$(cd "$(dirname "$0")" && pwd)"
tuning="$here/.."
root="$(cd "$here/../../.." && pwd)"
out="${1:-$root/out/ao-runs8-359-374}"
cambrain="${CAMBRAIN:-$root/target/release/cambrain}"
[ -x "$cambrain" ] || (cd "$root" && cargo build --release -p cambrain)
export CAMBRAIN="$cambrain"
arms="ao-runs4-bar ao-runs8-bar"
seeds="$(seq 359 374)"
# shellcheck source=../survival-common.sh
. "$tuning/survival-common.sh"
# shellcheck disable=SC2086 # the seeds are words
screen_arms "$arms" $seeds
# shellcheck disable=SC2086
n=$(kept_runs "$arms" $seeds)
echo "kept: $n of 32 runs"
[ "$n" = 32 ] || exit 0
mkdir -p "$out"
for v in $arms; do
  { head -n 1 "$tuning/$v/seed-359.csv" # the kept rows under one header
    for s in $seeds; do tail -n +2 "$tuning/$v/seed-$s.csv"; done; } >"$tuning/$v-359-374.csv"
  [ -f "$out/wide-$v/study.csv" ] || "$cambrain" study --seeds 359-374 --material tuning --arenas 20 \
    --champions "$tuning/$v" --out "$out/wide-$v" >/dev/null 2>"$out/wide-$v.log"
done
ao_survival "$arms" 359 374 920 921 922 923
python3 "$here/decide.py" "$out" "$tuning/ao-runs4-bar-359-374.csv" "$tuning/ao-runs8-bar-359-374.csv"
