"""`python -m train summary --config C [--data DIR]`: the nine models as a config trains them (train.summary)."""
from __future__ import annotations


def add_arguments(p):
    p.add_argument("--config", required=True, help="training config (configs/train/paper.yaml) or a name in configs/train/")
    p.add_argument("--data", default=None, help="a dataset: samples per epoch from its manifest")
    p.add_argument("--grid", default="paper", help="without --data: the grid config whose plan gives the samples")


def run(args) -> int:
    from train.config import load_train_config
    from train.summary import summary
    print(summary(load_train_config(args.config), args.data, args.grid))
    return 0
