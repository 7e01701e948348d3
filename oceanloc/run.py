"""`python -m oceanloc run`: the system in miniature (embedded defaults: the tiny grid, local Ray, CPU).

    OUT/data/    the dataset: the grid's shards and evaluation sets through Ray (datagen generate), verified
    OUT/runs/    the nine models trained on it (train all) and their bundle, OUT/runs/models.json,
                 calibrated on the validation set (infer calibrate)
    OUT/report/  the paper's evaluations (infer evaluate): metrics.json, README.md, the figures, with the
                 exhaustive matched-field baseline beside the networks (--baseline mfp)
    OUT/trial/   the synthetic sea trial (infer trial): trial.wav through the front end, the cascade and
                 the MFP baselines (exhaustive; focalized on --focalize pulses), Figs. 12 and 13

then prints the models, where the report is, and the plan of the paper's grid. Every config is checked before any work;
rerunning resumes every stage (intact shards and finished models are kept; the report and the trial are
remade only when the bundle, the dataset or --focalize changed: OUT/*/stamp.json). `make run` runs this.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path


def add_arguments(p):
    p.add_argument("--out", default="out/tiny", help="output directory (default out/tiny)")
    p.add_argument("--grid", default="tiny", help="grid config to generate (default: configs/tiny.yaml)")
    p.add_argument("--train-config", default="tiny", help="training config (default: configs/train/tiny.yaml)")
    p.add_argument("--plan", default="paper", help="grid to plan at the end (default: configs/paper.yaml)")
    p.add_argument("--address", default=None, help="Ray cluster to join (default: RAY_ADDRESS, else a local Ray)")
    p.add_argument("--max-steps", type=int, default=None, help="cap every model's steps (default: the config's)")
    p.add_argument("--focalize", type=int, default=1, metavar="N",
                   help="sea trial: focalized MFP on N pulses (default 1; about a minute each here)")


def run(args) -> int:
    from datagen.errors import ConfigError
    from datagen.generate import generate
    from datagen.grids import load_config
    from datagen.plan import make_plan, report
    from datagen.verify import verify
    from train import all as train_all
    from train.config import load_train_config
    config, paper = load_config(args.grid), load_config(args.plan)  # every config checked before any work
    make_plan(paper)
    load_train_config(args.train_config)
    if args.max_steps is not None and args.max_steps < 1:
        raise ConfigError("--max-steps", args.max_steps, "an integer >= 1")
    if args.focalize < 0:
        raise ConfigError("--focalize", args.focalize, "an integer >= 0 (pulses)")
    out = Path(args.out)
    data, runs = out / "data", out / "runs"
    generate(config, data, address=args.address)
    problems = verify(data)
    for path, problem in problems:
        print(f"BAD {path}: {problem}")
    if problems:
        return 1
    print(f"verify: every shard of {data} matches its manifest", file=sys.stderr)
    trainer = {f"trainer_{k}": None for k in ("accelerator", "devices", "num_nodes", "strategy", "precision")}
    code = train_all.run(argparse.Namespace(config=args.train_config, data=str(data), out=str(runs), models=None,
                                            max_steps=args.max_steps, audit=None, **trainer))
    if code:
        return code
    from infer import calibrate, trial
    from infer.evaluate import evaluate
    from train import summary
    calibrate.run(argparse.Namespace(models=str(runs), data=str(data)))
    stamp = {"bundle": _sha256(runs / "models.json"), "data": _sha256(data / "dataset.json"), "focalize": args.focalize}
    if _stale(out / "report", stamp):
        evaluate(runs, data, out / "report", baseline="mfp", focalize_n=0)
        _stamp(out / "report", stamp)
    if _stale(out / "trial", stamp):
        trial.run(argparse.Namespace(models=str(runs), out=str(out / "trial"), seed=trial.SEED, pulses=trial.PULSES,
                                     interval_s=trial.INTERVAL_S, snr_near=trial.SNR_DB[0], snr_far=trial.SNR_DB[1],
                                     backend="torch", baseline="mfp", data=str(data), focalize=args.focalize))
        _stamp(out / "trial", stamp)
    summary.run(argparse.Namespace(config=args.train_config, data=str(data), grid=args.grid))
    print(f"\nmodels: {runs / 'models.json'}; loss curves (Fig. 6): {runs}/<model>/loss.png")
    print(f"report: {out / 'report' / 'README.md'} (metrics.json, fig7_step1.png, fig8_step2.png, fig9_spectrum.png, "
          f"fig10_snr.png, fig13_errors.png)")
    print(f"sea trial: {out / 'trial' / 'README.md'} (trial.wav, fig12_trial.png, fig13_trial.png)\n")
    print(report(make_plan(paper)))
    return 0


def _sha256(path: Path) -> str:
    import hashlib
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _stale(folder: Path, stamp: dict) -> bool:
    """True when folder must be (re)made: its stamp is not this bundle's, data's and settings'."""
    import json
    try:
        if json.loads((folder / "stamp.json").read_text()) == stamp:
            print(f"{folder.name}: up to date for this bundle and data, kept", file=sys.stderr)
            return False
    except (OSError, ValueError):
        pass
    return True


def _stamp(folder: Path, stamp: dict):
    import json
    (folder / "stamp.json").write_text(json.dumps(stamp) + "\n")
