"""The nine models of a dataset, in Table 3's order (`python -m train all`): each fitted in a process of
its own, `python -m train fit`, so that Lightning, SLURM or torchrun launch its ranks afresh; a model
whose bundle entry matches this config and dataset is skipped. Every model's inputs are checked
before the first one starts."""
from __future__ import annotations

import subprocess
import sys

from datagen.common.errors import ConfigError
from train.config import TrainConfig


def fit_argv(cfg: TrainConfig, model: str, data, out, trainer: dict | None = None, max_steps: int | None = None,
             audit: str | None = None) -> list[str]:
    """The command line of one model's fit in a process of its own (its launcher starts the ranks)."""
    cmd = [sys.executable, "-m", "train", "fit", "--config", str(cfg.path), "--model", model, "--data", str(data),
           "--out", str(out)]
    for key, value in (trainer or {}).items():
        if value is not None:
            cmd += [f"--trainer.{key}", str(value)]
    cmd += ["--max-steps", str(max_steps)] if max_steps is not None else []
    return cmd + (["--audit", f"{audit}/{model}"] if audit else [])


def fit_all(cfg: TrainConfig, data, out, models: list[str] | None = None, trainer: dict | None = None,
            max_steps: int | None = None, audit: str | None = None) -> int:
    """Train every model of the dataset (or those named) that its bundle entry does not already hold;
    returns 0, or the exit status of the first fit that failed."""
    from datagen.dataset.dataset import Dataset
    from train.bundle import read_bundle
    from train.fit import prepare
    names = [m["name"] for m in Dataset(data).info["models"]]
    unknown = [n for n in models or [] if n not in names]
    if unknown:
        raise ConfigError("--models", unknown, f"names of this dataset's models: {names}")
    todo = []
    for name in models or names:
        run = prepare(cfg, name, data, out, trainer, max_steps)
        entry = read_bundle(out).get(name)
        done = entry and entry["config_hash"] == run["identity"]["config_hash"] and \
            entry["dataset_id"] == run["identity"]["dataset_id"] and entry["steps"] >= run["steps"]
        status = "finished, skipped" if done else f"{run['steps']} steps to train"
        print(f"all: {name}: {status}", file=sys.stderr, flush=True)
        if not done:
            todo.append(name)
    for i, name in enumerate(todo):
        print(f"all: model {i + 1}/{len(todo)}: {name}", file=sys.stderr, flush=True)
        r = subprocess.run(fit_argv(cfg, name, data, out, trainer, max_steps, audit))
        if r.returncode:
            print(f"all: {name} failed (exit {r.returncode}); rerun the same command to resume it", file=sys.stderr)
            return r.returncode
    from train.plots import plot_learning_curves
    bundle = read_bundle(out)
    # an entry written before the growing batch trained at the config's batch_size
    done = [(n, bundle[n]["samples_per_epoch"] / bundle[n].get("batch_size", cfg.batch_size)) for n in names if n in bundle]
    figure = plot_learning_curves(out, done) if done else None
    print(f"all: {len(models or names)} models in {out}/models.json; learning curves: {figure}", file=sys.stderr)
    return 0
