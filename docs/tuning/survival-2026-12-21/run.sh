#!/usr/bin/env bash
# Maes's parameters chosen again, on training material only, with the
# modules of the default since 2026-12-20 (EXPERIMENTS.md section 3, "The
# parameters again, with today's modules": the procedure and its rule were
# written down before any of these runs).
#
#   bash docs/tuning/survival-2026-12-21/run.sh [OUT]   (OUT default: out/survival-tuning)
#
# 1. The modules of tuning runs 101 and 102 (`cambrain run --seed S --no-survive`).
# 2. Training survival arenas from seeds 2^63 + 901 ... 907 (top bit set:
#    the training seed space; the study's test arenas never come from it).
# 3. Step 1: 40 parameter sets (theta x pi x phi x gamma, delta 50), 10
#    seeds in each of arenas 901-903 with each run's modules (60 runs a set).
# 4. Step 2: the two best sets of step 1 other than the default, and the
#    default, 20 seeds in each of arenas 904-907 with each run's modules
#    (160 runs a set).
# Each survival-study call's JSON lines are kept in OUT; decide.py reads
# them and prints the tables and the decision. Nothing here reads a test arena.
set -eu
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../../.." && pwd)"
out="${1:-$root/out/survival-tuning}"
cambrain="${CAMBRAIN:-$root/target/release/cambrain}"
[ -x "$cambrain" ] || (cd "$root" && cargo build --release -p cambrain)
mkdir -p "$out/nets" "$out/step1" "$out/step2"

# shellcheck source=../survival-common.sh
. "$here/../survival-common.sh"
tuning_runs
training_arenas 901 902 903 904 905 906 907

study() { # network step arena seeds
  local name; name=$(basename "$1" .toml)
  for run in 101 102; do
    local f="$out/$2/$name-run$run-arena$3.jsonl"
    [ -f "$f" ] && continue
    "$cambrain" survival-study --modules "$out/run-$run/artifacts" --world "$out/arena-$3.world" \
      --network "$1" --seeds "$4" --jsonl "$f.part" >/dev/null
    mv "$f.part" "$f"
  done
}

echo "$(date +%T) step 1"
for theta in 45 60 70 85 100; do
  for pi in 10 20; do
    for phi in 20 40; do
      for gamma in 35 70; do
        n=$(net "pi$pi-theta$theta-phi$phi-gamma$gamma" "$pi" "$theta" "$phi" "$gamma" 50)
        for a in 901 902 903; do study "$n" step1 "$a" 10; done
      done
    done
  done
done

echo "$(date +%T) step 2"
for name in $(python3 "$here/decide.py" "$out" --candidates); do
  for a in 904 905 906 907; do study "$out/nets/$name.toml" step2 "$a" 20; done
done
python3 "$here/decide.py" "$out"
echo "$(date +%T) done"
