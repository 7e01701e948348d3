"""`python -m datagen mismatch --config mini --out DIR`: the mismatch suite's evaluation samples
(datagen.generation.mismatch.write_suite)."""
from __future__ import annotations


def add_arguments(p):
    from datagen.generation.mismatch import FACTORS
    p.add_argument("--config", required=True, help="the grid config whose training prior the suite departs from "
                   "(a path, or a name in configs/: paper, mini, tiny)")
    p.add_argument("--out", required=True, help="a new directory: suite.json and one <factor>.npz per factor")
    p.add_argument("--samples", type=int, default=2048, help="samples per factor (default 2048; rounded up to "
                   "whole environments of 32)")
    p.add_argument("--seed", type=int, default=2019, help="the draws' seed (default 2019)")
    p.add_argument("--factors", nargs="+", default=list(FACTORS), metavar="FACTOR",
                   help=f"which factors (default all: {' '.join(FACTORS)})")


def run(args) -> int:
    from datagen.generation.mismatch import write_suite
    suite = write_suite(args.config, args.out, args.samples, args.seed, tuple(args.factors))
    print(f"mismatch: {len(suite['factors'])} factors x {suite['samples_per_factor']} samples in {args.out}")
    return 0
