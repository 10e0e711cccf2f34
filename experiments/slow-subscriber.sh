#!/usr/bin/env bash
# What a subscriber that stops reading costs a run: the same small run on
# loopback (a coordinator and two worker processes; experiments/long-run.toml
# with 2,000 generations in each of its stages), once undisturbed and once
# with a zenoh client subscribed to `cambrain/**` whose
# callback never returns (its session stops reading its link) from the
# tenth generation on. Prints, for each, the mean and the longest time
# between progress lines after the tenth, and counts the links the
# coordinator closed because a message could not be queued.
#
#   experiments/slow-subscriber.sh [OUT]      (default OUT: out/slow-subscriber)
#
# Needs `cambrain` on the PATH (or $CAMBRAIN) and a Python with
# eclipse-zenoh 1.10.2 ($PYTHON, default python3).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
bin=${CAMBRAIN:-cambrain}
py=${PYTHON:-python3}
out=${1:-out/slow-subscriber}
port=${PORT:-7462}
ep=tcp/127.0.0.1:$port
mkdir -p "$out"
sed 's/^max_generations = .*/max_generations = 2000/' "$here/long-run.toml" >"$out/experiment.toml"
cat >"$out/stuck.py" <<'PY'
import sys, time, zenoh
c = zenoh.Config()
c.insert_json5("mode", '"client"')
c.insert_json5("connect/endpoints", f'["{sys.argv[1]}"]')
c.insert_json5("scouting/multicast/enabled", "false")
s = zenoh.open(c)
def stuck(sample):
    time.sleep(3600)  # never returns: the session stops reading its link
sub = s.declare_subscriber("cambrain/**", stuck)
time.sleep(3600)
PY
one() {
    local tag=$1 slow=$2 o="$out/$1" pids=() coordinator
    rm -rf "$o"; mkdir -p "$o"
    RUST_LOG=info "$bin" coordinator --listen "$ep" --experiment "$out/experiment.toml" --out "$o/run" >"$o/coordinator.log" 2>&1 &
    coordinator=$!
    for w in a b; do
        "$bin" worker --connect "$ep" --id "$w" --threads 1 >"$o/worker-$w.log" 2>&1 &
        pids+=($!)
    done
    if [ "$slow" = 1 ]; then
        until [ -f "$o/run/progress.jsonl" ] && [ "$(wc -l <"$o/run/progress.jsonl")" -ge 10 ]; do sleep 0.2; done
        "$py" "$out/stuck.py" "$ep" >"$o/stuck.log" 2>&1 &
        pids+=($!)
    fi
    wait "$coordinator"
    kill "${pids[@]}" 2>/dev/null || true
    wait 2>/dev/null || true
    "$py" - "$o/run/progress.jsonl" "$tag" "$(grep -c 'Closing transport' "$o/coordinator.log" || true)" <<'PY'
import json, statistics, sys
t = [json.loads(l)["elapsed_s"] for l in open(sys.argv[1])]
d = [b - a for a, b in zip(t, t[1:])][10:]
print(f"{sys.argv[2]:>12}: {len(t)} generations, after the tenth: mean {statistics.mean(d)*1e3:.1f} ms, "
      f"longest {max(d)*1e3:.0f} ms; links closed: {sys.argv[3]}")
PY
}
one undisturbed 0
one stuck 1
