"""The nine models of Table 3 as a training config trains them (`python -m train summary`): task,
interval, classes, parameters, the schedule's steps, and (with a dataset) the exact samples per epoch
from its manifest; without one, those the grid config plans."""
from __future__ import annotations

from train.config import TrainConfig


def summary(cfg: TrainConfig, data=None, grid: str = "paper") -> str:
    """The table, as text."""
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
    lines = [f"config {cfg.path} ({cfg.hash}): ResNet1D layers {list(cfg.layers)} width {cfg.width} strides "
             f"{list(cfg.strides)}; global batch {cfg.batch_size}; samples from {source}",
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
    return "\n".join(lines)
