"""Scaling curves (`python -m oceanloc scaling`): from a sweep of widths x budgets (oceanloc.sweep,
configs/sweeps/mini-scaling.yaml), each model's test metric against the sample passes it trained
for, one power law per width, and the passes each law predicts for the paper's numbers.

The metric is the mean over cases 1-4 of what the paper reports for the model: ResNet50-1's step-1
error (100 - accuracy, %) and ResNet50-2-2-R's range MAE (km). Per width, a least-squares line in
log-log, metric = a * passes^-b, over that width's runs; the passes it predicts for the paper's
best numbers (97.9 % step-1 accuracy, i.e. a 2.1 % error, and 0.08 km: Figs. 7 and 8, cases 1-2
and case 1), reached here by the mean of the four cases, are (a / target)^(1/b). A width with fewer than two budgets, or whose metric does not fall with
passes (b <= 0), gets no prediction. Extrapolating a power law fitted over one decade by orders
of magnitude is a rough guide, and says so where it is printed.

Writes OUT/scaling.csv (every run), OUT/scaling.json (the fits and predictions) and OUT/scaling.png.
"""
from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from datagen.common.errors import ConfigError
from datagen.common.files import write_json, write_text

CASE_COLUMNS = ("case1", "case2", "case3", "case4")
#: the paper's mean over cases 1-4 of each model's reported metric (infer.paper.PAPER, Figs. 7 and 8)
METRIC = {"ResNet50-1": ("step-1 error % (100 - accuracy)", lambda acc: 100.0 - acc),
          "ResNet50-2-2-R": ("range MAE km", lambda mae: mae)}


def paper_passes() -> dict:
    """The paper's schedule in sample passes per model: configs/train/paper.yaml's epochs x the paper
    grid's samples per epoch (datagen.generation.plan), as train summary counts them."""
    from datagen.generation.plan import make_plan
    from datagen.problem.grids import load_config
    from train.config import load_train_config
    plan, cfg = make_plan(load_config("paper")), load_train_config("paper")
    return {m.name: cfg.epochs[m.task] * plan.samples(m) for m in plan.config.models if m.name in METRIC}


def paper_targets() -> dict:
    from infer.paper import PAPER
    return {"ResNet50-1": 100.0 - max(PAPER["step1_accuracy_percent"].values()),
            "ResNet50-2-2-R": min(PAPER["range_mae_km"].values())}


def read_runs(runs) -> list[dict]:
    """One row per trained (variant, model): width (from the variant's written config), passes, metric."""
    from train.config import load_train_config
    path = Path(runs) / "sweep.csv"
    if not path.is_file():
        raise ConfigError("--runs", str(runs), "a sweep directory with sweep.csv (python -m oceanloc sweep)")
    rows = []
    for r in csv.DictReader(open(path)):
        if r["model"] not in METRIC:
            continue
        cfg = load_train_config(Path(runs) / "configs" / f"{r['variant']}.yaml")
        value = METRIC[r["model"]][1](np.mean([float(r[c]) for c in CASE_COLUMNS]))
        rows.append({"variant": r["variant"], "model": r["model"], "width": cfg.width, "passes": int(r["samples"]),
                     "seconds": float(r["seconds"]), "metric": float(value)})
    if not rows:
        raise ConfigError("--runs", str(runs), f"runs of {sorted(METRIC)} in its sweep.csv")
    return rows


def fit(rows: list[dict]) -> dict:
    """model -> width -> {a, b, predicted_passes}."""
    targets, fits = paper_targets(), {}
    for model in sorted({r["model"] for r in rows}):
        for width in sorted({r["width"] for r in rows if r["model"] == model}):
            pts = [(r["passes"], r["metric"]) for r in rows if r["model"] == model and r["width"] == width]
            entry = {"runs": len(pts), "target": targets[model]}
            if len({p for p, _ in pts}) >= 2 and all(m > 0 for _, m in pts):
                slope, icpt = np.polyfit(np.log([p for p, _ in pts]), np.log([m for _, m in pts]), 1)
                a, b = float(np.exp(icpt)), float(-slope)
                entry.update(a=a, b=b, predicted_passes=float((a / targets[model]) ** (1 / b)) if b > 0 else None)
            fits.setdefault(model, {})[str(width)] = entry
    return fits


def plot(rows: list[dict], fits: dict, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    targets, schedule = paper_targets(), paper_passes()
    models = sorted(fits)
    fig, axes = plt.subplots(1, len(models), figsize=(5.2 * len(models), 3.8), dpi=150)
    for ax, model in zip(np.atleast_1d(axes), models):
        for i, (width, f) in enumerate(sorted(fits[model].items(), key=lambda kv: int(kv[0]))):
            pts = sorted((r["passes"], r["metric"]) for r in rows if r["model"] == model and r["width"] == int(width))
            p = np.array(pts)
            color = f"C{i}"
            ax.loglog(p[:, 0], p[:, 1], "o", color=color, label=f"width {width}")
            if "b" in f:
                end = f.get("predicted_passes") or p[-1, 0]
                xs = np.logspace(np.log10(p[0, 0]), np.log10(max(end, p[-1, 0])), 50)
                ax.loglog(xs, f["a"] * xs ** -f["b"], "-", color=color, lw=1,
                          label=f"fit: {f['a']:.3g} x passes^{-f['b']:.2f}")
        ax.axhline(targets[model], color="k", ls="--", lw=1, label=f"paper: {targets[model]:.3g}")
        ax.axvline(schedule[model], color="gray", ls=":", lw=1, label="paper's schedule")
        ax.set_xlabel("sample passes")
        ax.set_ylabel(f"{METRIC[model][0]}, mean of cases 1-4")
        ax.set_title(model)
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def scaling(runs, out) -> dict:
    rows = read_runs(runs)
    fits = fit(rows)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    cols = list(rows[0])
    lines = [",".join(cols)] + [",".join(str(r[c]) for c in cols) for r in rows]
    write_text(out / "scaling.csv", "\n".join(lines) + "\n")
    result = {"fits": fits, "paper_passes": paper_passes(), "runs": str(runs)}
    write_json(out / "scaling.json", result)
    plot(rows, fits, out / "scaling.png")
    return result
