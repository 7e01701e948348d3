"""`python -m oceanloc scaling`: scaling curves and their predictions from a widths x budgets sweep
(oceanloc.scaling)."""
from __future__ import annotations


def add_arguments(p):
    p.add_argument("--runs", required=True, help="the sweep's directory (python -m oceanloc sweep --sweep mini-scaling)")
    p.add_argument("--out", default="docs/mini/scaling", help="folder for scaling.csv, .json, .png (default docs/mini/scaling)")


def run(args) -> int:
    from oceanloc.scaling import scaling
    result = scaling(args.runs, args.out)
    for model, by_width in result["fits"].items():
        for width, f in sorted(by_width.items(), key=lambda kv: int(kv[0])):
            law = f"metric = {f['a']:.3g} x passes^{-f['b']:.3f}" if "b" in f else "no fit (fewer than two budgets)"
            pred = (f"; the paper's {f['target']:g} after ~{f['predicted_passes']:.2g} passes (a power law "
                    f"extrapolated beyond the runs)" if f.get("predicted_passes") else "")
            print(f"{model} width {width}: {f['runs']} runs, {law}{pred}")
    print(f"scaling: {args.out}/scaling.csv, scaling.json, scaling.png")
    return 0
