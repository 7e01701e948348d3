"""`python -m infer calibrate --models runs/ --data DIR`: fit each model's temperature on the validation
set and store it in the bundle (infer.calibration.calibrate_bundle), printing the validation NLL and
ECE before and after."""
from __future__ import annotations

from infer.commands.flags import add_bundle_flag


def add_arguments(p):
    add_bundle_flag(p)
    p.add_argument("--data", required=True, help="the dataset it was trained on (its eval/validation.tar)")


def run(args) -> int:
    from infer.calibration import calibrate_bundle
    for name, s in calibrate_bundle(args.models, args.data).items():
        print(f"calibrate {name:<16} T {s['temperature']:6.3f}  NLL {s['nll_before']:.4f} -> {s['nll_after']:.4f}  "
              f"ECE {s['ece_before']:.4f} -> {s['ece_after']:.4f}  ({s['samples']} validation samples)")
    return 0
