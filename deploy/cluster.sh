#!/usr/bin/env bash
# Start a coordinator and N workers on this machine, each in its own
# process, and stop them cleanly.
#
#   deploy/cluster.sh start [--workers N] [--pin] [--listen ENDPOINT] [--dir DIR] [-- COORDINATOR FLAGS...]
#   deploy/cluster.sh wait  [--dir DIR]     wait for the run to finish; print its summary
#   deploy/cluster.sh stop  [--dir DIR]     stop every process started (SIGTERM; SIGKILL after 10 s)
#   deploy/cluster.sh status [--dir DIR]    which processes are up
#
# The coordinator listens on ENDPOINT (default tcp/127.0.0.1:7447); workers
# serve with --follow, so they stay for the next run until stopped; with
# --pin, worker K is kept on the K-th CPU this shell may use (round again
# past the last; `cambrain worker --cpus`), for a machine they have to
# themselves. Logs and process ids go to DIR (default cluster/):
# coordinator.log, worker-K.log, pids. Flags after `--` go to `cambrain
# coordinator` (e.g. --preset quick --out out/try, or --config
# deploy/secure/.../coordinator.json5). The binary is `cambrain` on the
# PATH, or $CAMBRAIN.
set -euo pipefail

usage() { sed -n '2,20p' "$0" | sed 's/^# \{0,1\}//'; exit "${1:-0}"; }
[ $# -ge 1 ] || usage 1
cmd=$1; shift
n=2; pin=0; listen=tcp/127.0.0.1:7447; dir=cluster; extra=()
while [ $# -gt 0 ]; do
    case "$1" in
        --workers) n=$2; shift 2 ;;
        --pin) pin=1; shift ;;
        --listen) listen=$2; shift 2 ;;
        --dir) dir=$2; shift 2 ;;
        --) shift; extra=("$@"); break ;;
        -h|--help) usage 0 ;;
        *) echo "cluster.sh: unknown argument $1 (see --help)" >&2; exit 1 ;;
    esac
done
bin=${CAMBRAIN:-cambrain}
connect=${listen/0.0.0.0/127.0.0.1}

alive() { kill -0 "$1" 2>/dev/null; }

case "$cmd" in
    start)
        mkdir -p "$dir"
        if [ -s "$dir/pids" ]; then
            while read -r _ pid; do
                if alive "$pid"; then echo "cluster.sh: $dir holds a running cluster (stop it first)" >&2; exit 1; fi
            done < "$dir/pids"
        fi
        : > "$dir/pids"
        "$bin" coordinator --listen "$listen" "${extra[@]+"${extra[@]}"}" > "$dir/coordinator.out" 2> "$dir/coordinator.log" &
        echo "coordinator $!" >> "$dir/pids"
        # The CPUs this shell may use, one a line (taskset's list expanded).
        cpus=()
        if [ "$pin" = 1 ]; then
            list=$(awk '/^Cpus_allowed_list/ { print $2 }' /proc/self/status 2>/dev/null || true)
            for part in ${list//,/ }; do
                cpus+=($(seq "${part%-*}" "${part#*-}"))
            done
            if [ ${#cpus[@]} = 0 ]; then
                echo "cluster.sh: --pin needs /proc/self/status (Linux) to list the CPUs; start without it" >&2
                exit 1
            fi
        fi
        for k in $(seq 1 "$n"); do
            cpu=()
            [ "$pin" = 1 ] && cpu=(--cpus "${cpus[$(( (k - 1) % ${#cpus[@]} ))]}")
            "$bin" worker --connect "$connect" --id "$(hostname -s 2>/dev/null || echo host)-$k" --threads 1 --follow \
                "${cpu[@]+"${cpu[@]}"}" > /dev/null 2> "$dir/worker-$k.log" &
            echo "worker-$k $!" >> "$dir/pids"
        done
        echo "started a coordinator on $listen and $n workers; logs in $dir/ (deploy/cluster.sh stop --dir $dir to stop)"
        ;;
    wait)
        pid=$(awk '$1 == "coordinator" { print $2 }' "$dir/pids")
        while alive "$pid"; do sleep 1; done
        cat "$dir/coordinator.out"
        ;;
    status)
        while read -r name pid; do
            if alive "$pid"; then echo "$name $pid up"; else echo "$name $pid down"; fi
        done < "$dir/pids"
        ;;
    stop)
        [ -f "$dir/pids" ] || { echo "cluster.sh: nothing started in $dir" >&2; exit 1; }
        # Workers first (SIGTERM: they stop cleanly), then the coordinator,
        # which keeps its checkpoint: start it again with --resume.
        for phase in worker coordinator; do
            while read -r name pid; do
                case "$name" in "$phase"*) alive "$pid" && kill -TERM "$pid" || true ;; esac
            done < "$dir/pids"
        done
        for _ in $(seq 1 50); do
            any=0
            while read -r _ pid; do alive "$pid" && any=1; done < "$dir/pids"
            [ "$any" = 0 ] && break
            sleep 0.2
        done
        while read -r name pid; do
            if alive "$pid"; then echo "cluster.sh: $name did not stop within 10 s; SIGKILL" >&2; kill -KILL "$pid" || true; fi
        done < "$dir/pids"
        : > "$dir/pids"
        echo "stopped"
        ;;
    *) usage 1 ;;
esac
