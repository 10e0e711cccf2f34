#!/usr/bin/env bash
# The coordinator's resident memory over a long run: a coordinator and one
# worker on loopback run experiments/long-run.toml (10,000 generations of a
# small population); every 2 s this prints the seconds, the progress lines
# so far (one a generation) and the coordinator's VmRSS in KiB, then the
# samples after 100 and after 10,000 generations, and the peak.
#
#   experiments/coordinator-rss.sh [OUT]        (default OUT: out/rss)
#
# The binary is `cambrain` on the PATH, or $CAMBRAIN. Linux only (/proc).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
bin=${CAMBRAIN:-cambrain}
out=${1:-out/rss}
port=${PORT:-7461}
mkdir -p "$out"
rm -rf "$out/run"
"$bin" coordinator --listen "tcp/127.0.0.1:$port" --experiment "$here/long-run.toml" \
    --out "$out/run" >"$out/coordinator.log" 2>&1 &
coordinator=$!
"$bin" worker --connect "tcp/127.0.0.1:$port" --id rss --threads 1 >"$out/worker.log" 2>&1 &
worker=$!
trap 'kill "$worker" "$coordinator" 2>/dev/null || true' EXIT
echo "seconds,generations,vmrss_kib" | tee "$out/rss.csv"
start=$(date +%s)
while kill -0 "$coordinator" 2>/dev/null; do
    rss=$(awk '/^VmRSS:/ {print $2}' "/proc/$coordinator/status" 2>/dev/null || true)
    gens=0
    [ -f "$out/run/progress.jsonl" ] && gens=$(wc -l <"$out/run/progress.jsonl")
    [ -n "$rss" ] && echo "$(($(date +%s) - start)),$gens,$rss" | tee -a "$out/rss.csv"
    sleep 2
done
wait "$coordinator" || { echo "the coordinator failed: see $out/coordinator.log" >&2; exit 1; }
# The generation loop ends near 10,000 lines; the last samples are the end of
# the run (the other short stages, the report and its figures).
awk -F, 'NR > 1 && $2 >= 100 && !a {base = $0; a = 1}
    NR > 1 && $2 >= 9900 && !b {long = $0; b = 1}
    NR > 1 && $3 > peak {peak = $3}
    END {
    print "after 100 generations:     " base
    print "after 9,900 generations:   " long
    print "peak (run end included):   " peak " KiB" }' "$out/rss.csv"
