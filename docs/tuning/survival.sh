#!/usr/bin/env bash
# Survival with the Following Light modules of screens: a report beside a
# screen (EXPERIMENTS.md section 5), deciding nothing. Training material
# only.
#
#   bash docs/tuning/survival.sh SURVIVAL OUT LABEL=FOLDER ...
#
# Each FOLDER holds a screen's run folders seed-N for the run seeds (as
# docs/tuning/screen.sh makes them, by default out/VARIANT, or the champions
# it keeps in docs/tuning/VARIANT, on any machine); LABEL names its
# column (letters and digits). SURVIVAL is the folder of
# docs/tuning/survival-2026-12-21/run.sh (its tuning runs 101 and 102 and
# its arenas 904-907); what it lacks is made here. Each Following Light
# module is paired with the Avoiding Obstacle module of each of runs 101
# and 102, and the default network runs 20 seeds in each of arenas
# 904-907: 160 runs a module. A finished file in OUT is not run again.
# survival_table.py then prints the counts, each column against the first.
# SEEDS=FIRST-LAST takes other run seeds than 101-110.
set -eu
[ $# -ge 3 ] || { sed -n '2,18p' "$0" | sed 's/^# \{0,1\}//'; exit 2; }
seeds="${SEEDS:-101-110}"
first="${seeds%-*}" last="${seeds#*-}"
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
surv="$1" out="$2"
shift 2
cambrain="${CAMBRAIN:-$root/target/release/cambrain}"
[ -x "$cambrain" ] || (cd "$root" && cargo build --release -p cambrain)
mkdir -p "$out" "$surv"
# shellcheck source=survival-common.sh
. "$here/survival-common.sh"
out="$surv" tuning_runs
out="$surv" training_arenas 904 905 906 907
labels=()
for pair in "$@"; do
  v="${pair%%=*}" src="${pair#*=}"
  [[ "$v" =~ ^[A-Za-z0-9]+$ ]] || { echo "label $v: letters and digits only" >&2; exit 2; }
  labels+=("$v")
  for s in $(seq "$first" "$last"); do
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
python3 "$here/survival_table.py" "$out" "${labels[@]}"
