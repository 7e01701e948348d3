"""Fig. 6: training and validation loss (Eq. 12) against epochs, from a run's CSV logs (every attempt of it)."""
from __future__ import annotations

import csv
import re
from pathlib import Path

import numpy as np

ATTEMPT = re.compile(r"^metrics-attempt(\d+)-to(\d+)\.csv$")


def attempt_logs(run_dir) -> list[tuple[Path, float]]:
    """The CSV logs of every attempt of a run, oldest first, each with the step its rows are valid
    below: metrics-attempt<N>-to<STEP>.csv (a later attempt resumed at STEP and trained again from
    there), then this attempt's metrics.csv."""
    logs = Path(run_dir) / "logs"
    earlier = sorted((int(m[1]), p, float(m[2])) for p in logs.glob("metrics-attempt*.csv")
                     if (m := ATTEMPT.match(p.name)))
    current = [(logs / "metrics.csv", float("inf"))] * (logs / "metrics.csv").is_file()
    return [(p, upto) for _, p, upto in earlier] + current


def read_metrics(run_dir) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """metric -> (steps, values) over every attempt of the run: each attempt's rows below the step the
    next one resumed from (what a killed attempt logged past its last checkpoint was trained again)."""
    out: dict[str, list] = {}
    for log, upto in attempt_logs(run_dir):
        with open(log) as f:
            for row in csv.DictReader(f):
                step = int(row["step"])
                for key, v in row.items():
                    if key != "step" and v not in ("", None) and step < upto:
                        out.setdefault(key, []).append((step, float(v)))
    return {k: tuple(np.array(c) for c in zip(*sorted(dict(v).items()))) for k, v in out.items()}


def _panel(ax, run_dir, steps_per_epoch: float, size: int = 10) -> None:
    """Fig. 6 on one axis: training loss (mean per 1% of the run) and validation loss against epochs."""
    m = read_metrics(run_dir)
    if "train_loss" in m:
        s, v = m["train_loss"]
        width = max(1, len(s) // 100)
        k = len(s) // width * width
        ax.plot(s[:k].reshape(-1, width).mean(1) / steps_per_epoch, v[:k].reshape(-1, width).mean(1),
                color="tab:blue", lw=1, label="training")
    if "val_loss" in m:
        s, v = m["val_loss"]
        ax.plot(s / steps_per_epoch, v, "o-", color="tab:red", ms=2, lw=1, label="validation")
    ax.set_xlabel("epoch", fontsize=size)
    ax.set_ylabel("cross-entropy loss (Eq. 12)", fontsize=size)
    ax.tick_params(labelsize=size - 1)
    ax.grid(alpha=0.3)


def plot_losses(run_dir, name: str, steps_per_epoch: float) -> Path:
    """OUT/<model>/loss.png: training loss (mean per 1% of the run) and validation loss."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(5, 3.4), dpi=150)
    _panel(ax, run_dir, steps_per_epoch)
    ax.set_title(name)
    ax.legend()
    fig.tight_layout()
    path = Path(run_dir) / "loss.png"
    fig.savefig(path)
    plt.close(fig)
    return path


def plot_learning_curves(runs, models: list[tuple[str, float]]) -> Path:
    """RUNS/learning_curves.png: Fig. 6 for every model of a bundle in one figure (3 columns), each
    panel its training loss (mean per 1% of the run) and validation loss against epochs.
    models: (name, steps per epoch) in the bundle's order."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    cols = 3
    rows = -(-len(models) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 2.8 * rows), dpi=130, squeeze=False)
    for ax, (name, steps_per_epoch) in zip(axes.ravel(), models):
        _panel(ax, Path(runs) / name, steps_per_epoch, size=8)
        ax.set_title(name, fontsize=9)
    for ax in axes.ravel()[len(models):]:
        ax.axis("off")
    axes[0, 0].legend(fontsize=7)
    fig.tight_layout()
    path = Path(runs) / "learning_curves.png"
    fig.savefig(path)
    plt.close(fig)
    return path
