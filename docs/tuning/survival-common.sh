# Shared by the survival tunings' run.sh files (sourced, not run): the
# Avoiding Obstacle tuning runs, the training survival arenas and the
# network files of a parameter grid. Each needs $cambrain, $out and $root.

# The time after which no seed starts, from UNTIL (a time of day HH:MM,
# the next one to come: after midnight if it has passed today, or any date
# that date -d reads), into $until (empty: none).
until_of() {
  until=""
  if [ -n "${UNTIL:-}" ]; then
    until=$(date -d "$UNTIL" +%s)
    if [[ "$UNTIL" =~ ^[0-9]{1,2}:[0-9]{2}$ ]] && [ "$until" -le "$(date +%s)" ]; then
      until=$((until + 86400))
    fi
  fi
}

# For each seed in turn, each arm not yet kept in $tuning/ARM/seed-S.csv by
# screen.sh, in the order given; none starts after UNTIL.
screen_arms() { # "ARMS" SEED...
  local arms="$1" seed v
  shift
  until_of
  for seed in "$@"; do
    for v in $arms; do
      [ -f "$tuning/$v/seed-$seed.csv" ] && continue
      if [ -n "$until" ] && [ "$(date +%s)" -ge "$until" ]; then
        echo "$(date +%T) stopping before $v seed $seed (UNTIL=$UNTIL)"
        return 0
      fi
      bash "$tuning/screen.sh" "$v" "$seed" "$seed" >/dev/null
    done
  done
}

# How many of the arms' seeds are kept.
kept_runs() { # "ARMS" SEED...
  local arms="$1" n=0 v s
  shift
  for v in $arms; do for s in "$@"; do [ -f "$tuning/$v/seed-$s.csv" ] && n=$((n + 1)); done; done
  echo "$n"
}

# Tuning runs 101 and 102 in $out/run-N (`cambrain run --seed N --no-survive`),
# made if missing.
tuning_runs() {
  for run in 101 102; do
    if [ ! -d "$out/run-$run/artifacts" ]; then
      echo "$(date +%T) tuning run $run"
      "$cambrain" run --seed "$run" --no-survive --out "$out/run-$run" >"$out/run-$run.log" 2>&1
    fi
  done
}

# Training survival arenas $out/arena-K.world from seeds 2^63 + K (top bit
# set: the training seed space; the study's test arenas never come from it).
training_arenas() { # K...
  local k seed
  for k in "$@"; do
    seed=$(python3 -c "print(2**63 + $k)")
    [ -f "$out/arena-$k.world" ] || "$cambrain" world generate --kind survival --seed "$seed" --out "$out/arena-$k.world" >/dev/null
  done
}

# A network file: the default's nodes with the given parameters.
net() { # name pi theta phi gamma delta
  local f="$out/nets/$1.toml"
  sed -n '/^\[params\]/q;p' "$root/action/networks/paper.toml" >"$f"
  printf '[params]\npi = %s\ntheta = %s\nphi = %s\ngamma = %s\ndelta = %s\n' "$2" "$3" "$4" "$5" "$6" >>"$f"
  echo "$f"
}

# A folder $out/modules/fl<S>ao<RUN> for each Following Light champion kept
# in KEPT/seed-S (S = FIRST..LAST) with the Avoiding Obstacle module of
# each of tuning runs 101 and 102 (tuning_runs first).
module_pairs() { # KEPT FIRST LAST
  local s ao d
  for s in $(seq "$2" "$3"); do
    for ao in 101 102; do
      d="$out/modules/fl${s}ao$ao"
      [ -d "$d" ] && continue
      mkdir -p "$d.part"
      cp "$out"/run-$ao/artifacts/avoid_obstacle-*.json "$d.part/"
      cp "$1"/seed-$s/artifacts/follow_light-*.json "$d.part/"
      mv "$d.part" "$d"
    done
  done
}

# Survival of Avoiding Obstacle champions on training material: a folder
# $out/modules/ARM-aoS-flF for each arm's champion kept in
# $tuning/ARM/seed-S (S = FIRST..LAST) with each Following Light champion
# of docs/tuning/fl-stall-runs4-bar/seed-F (F = 291..300), then
# `survival-study` (10 seeds, 5000 steps) of each in each training arena
# $out/arena-K.world (made here), as $out/runs/ARM-aoS-flF-arenaK.jsonl;
# JOBS (default 2) at a time. Needs $tuning too.
ao_survival() { # "ARMS" FIRST LAST K...
  local arms="$1" first="$2" last="$3" v s fl d m a
  shift 3
  mkdir -p "$out/modules" "$out/runs"
  training_arenas "$@"
  for v in $arms; do
    for s in $(seq "$first" "$last"); do
      for fl in $(seq 291 300); do
        d="$out/modules/$v-ao$s-fl$fl"
        [ -d "$d" ] && continue
        mkdir -p "$d.part"
        cp "$tuning/$v/seed-$s"/artifacts/avoid_obstacle-*.json "$d.part/"
        cp "$tuning/fl-stall-runs4-bar/seed-$fl"/artifacts/follow_light-*.json "$d.part/"
        mv "$d.part" "$d"
      done
    done
  done
  one() { # modules arena
    local f="$OUT/runs/$1-arena$2.jsonl"
    [ -f "$f" ] && return 0
    "$CAMBRAIN" survival-study --modules "$OUT/modules/$1" --world "$OUT/arena-$2.world" \
      --steps 5000 --seeds 10 --jsonl "$f.part" >/dev/null
    mv "$f.part" "$f"
  }
  export -f one
  export OUT="$out" CAMBRAIN="$cambrain"
  for m in $(cd "$out/modules" && ls); do
    for a in "$@"; do echo "$m $a"; done
  done | xargs -r -P "${JOBS:-2}" -L 1 bash -c 'one "$@"' _
}
