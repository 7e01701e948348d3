"""`python -m infer export --models runs/ --format onnx [--quantize int8 --data DIR]`: the bundle as ONNX
(infer.export)."""
from __future__ import annotations

from infer.commands.flags import add_bundle_flag


def add_arguments(p):
    add_bundle_flag(p)
    p.add_argument("--format", choices=("onnx",), default="onnx")
    p.add_argument("--quantize", choices=("int8",), default=None,
                   help="also write OUT/onnx-int8/ (static int8, calibrated on --data's validation set) and its "
                        "check against fp32, OUT/onnx-int8/check.json")
    p.add_argument("--data", default=None, help="with --quantize: the dataset (python -m datagen generate) whose "
                                                "validation set calibrates and checks the int8 models")


def run(args) -> int:
    from infer.export import export_bundle
    export_bundle(args.models, args.quantize, args.data)
    return 0
