#!/usr/bin/env bash
# A paired test of a Following Light variant against its control on fresh
# tuning seeds, as EXPERIMENTS.md section 5 writes each one down (its rule
# first, then its runs).
#
#   bash docs/tuning/paired.sh CONTROL VARIANT FIRST LAST [SURVIVAL]
#
# 1. For each seed FIRST..LAST in turn, CONTROL and then VARIANT (both
#    experiments/variants/NAME.toml), each by docs/tuning/screen.sh, which
#    keeps each finished seed's row and champion in docs/tuning/NAME/: the
#    runs may span sessions and machines, and stop anywhere (UNTIL=HH:MM,
#    the next such time even past midnight, or a date: starts no seed after
#    then).
# 2. Until every seed of both is kept it prints how many are, and nothing
#    else: no row is read before the test is whole.
# 3. Then the tables: docs/tuning/NAME-FIRST-LAST.csv for both (the kept
#    rows one after another) compared by compare.py, and the survival
#    counts of both (docs/tuning/survival.sh, 160 runs a module, in
#    SURVIVAL_OUT, default out/survival-VARIANT-FIRST-LAST) compared by
#    survival_table.py. LABELS="A B" names the two survival columns
#    (default: control variant).
# SURVIVAL is survival.sh's: the folder of tuning runs 101 and 102 and
# arenas 904-907 (default out/surv), made there if missing.
set -eu
[ $# -ge 4 ] || { sed -n '2,22p' "$0" | sed 's/^# \{0,1\}//'; exit 2; }
control="$1" variant="$2" first="$3" last="$4"
tuning="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$tuning/../.." && pwd)"
surv="${5:-$root/out/surv}"
cambrain="${CAMBRAIN:-$root/target/release/cambrain}"
[ -x "$cambrain" ] || (cd "$root" && cargo build --release -p cambrain)
export CAMBRAIN="$cambrain"
read -r label_c label_v <<<"${LABELS:-control variant}"
# shellcheck source=survival-common.sh
. "$tuning/survival-common.sh"
# The kept rows of variant $1 for seeds first..last, as paths.
rows() { for s in $(seq "$first" "$last"); do echo "$tuning/$1/seed-$s.csv"; done; }
kept() { kept_runs "$1" $(seq "$first" "$last"); }
# shellcheck disable=SC2046 # the seeds are words
screen_arms "$control $variant" $(seq "$first" "$last")
n_control=$(kept "$control") n_variant=$(kept "$variant")
total=$((last - first + 1))
echo "kept: $n_control of $total $control seeds, $n_variant of $total $variant seeds"
[ "$n_control" = "$total" ] && [ "$n_variant" = "$total" ] || exit 0

for v in "$control" "$variant"; do
  mapfile -t files < <(rows "$v")
  cat "${files[@]}" >"$tuning/$v-$first-$last.csv"
done
python3 "$tuning/compare.py" "$tuning/$control-$first-$last.csv" "$tuning/$variant-$first-$last.csv"

SEEDS="$first-$last" bash "$tuning/survival.sh" "$surv" "${SURVIVAL_OUT:-$root/out/survival-$variant-$first-$last}" \
  "$label_c=$tuning/$control" "$label_v=$tuning/$variant"
