#!/usr/bin/env python3
"""Checks JSON documents against one of protocol/schemas/*.schema.json.

    python3 validate.py SCHEMA FILE...    (a .jsonl FILE is checked line by line)

Needs `pip install jsonschema`. Prints one line per document, exits 1 if any
fails.
"""

import json
import sys

import jsonschema


def main():
    schema = json.load(open(sys.argv[1]))
    jsonschema.Draft202012Validator.check_schema(schema)
    v = jsonschema.Draft202012Validator(schema)
    bad = 0
    for path in sys.argv[2:]:
        docs = []
        with open(path) as f:
            if path.endswith(".jsonl"):
                docs = [(f"{path}:{i + 1}", json.loads(l)) for i, l in enumerate(f) if l.strip()]
            else:
                docs = [(path, json.load(f))]
        for where, doc in docs:
            errors = sorted(v.iter_errors(doc), key=lambda e: list(e.path))
            for e in errors:
                print(f"{where}: {'/'.join(map(str, e.path)) or '(top)'}: {e.message}")
            bad += bool(errors)
            if not errors:
                print(f"{where}: ok")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
