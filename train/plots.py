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


def plot_losses(run_dir, name: str, steps_per_epoch: float) -> Path:
    """OUT/<model>/loss.png: training loss (mean per 1% of the run) and validation loss."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    m = read_metrics(run_dir)
    fig, ax = plt.subplots(figsize=(5, 3.4), dpi=150)
    if "train_loss" in m:
        s, v = m["train_loss"]
        width = max(1, len(s) // 100)
        k = len(s) // width * width
        ax.plot(s[:k].reshape(-1, width).mean(1) / steps_per_epoch, v[:k].reshape(-1, width).mean(1),
                color="tab:blue", label="training")
    if "val_loss" in m:
        s, v = m["val_loss"]
        ax.plot(s / steps_per_epoch, v, "o-", color="tab:red", ms=3, label="validation")
    ax.set_xlabel("epoch")
    ax.set_ylabel("cross-entropy loss (Eq. 12)")
    ax.set_title(name)
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    path = Path(run_dir) / "loss.png"
    fig.savefig(path)
    plt.close(fig)
    return path
