"""`python -m datagen read DIR --model NAME`: print samples of a dataset (datagen.dataset.dataset), or an
evaluation set's (--eval); `--batches N` times the batched training stream (datagen.dataset.stream)."""
from __future__ import annotations

import time

from datagen.common.errors import ConfigError
from datagen.dataset.dataset import ERRORS


def add_arguments(p):
    p.add_argument("dir", help="dataset directory written by `python -m datagen generate`")
    p.add_argument("--errors", choices=ERRORS, default="raise",
                   help="on a bad shard: stop (raise, the default) or skip the rest of it and count it")
    p.add_argument("--model", default=None, help="read only what this model uses (a name of Table 3)")
    p.add_argument("--eval", default=None, metavar="SET",
                   help="read an evaluation set instead (validation, case1, ..., case3-snr10)")
    p.add_argument("--limit", type=int, default=10, help="samples to print (default 10)")
    p.add_argument("--batches", type=int, default=0, metavar="N",
                   help="instead: time N shuffled batches of --batch-size for --model and print the rate")
    p.add_argument("--batch-size", type=int, default=384)


def run(args) -> int:
    from datagen.dataset.dataset import Dataset
    from datagen.dataset.stream import batches
    ds = Dataset(args.dir, errors=args.errors)
    if args.batches:
        if args.model is None:
            raise ConfigError("--model", None, f"a model for --batches, one of {list(ds.models)}")
        t0, n = time.perf_counter(), 0
        for i, b in enumerate(batches(ds, args.model, args.batch_size)):
            n += len(b.label)
            if i + 1 == args.batches:
                break
        dt = time.perf_counter() - t0
        print(f"read: {n:,} samples in {n // args.batch_size} batches in {dt:.2f} s: {n / dt:,.0f} samples/s")
        return 0
    records = ds.eval_records(args.eval) if args.eval else None
    for i, s in enumerate(ds.samples(args.model, records=records)):
        if i == args.limit:
            break
        head = " ".join(f"{v:.3f}" for v in s.features[:6])
        print(f"env {s.env:>6}  range {s.range_m / 1e3:6.2f} km  depth {s.depth_m:4.0f} m  class {s.label:>3}  "
              f"features [{head} ...] ({len(s.features)})")
    return 0
