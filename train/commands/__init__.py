"""The `python -m train` commands: argparse adapters only, over train.fit, fit_all, ray_fit and summary."""
