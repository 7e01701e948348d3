"""`python -m datagen main --out out/tiny`: the project's main job at this stage.

Generates the tiny grid (configs/tiny.yaml) with its evaluation sets through Ray (a local Ray on
this machine's cores unless --address or RAY_ADDRESS names a cluster), verifies every shard against
the manifest, and prints the plan for the paper's grid (configs/paper.yaml). Rerunning it resumes.
"""
from __future__ import annotations


def add_arguments(p):
    p.add_argument("--out", default="out/tiny", help="output directory (default out/tiny)")
    p.add_argument("--config", default="tiny", help="grid to generate (default: configs/tiny.yaml)")
    p.add_argument("--plan", default="paper", help="grid to plan (default: configs/paper.yaml)")
    p.add_argument("--address", default=None, help="Ray cluster to join (default: RAY_ADDRESS, else a local Ray)")


def run(args) -> int:
    from .generate import generate
    from .grids import load_config
    from .plan import make_plan, report
    from .verify import verify
    config, paper = load_config(args.config), load_config(args.plan)  # both checked before any work
    make_plan(paper)
    generate(config, args.out, address=args.address)
    problems = verify(args.out)
    for path, problem in problems:
        print(f"BAD {path}: {problem}")
    if problems:
        return 1
    print(f"verify: every shard of {args.out} matches its manifest\n")
    print(report(make_plan(paper)))
    return 0
