"""`python -m infer calibrate --models runs/ --suite CAL [--factor in-prior]` (or `--data DIR`): fit each
model's temperature on a calibration set and store it in the bundle (infer.calibration.calibrate_bundle),
printing its NLL and ECE before and after."""
from __future__ import annotations

from datagen.common.errors import ConfigError
from infer.commands.flags import add_bundle_flag


def add_arguments(p):
    add_bundle_flag(p)
    p.add_argument("--suite", default=None, help="a calibration set: a directory written by `python -m datagen "
                   "mismatch` (random environments of the training prior; give it a seed of its own)")
    p.add_argument("--factor", default=None, help="--suite: the factor to fit on (default in-prior; "
                   "noise for models trained for noisy data)")
    p.add_argument("--data", default=None, help="without --suite: the dataset it was trained on, to fit on its "
                   "eval/validation.tar (the checkpoint's own validation environment: in-sample)")


def run(args) -> int:
    from infer.calibration import calibrate_bundle, interval_line
    if (args.suite is None) == (args.data is None):
        raise ConfigError("--suite/--data", args.suite or args.data, "one of them: a calibration suite, or a dataset")
    if args.factor is not None and args.suite is None:  # it was accepted and ignored: fitted on the validation set
        raise ConfigError("--factor", args.factor, "given only with --suite (a dataset's validation set has no factors)")
    for name, s in calibrate_bundle(args.models, args.data, args.suite, args.factor or "in-prior").items():
        print(f"calibrate {name:<16} T {s['temperature']:6.3f}  NLL {s['nll_before']:.4f} -> {s['nll_after']:.4f}  "
              f"ECE {s['ece_before']:.4f} -> {s['ece_after']:.4f}  ({s['samples']} samples of {s['set']})")
        if "interval_mass" in s:
            print(f"calibrate {interval_line(s['interval_mass'])}")
    return 0
