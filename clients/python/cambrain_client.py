#!/usr/bin/env python3
"""A small cambrain client in Python, over zenoh (eclipse-zenoh 1.10.2).

    python3 cambrain_client.py [--connect tcp/HOST:7447] [--config FILE] COMMAND

Commands:
    workers                 the live workers (their liveliness tokens)
    status                  every live run's latest progress, one JSON line each
    follow [--count N]      progress lines as they come (stop after N)
    artifact RUN MODULE     a finished module's artifact (JSON)

Install the package with `pip install eclipse-zenoh==1.10.2`. With --config
the file (JSON5, e.g. an observer's from deploy/secure/make-certs.sh) is
used, and --connect replaces its endpoints; multicast scouting is off unless
the file turns it on.
"""

import argparse
import json
import sys
import time

import zenoh


def session(args):
    if args.config:
        conf = zenoh.Config.from_file(args.config)
    else:
        conf = zenoh.Config()
        conf.insert_json5("scouting/multicast/enabled", "false")
    conf.insert_json5("mode", '"client"')
    if args.connect or not args.config:
        conf.insert_json5("connect/endpoints", json.dumps(args.connect or ["tcp/127.0.0.1:7447"]))
    return zenoh.open(conf)


def answers(s, key, timeout):
    """The replies to a query of `key`. A query that nobody answers is asked
    again every 0.2 s until `timeout` seconds have passed: a session that has
    just opened may not have heard of the coordinator's queryables yet, and
    zenoh sends a query only towards queryables it knows."""
    until = time.monotonic() + timeout
    while True:
        got = list(s.get(key, timeout=max(until - time.monotonic(), 0.1)))
        if got or time.monotonic() >= until:
            return got
        time.sleep(0.2)


def workers(s, args):
    found = []
    for reply in s.liveliness().get("cambrain/workers/*", timeout=args.timeout):
        if reply.ok is not None:
            found.append(str(reply.ok.key_expr).rsplit("/", 1)[-1])
    for w in sorted(found):
        print(w)
    return 0


def status(s, args):
    n = 0
    for reply in answers(s, "cambrain/*/status", args.timeout):
        if reply.ok is not None:
            print(json.dumps({"key": str(reply.ok.key_expr), "status": json.loads(reply.ok.payload.to_string())}))
            n += 1
    if n == 0:
        print("no coordinator answered", file=sys.stderr)
        return 1
    return 0


def follow(s, args):
    sub = s.declare_subscriber("cambrain/*/progress")
    seen = 0
    for sample in sub:
        print(sample.payload.to_string(), flush=True)
        seen += 1
        if args.count and seen >= args.count:
            break
    return 0


def artifact(s, args):
    got = answers(s, f"cambrain/{args.run}/artifact/{args.module}", args.timeout)
    for reply in got:
        if reply.ok is not None:
            print(reply.ok.payload.to_string())
            return 0
    for reply in got:
        print(f"error: {reply.err.payload.to_string()}", file=sys.stderr)
        return 1
    print(f"no coordinator of run {args.run} answered", file=sys.stderr)
    return 1


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("-e", "--connect", action="append", help="endpoint, e.g. tcp/10.0.0.5:7447 (repeatable)")
    p.add_argument("-c", "--config", help="a zenoh configuration file (JSON5)")
    p.add_argument("--timeout", type=float, default=10.0, help="seconds to wait for answers")
    sub = p.add_subparsers(dest="command", required=True)
    sub.add_parser("workers", help="the live workers")
    sub.add_parser("status", help="every live run's latest progress")
    f = sub.add_parser("follow", help="progress lines as they come")
    f.add_argument("--count", type=int, default=0, help="stop after this many lines")
    a = sub.add_parser("artifact", help="a finished module's artifact")
    a.add_argument("run")
    a.add_argument("module")
    args = p.parse_args()
    with session(args) as s:
        return {"workers": workers, "status": status, "follow": follow, "artifact": artifact}[args.command](s, args)


if __name__ == "__main__":
    sys.exit(main())
