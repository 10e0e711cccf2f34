#!/usr/bin/env bash
# The stall input's test on training survival over seventy fresh tuning
# seeds, 141-210 (EXPERIMENTS.md section 5, "The stall input on seventy
# fresh seeds": the procedure and its rule, written down before any of
# these runs).
#
#   bash docs/tuning/stall-141-210/run.sh [SURVIVAL]   (SURVIVAL default: out/surv)
#
# 1. For each seed in turn, the control (fl-mut001-sides, paper.toml's
#    Following Light) and then the variant (fl-sides-stall), each by
#    docs/tuning/screen.sh, which keeps each finished seed's row and
#    champion in docs/tuning/VARIANT/: the runs may span sessions and
#    machines, and stop anywhere (UNTIL=HH:MM, the next such time even past
#    midnight, or a date: starts no seed after then).
# 2. Until all 140 are kept it prints how many are, and nothing else.
# 3. Then the tables: docs/tuning/{fl-mut001-sides,fl-sides-stall}-141-210.csv
#    (the kept rows one after another) compared by compare.py, and the
#    survival counts of both (docs/tuning/survival.sh, 160 runs a module)
#    compared by survival_table.py.
# SURVIVAL is survival.sh's: the folder of tuning runs 101 and 102 and
# arenas 904-907, made there if missing.
set -eu
here="$(cd "$(dirname "$0")" && pwd)"
tuning="$(cd "$here/.." && pwd)"
root="$(cd "$tuning/../.." && pwd)"
surv="${1:-$root/out/surv}"
cambrain="${CAMBRAIN:-$root/target/release/cambrain}"
[ -x "$cambrain" ] || (cd "$root" && cargo build --release -p cambrain)
export CAMBRAIN="$cambrain"
first=141 last=210
# UNTIL: a time of day (HH:MM, the next one to come: after midnight if it
# has passed today) or any date that date -d reads.
until=""
if [ -n "${UNTIL:-}" ]; then
  until=$(date -d "$UNTIL" +%s)
  if [[ "$UNTIL" =~ ^[0-9]{1,2}:[0-9]{2}$ ]] && [ "$until" -le "$(date +%s)" ]; then
    until=$((until + 86400))
  fi
fi

# The kept rows of variant $1 for seeds first..last, as paths.
rows() { for s in $(seq "$first" "$last"); do echo "$tuning/$1/seed-$s.csv"; done; }
kept() { local n=0 f; while read -r f; do [ -f "$f" ] && n=$((n + 1)); done < <(rows "$1"); echo "$n"; }
for seed in $(seq "$first" "$last"); do
  for variant in fl-mut001-sides fl-sides-stall; do
    [ -f "$tuning/$variant/seed-$seed.csv" ] && continue
    if [ -n "$until" ] && [ "$(date +%s)" -ge "$until" ]; then
      echo "$(date +%T) stopping before $variant seed $seed (UNTIL=$UNTIL)"
      break 2
    fi
    bash "$tuning/screen.sh" "$variant" "$seed" "$seed" >/dev/null
  done
done
n_control=$(kept fl-mut001-sides) n_stall=$(kept fl-sides-stall)
total=$((last - first + 1))
echo "kept: $n_control of $total control seeds, $n_stall of $total stall seeds"
[ "$n_control" = "$total" ] && [ "$n_stall" = "$total" ] || exit 0

for variant in fl-mut001-sides fl-sides-stall; do
  mapfile -t files < <(rows "$variant")
  cat "${files[@]}" >"$tuning/$variant-$first-$last.csv"
done
python3 "$tuning/compare.py" "$tuning/fl-mut001-sides-$first-$last.csv" "$tuning/fl-sides-stall-$first-$last.csv"

SEEDS="$first-$last" bash "$tuning/survival.sh" "$surv" "$root/out/survival-stall-$first-$last" \
  sides="$tuning/fl-mut001-sides" stall="$tuning/fl-sides-stall"
