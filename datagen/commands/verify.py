"""`python -m datagen verify DIR`: check every shard of a dataset against its manifest
(datagen.dataset.verify); one line per bad shard, exit 1 if there is any."""
from __future__ import annotations

import sys


def add_arguments(p):
    p.add_argument("dir", help="dataset directory written by `python -m datagen generate`")
    p.add_argument("--jobs", type=int, default=None, help="processes (default: one per core)")


def run(args) -> int:
    from datagen.dataset.manifest import read_shards
    from datagen.dataset.verify import verify
    problems = verify(args.dir, args.jobs)
    for path, problem in problems:
        print(f"BAD {path}: {problem}")
    if problems:
        print(f"verify: {len(problems)} problem(s) in {args.dir}", file=sys.stderr)
        return 1
    n = read_shards(args.dir).num_rows
    print(f"verify: {n} shards OK in {args.dir}")
    return 0
