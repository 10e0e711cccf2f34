#!/usr/bin/env bash
# Avoiding Obstacle's inputs by side, on sixteen fresh tuning seeds
# (EXPERIMENTS.md section 3, "Avoiding Obstacle's inputs by side": the
# procedure and its rule were written down before any of these runs).
#
#   bash docs/tuning/ao-by-side-311-326/run.sh [OUT]   (OUT default: out/ao-by-side-311-326)
#
# 1. For each tuning seed 311-326 in turn, the control
#    (experiments/variants/ao-cautious.toml, paper.toml's module) and then
#    the variant (ao-by-side.toml), by docs/tuning/screen.sh, which keeps
#    each seed's study row and champion in docs/tuning/NAME/ (UNTIL=HH:MM
#    stops before a seed after then; a later call goes on).
# 2. Until all 32 are kept it prints how many are, and nothing else.
# 3. Then survival on training material: each seed's Avoiding Obstacle
#    with each Following Light champion kept in docs/tuning/fl-stall-runs4-bar
#    for seeds 291-300, 10 survival seeds in each of the fresh training
#    survival arenas 2^63 + 912 ... 915 (400 runs a module, 6,400 an arm),
#    and decide.py prints the tables and the decision, and the sides each
#    champion turns to in one traced run.
set -eu
here="$(cd "$(dirname "$0")" && pwd)"
tuning="$here/.."
root="$(cd "$here/../../.." && pwd)"
out="${1:-$root/out/ao-by-side-311-326}"
cambrain="${CAMBRAIN:-$root/target/release/cambrain}"
[ -x "$cambrain" ] || (cd "$root" && cargo build --release -p cambrain)
export CAMBRAIN="$cambrain"
arms="ao-cautious ao-by-side"
until=""
if [ -n "${UNTIL:-}" ]; then
  until=$(date -d "$UNTIL" +%s)
  if [[ "$UNTIL" =~ ^[0-9]{1,2}:[0-9]{2}$ ]] && [ "$until" -le "$(date +%s)" ]; then
    until=$((until + 86400))
  fi
fi
for seed in $(seq 311 326); do
  for v in $arms; do
    [ -f "$tuning/$v/seed-$seed.csv" ] && continue
    if [ -n "$until" ] && [ "$(date +%s)" -ge "$until" ]; then
      echo "$(date +%T) stopping before $v seed $seed (UNTIL=$UNTIL)"
      break 2
    fi
    bash "$tuning/screen.sh" "$v" "$seed" "$seed" >/dev/null
  done
done
n=0
for v in $arms; do for s in $(seq 311 326); do [ -f "$tuning/$v/seed-$s.csv" ] && n=$((n + 1)); done; done
echo "kept: $n of 32 runs"
[ "$n" = 32 ] || exit 0
for v in $arms; do # the kept rows under one header
  { head -n 1 "$tuning/$v/seed-311.csv"
    for s in $(seq 311 326); do tail -n +2 "$tuning/$v/seed-$s.csv"; done; } >"$tuning/$v-311-326.csv"
done
# shellcheck source=../survival-common.sh
. "$tuning/survival-common.sh"
ao_survival "$arms" 311 326 912 913 914 915
# The sides each champion turns to (reported, deciding nothing): one traced
# run of it with Following Light 291 in arena 912.
for m in $(cd "$out/modules" && ls | grep -- '-fl291$'); do
  [ -f "$out/turns/$m/trace.csv" ] || "$cambrain" survive --modules "$out/modules/$m" \
    --world "$out/arena-912.world" --steps 5000 --seed 1 --out "$out/turns/$m" >/dev/null
done
python3 "$here/decide.py" "$out" "$tuning/ao-cautious-311-326.csv" "$tuning/ao-by-side-311-326.csv"
