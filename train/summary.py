"""The nine models of Table 3 as a training config trains them (`python -m train summary`): task,
interval, classes, parameters, the schedule's steps, and (with a dataset) the exact samples per epoch
from its manifest; without one, those the grid config plans."""
from __future__ import annotations

import json
from pathlib import Path

from train.config import TrainConfig


#: what the mini's scaling curves predict (python -m oceanloc scaling: the step-1 and range models',
#: then the depth model's, a sweep of its own) and what a GPU trains at (bench/train_gpu.py, the fit
#: path): data files of the checkout, read where they exist
_CURVES = Path(__file__).resolve().parents[1] / "docs" / "mini" / "scaling"
SCALING = (_CURVES / "scaling.json", _CURVES / "depth" / "scaling.json")
GPU_RATE = Path(__file__).resolve().parents[1] / "bench" / "results" / "train_gpu.json"


#: a law whose check (its largest budget predicted without it) lands outside this ratio is shown as failed
CHECK_RATIO = (0.8, 1.25)


def held(f: dict) -> bool:
    """Whether a law held its check: fitted without its largest budget, it predicted that budget."""
    return "holdout" in f and CHECK_RATIO[0] <= f["holdout"]["ratio"] <= CHECK_RATIO[1]


def checked(f: dict) -> str:
    h = f.get("holdout")
    if not h:
        return ", unchecked (two budgets fix the line)"
    return (f"; its check {'held' if held(f) else 'failed (not to be relied on)'}: without its largest budget "
            f"it predicted {h['predicted']:.3g} there, measured {h['measured']:.3g}")


def predicted_laws(scaling=SCALING) -> tuple[list[dict], list[Path]]:
    """Each model's law to read, from the scaling curves: the best-tested width (the most budgets,
    ties to the wider) of the first view (in the order the curves list them) whose law held its
    check, else of the first view with a prediction; (laws, the files read). `scaling`: one
    scaling.json or several, a model taken from the first that has it. A model none of whose widths
    falls with passes has no law: {model, law: None}."""
    files = [Path(scaling)] if isinstance(scaling, str | Path) else [Path(f) for f in scaling]
    laws, done_models = [], set()
    for path in (f for f in files if f.is_file()):
        written = json.loads(path.read_text())
        fits, views = written["fits"], written.get("views", {})  # view -> its words, in the order to read them
        for model in sorted({m for by_model in fits.values() for m in by_model} - done_models):
            if all(f.get("target", 0) is None for by_model in fits.values() for f in by_model.get(model, {}).values()):
                continue  # no paper's number to reach (the cascade's range over 1-20 km)
            done_models.add(model)
            best = []  # (view, width, law): each view's best-tested law with a prediction
            for view, by_model in fits.items():
                done = [(int(w), f) for w, f in by_model.get(model, {}).items() if f.get("predicted_passes")]
                if done:
                    # a scaling.json written before runs had seeds counts its budgets as runs (one run each)
                    best.append((view, *max(done, key=lambda wf: (wf[1].get("budgets", wf[1]["runs"]), wf[0]))))
            view, width, f = next((b for b in best if held(b[2])), best[0]) if best else (None, None, None)
            laws.append({"model": model, "view": views.get(view, view), "width": width, "law": f, "file": path})
    return laws, files


def _no_curves(files: list[Path]) -> str:
    return f"predicted passes: no scaling curves yet ({', '.join(map(str, files))}: python -m oceanloc scaling)"


def gpu_rate(gpu=GPU_RATE) -> float | None:
    """The fit path's best measured GPU rate (samples/s), None where none was measured."""
    if not Path(gpu).is_file():
        return None
    fitted = [c for c in json.loads(Path(gpu).read_text()).get("fit_path", []) if "samples_per_s" in c]
    return max((c["samples_per_s"] for c in fitted), default=None)


def predicted_budget(scaling=SCALING, gpu=GPU_RATE) -> list[str]:
    """A line per model on the sample passes its law (predicted_laws) predicts for the paper's number
    and, once a GPU rate is measured, the GPU-hours they take (`train summary`)."""
    laws, files = predicted_laws(scaling)
    if not laws:
        return [_no_curves(files)]
    rate, lines = gpu_rate(gpu), []
    for e in laws:
        model, f = e["model"], e["law"]
        if f is None:
            lines.append(f"predicted passes, {model}: none (no width's metric falls with passes)")
            continue
        p = f["predicted_passes"]
        hours = f"{p / rate / 3600:.3g} GPU-hours at the measured {rate:,} samples/s" if rate else \
            f"GPU-hours: no GPU rate measured yet ({gpu}: bench/train_gpu.py)"
        budgets = f.get("budgets", f["runs"])
        runs = "" if f["runs"] == budgets else f" ({f['runs']} runs)"
        lines.append(f"predicted passes, {model} ({e['view']}): {p:.2g} to reach the paper's {f['target']:g} "
                     f"at width {e['width']} of the mini's class on the mini grid (a power law extrapolated from "
                     f"{budgets} budgets{runs}{checked(f)}; {e['file']}); {hours}")
    return lines


def predicted_line(scaling=SCALING, gpu=GPU_RATE) -> str:
    """The same predictions in one line (the main job's screen): each model's passes and, once a GPU
    rate is measured, its GPU-hours; `train summary` gives each law's view, width and check."""
    laws, files = predicted_laws(scaling)
    if not laws:
        return _no_curves(files)
    rate = gpu_rate(gpu)
    cells = [f"{e['model']} none" if e["law"] is None else
             f"{e['model']} {e['law']['predicted_passes']:.2g} to {e['law']['target']:g}"
             + (f" ({e['law']['predicted_passes'] / rate / 3600:.3g} GPU-hours)" if rate else "") for e in laws]
    hours = "" if rate else "; GPU-hours: no GPU rate measured yet"
    return (f"predicted passes to the paper's numbers, power laws of the mini's scaling curves extrapolated: "
            f"{', '.join(cells)}{hours} (python -m train summary --config mini: each law and its check)")


def summary(cfg: TrainConfig, data=None, grid: str = "paper", brief: bool = False) -> str:
    """The table, as text; the predicted passes a line per model, or with `brief` in one line."""
    from datagen.dataset.dataset import Dataset
    from datagen.generation.plan import make_plan
    from datagen.problem.grids import load_config
    from train.resnet1d import resnet1d
    if data:
        ds = Dataset(data)
        models, samples, source = list(ds.models.values()), ds.samples_of, f"dataset {data}"
    else:
        plan = make_plan(load_config(grid))
        models, source = list(plan.config.models), f"the plan of {plan.config.path}"
        samples = {m.name: plan.samples(m) for m in models}.get
    grows = "" if cfg.min_batch_per_rank is None else \
        f" (on W processes max({cfg.batch_size}, {cfg.min_batch_per_rank} x W), peak lr by the {cfg.lr_rule} rule; " \
        f"steps below are for one process)"
    lines = [f"config {cfg.path} ({cfg.hash}): ResNet1D layers {list(cfg.layers)} width {cfg.width} strides "
             f"{list(cfg.strides)}; global batch {cfg.batch_size}{grows}; samples from {source}",
             f"{'model':<16} {'task':<9} {'interval km':<12} {'classes':>7} {'parameters':>12} {'epochs':>6} "
             f"{'samples/epoch':>15} {'steps':>11}"]
    total = 0
    for m in models:
        n = samples(m.name)
        steps = cfg.steps(m.task, n)
        total += steps * cfg.batch_size
        params = sum(p.numel() for p in resnet1d(m.n_classes, **cfg.architecture()).parameters())
        interval = f"[{m.interval_m[0] / 1e3:g}, {m.interval_m[1] / 1e3:g}]"
        lines.append(f"{m.name:<16} {m.task:<9} {interval:<12} {m.n_classes:>7} {params:>12,} "
                     f"{cfg.epochs[m.task]:>6g} {n:>15,} {steps:>11,}")
    lines.append(f"sample passes in all: {total:.3e}")
    return "\n".join(lines + ([predicted_line()] if brief else predicted_budget()))
