"""`python -m oceanloc scaling`: scaling curves and their predictions from a widths x budgets sweep
(oceanloc.scaling)."""
from __future__ import annotations


def add_arguments(p):
    p.add_argument("--runs", required=True, nargs="+", metavar="RUNS",
                   help="sweep directories (python -m oceanloc sweep --sweep mini-scaling) and scaling.csv files "
                        "written before (docs/mini/scaling/scaling.csv), all joined in one fit")
    p.add_argument("--variants", nargs="+", metavar="NAME",
                   help="only these variants of the sweep directories (default: all), e.g. one recipe's budgets "
                        "of a sweep that pairs two recipes (configs/sweeps/mini-scaling-recipe.yaml)")
    p.add_argument("--out", default="docs/mini/scaling", help="folder for scaling.csv, .json, .md, .png (default docs/mini/scaling)")


def run(args) -> int:
    from oceanloc.scaling import MINI, VIEWS, scaling
    result = scaling(args.runs, args.out, args.variants)
    for view, fits in result["fits"].items():
        for model, by_width in fits.items():
            for width, f in sorted(by_width.items(), key=lambda kv: int(kv[0])):
                law = f"metric = {f['a']:.3g} x passes^{-f['b']:.3f}" if "b" in f else "no fit (fewer than two budgets)"
                mini = (f.get("predictions") or {}).get(MINI)  # a model with no paper's figure (the cascade)
                pred = (f"; the paper's {f['target']:g} after ~{f['predicted_passes']:.2g} passes (a power law "
                        f"extrapolated beyond the runs)" if f.get("predicted_passes") else
                        f"; {MINI} after ~{mini:.2g} passes (a power law extrapolated beyond the runs)"
                        if f.get("target") is None and mini else "")
                print(f"{VIEWS[view]}, {model} width {width}: {f['runs']} runs, {law}{pred}")
                if "holdout" in f:
                    h = f["holdout"]
                    print(f"  check: the law through the runs up to {h['fitted_up_to']:.3g} passes predicts "
                          f"{h['predicted']:.3g} at {h['passes']:.3g}, measured {h['measured']:.3g} "
                          f"({h['ratio']:.2f}x); residuals' rms in log {f['log_rms']:.3f}")
    for r in result["reproduced"]:
        print(f"reproduced: {r['model']} width {r['width']} at {r['passes']:,} passes, read the same in two sources")
    print(f"scaling: {args.out}/scaling.csv, scaling.json, scaling.md, scaling.png")
    return 0
