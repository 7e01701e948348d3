"""`python -m oceanloc profiles`: sweeps on datasets with and without a profile prior, scored on one
mismatch suite, side by side (oceanloc.profiles)."""
from __future__ import annotations

from pathlib import Path

from datagen.common.errors import ConfigError


def add_arguments(p):
    p.add_argument("--runs", nargs="+", required=True, metavar="LABEL=DIR",
                   help="sweep directories, each scored with --mismatch SUITE (isovelocity=out/ssp/iso drawn=out/ssp/drawn)")
    p.add_argument("--mismatch", required=True, metavar="SUITE", help="the suite the sweeps were scored on")
    p.add_argument("--model", default="ResNet50-1", help="the model compared (default ResNet50-1)")
    p.add_argument("--out", default="docs/mini/ssp", help="folder for profiles.json, .md, .png (default docs/mini/ssp)")


def run(args) -> int:
    from oceanloc.profiles import compare
    runs = {}
    for item in args.runs:
        label, sep, folder = item.partition("=")
        if not sep or not label or not folder or label in runs:
            raise ConfigError("--runs", item, "LABEL=DIR, each label once")
        runs[label] = folder
    m = compare(runs, args.mismatch, args.out, args.model)
    print((Path(args.out) / "profiles.md").read_text(), end="")
    print(f"profiles: {args.out}/profiles.json, profiles.md, {m['figure']}")
    return 0
