"""`python -m oceanloc run`: the main job (oceanloc.job) on the tiny grid by default (`make run`).

The screen shows the project's own progress and results; known third-party noise (oceanloc.console)
is kept off it, and everything the job and its processes print is in OUT/oceanloc.log.
"""
from __future__ import annotations

import sys
from pathlib import Path

LOG = "oceanloc.log"


def add_arguments(p):
    p.add_argument("--out", default="out/tiny", help="output directory (default out/tiny)")
    p.add_argument("--grid", default="tiny", help="grid config to generate (default: configs/tiny.yaml)")
    p.add_argument("--train-config", default="tiny", help="training config (default: configs/train/tiny.yaml)")
    p.add_argument("--plan", default="paper", help="grid to plan at the end (default: configs/paper.yaml)")
    p.add_argument("--address", default=None, help="Ray cluster to join (default: RAY_ADDRESS, else a local Ray)")
    p.add_argument("--max-steps", type=int, default=None, help="cap every model's steps (default: the config's)")
    p.add_argument("--focalize", type=int, default=1, metavar="N",
                   help="sea trial: focalized MFP on N pulses (default 1; about a minute each here)")
    p.add_argument("--suite-samples", type=int, default=64, metavar="N",
                   help="the mismatch suite's samples per factor (default 64; 4x N calibrate the temperatures)")


def run(args) -> int:
    from oceanloc.console import Console
    from oceanloc.job import prepare_job, run_job
    job = prepare_job(args.out, args.grid, args.train_config, args.plan, args.address, args.max_steps, args.focalize,
                      args.suite_samples)
    log = Path(args.out) / LOG
    log.parent.mkdir(parents=True, exist_ok=True)
    with Console(log, header=" ".join(["python -m oceanloc", *sys.argv[1:]])) as console:
        code = run_job(job)
    print(f"oceanloc: the full output, {console.hidden} third-party lines included, is in {log}", file=sys.stderr)
    return code
