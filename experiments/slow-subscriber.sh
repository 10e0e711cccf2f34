#!/usr/bin/env bash
# What a subscriber that stops reading costs a run: the same small run on
# loopback (a coordinator and two worker processes; experiments/long-run.toml
# with 2,000 generations in each of its stages), once undisturbed and once
# with a zenoh client subscribed to `cambrain/**` whose
# callback never returns (its session stops reading its link) from the
# tenth generation on; and a third time with that subscriber and, from the
# tenth generation on, 10,000 ready messages of made-up workers that hold
# no liveliness token (a zenoh client puts them as fast as it can). Prints,
# for each, the mean and the longest time between progress lines after the
# tenth, the ratio of the mean to the undisturbed run's, the links the
# coordinator closed because a message could not be queued, and its VmRSS
# at the tenth generation and at the last.
#
#   experiments/slow-subscriber.sh [OUT]      (default OUT: out/slow-subscriber)
#
# The ready messages name the evaluator version $EVALUATOR (default
# cambrain-eval/4, the current one: see EVALUATOR_VERSION in eval/src/lib.rs),
# so the coordinator refuses them for want of a token, not for their version.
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
cat >"$out/flood.py" <<'PY'
# 10,000 ready messages from made-up workers with no liveliness token, on
# run sys.argv[2]; the envelope is the protocol's (postcard): version 1,
# variant 0 (Ready), then worker id, capacity and evaluator version.
import sys, zenoh
def varint(n):
    out = bytearray()
    while True:
        b = n & 0x7F
        n >>= 7
        out.append(b | (0x80 if n else 0))
        if not n:
            return bytes(out)
def text(t):
    b = t.encode()
    return varint(len(b)) + b
c = zenoh.Config()
c.insert_json5("mode", '"client"')
c.insert_json5("connect/endpoints", f'["{sys.argv[1]}"]')
c.insert_json5("scouting/multicast/enabled", "false")
s = zenoh.open(c)
for k in range(10000):
    wid = f"fake{k}"
    s.put(f"cambrain/{sys.argv[2]}/ready/{wid}", varint(1) + varint(0) + text(wid) + varint(2) + text(sys.argv[3]))
s.close()
print("sent 10000")
PY
rss() { awk '/^VmRSS:/ {print $2}' "/proc/$1/status" 2>/dev/null || echo 0; }
one() {
    local tag=$1 slow=$2 o="$out/$1" pids=() coordinator rss10=0
    rm -rf "$o"; mkdir -p "$o"
    RUST_LOG=info "$bin" coordinator --listen "$ep" --experiment "$out/experiment.toml" --out "$o/run" >"$o/coordinator.log" 2>&1 &
    coordinator=$!
    for w in a b; do
        "$bin" worker --connect "$ep" --id "$w" --threads 1 >"$o/worker-$w.log" 2>&1 &
        pids+=($!)
    done
    until [ -f "$o/run/progress.jsonl" ] && [ "$(wc -l <"$o/run/progress.jsonl")" -ge 10 ]; do sleep 0.2; done
    rss10=$(rss "$coordinator")
    if [ "$slow" -ge 1 ]; then
        "$py" "$out/stuck.py" "$ep" >"$o/stuck.log" 2>&1 &
        pids+=($!)
    fi
    if [ "$slow" -ge 2 ]; then
        run=$("$py" -c 'import json,sys; print(json.loads(open(sys.argv[1]).readline())["run"])' "$o/run/progress.jsonl")
        "$py" "$out/flood.py" "$ep" "$run" "${EVALUATOR:-cambrain-eval/4}" >"$o/flood.log" 2>&1 &
        pids+=($!)
    fi
    # The coordinator's VmRSS just before it ends: sampled until then.
    local last=0 now
    while kill -0 "$coordinator" 2>/dev/null; do
        now=$(rss "$coordinator")
        [ "$now" != 0 ] && [ -n "$now" ] && last=$now
        sleep 0.5
    done
    wait "$coordinator" || true
    kill "${pids[@]}" 2>/dev/null || true
    wait 2>/dev/null || true
    "$py" - "$o/run/progress.jsonl" "$tag" "$(grep -c 'Closing transport' "$o/coordinator.log" || true)" \
        "$rss10" "$last" "$out/undisturbed/mean_ms" <<'PY'
import json, os, statistics, sys
t = [json.loads(l)["elapsed_s"] for l in open(sys.argv[1])]
last = json.loads(open(sys.argv[1]).readlines()[-1])
d = [b - a for a, b in zip(t, t[1:])][10:]
# The flood lasts a few seconds: the 200 generations after the tenth hold
# it, and are reported apart from the whole run.
mean, first = statistics.mean(d) * 1e3, statistics.mean(d[:200]) * 1e3
base = (0, 0)
if os.path.exists(sys.argv[6]):
    base = tuple(map(float, open(sys.argv[6]).read().split()))
if sys.argv[2] == "undisturbed":
    open(sys.argv[6], "w").write(f"{mean} {first}")
    base = (mean, first)
print(f"{sys.argv[2]:>12}: {len(t)} generations, after the tenth: mean {mean:.1f} ms "
      f"({mean / base[0]:.2f}x undisturbed), the 200 after the tenth {first:.1f} ms ({first / base[1]:.2f}x), "
      f"longest {max(d)*1e3:.0f} ms; links closed: {sys.argv[3]}; "
      f"VmRSS {int(sys.argv[4])/1024:.1f} MiB at the tenth, {int(sys.argv[5])/1024:.1f} MiB at the end; "
      f"refused: {last.get('rejected_by_reason', {})}")
PY
}
one undisturbed 0
one stuck 1
one stuck+ready-flood 2
