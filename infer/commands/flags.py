"""The flags several inference commands share, defined once."""
from __future__ import annotations

from infer.cascade import BACKENDS


def add_bundle_flag(p):
    p.add_argument("--models", required=True, help="the bundle: a runs directory with models.json (python -m train all)")


def add_backend_flag(p):
    p.add_argument("--backend", choices=BACKENDS, default="torch",
                   help="torch (the checkpoints), onnx or onnx-int8 (python -m infer export)")
