"""`python -m oceanloc sweep`: a recipe sweep (oceanloc.sweep) over a verified dataset.

As the main job's screen does (oceanloc.console), the sweep's shows its own progress and table and
keeps known third-party noise (Lightning's banners, tips and notes of every fit) off it; all of it
is in OUT/sweep.log.
"""
from __future__ import annotations

import sys


def add_arguments(p):
    p.add_argument("--sweep", required=True, help="sweep file (configs/sweeps/mini.yaml) or a name in configs/sweeps/")
    p.add_argument("--data", required=True, help="verified dataset directory (python -m datagen generate, then verify)")
    p.add_argument("--out", required=True, help="sweep directory: OUT/configs/, OUT/<variant>/, OUT/sweep.csv, OUT/sweep.md")
    p.add_argument("--variants", nargs="+", default=None, metavar="NAME", help="only these variants (default: all)")
    p.add_argument("--mismatch", default=None, metavar="SUITE",
                   help="also score every model, and exhaustive MFP over DATA, on this mismatch suite (python -m datagen mismatch)")
    p.add_argument("--validation", default=None, metavar="SUITE",
                   help="the suite (python -m datagen mismatch) on whose in-prior factor the sweep file's `validated:` "
                        "variants choose their best checkpoint; not --mismatch's")
    p.add_argument("--max-steps", type=int, default=None, help="cap every variant's steps (default: its schedule's)")


LOG = "sweep.log"


def run(args) -> int:
    from oceanloc.console import Console
    from oceanloc.sweep import load_sweep, prepare_sweep, run_sweep
    job = prepare_sweep(load_sweep(args.sweep), args.data, args.out, args.max_steps, args.variants, args.mismatch,
                        args.validation)
    job.out.mkdir(parents=True, exist_ok=True)
    with Console(job.out / LOG, header=" ".join(["python -m oceanloc", *sys.argv[1:]])) as console:
        run_sweep(job)
    print((job.out / "sweep.md").read_text(), end="")
    print(f"sweep: {args.out}/sweep.csv, {args.out}/sweep.md; the full output, {console.hidden} third-party lines "
          f"included, is in {job.out / LOG}", file=sys.stderr)
    return 0
