"""The report's figures, drawn like the paper's: Fig. 7 (step-1 class against range), Fig. 8
(predicted against true range and depth), Fig. 9 (with a source spectrum), Fig. 10 (against SNR),
Fig. 13 (error percentages)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from infer.paper import CASES


def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def fig7(m: dict, out: Path) -> str:
    plt = _plt()
    fig, axes = plt.subplots(1, 4, figsize=(12, 3), dpi=130, sharey=True)
    for ax, c in zip(axes, CASES):
        s = m["cases"][c]["step1"]
        ax.plot(s["range_km"], np.array(s["true"]) + 1, "k-", lw=1, label="true")
        ax.plot(s["range_km"], np.array(s["pred"]) + 1, "o", ms=3, mfc="none", color="tab:red", label="predicted")
        title = f"{c}: {m['cases'][c]['step1_accuracy_percent']:.1f} %"
        if (b := _mfp(m, c)) is not None:
            ax.plot(b["step1"]["range_km"], np.array(b["step1"]["pred"]) + 1.1, "x", ms=3, color="tab:blue", label="MFP")
            title += f" (MFP {b['step1_accuracy_percent']:.1f} %)"
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("range (km)")
    axes[0].set_ylabel("step-1 class")
    axes[0].set_yticks([1, 2, 3, 4])
    axes[0].legend(fontsize=7)
    return _save(fig, out, "fig7_step1.png")


def fig8(m: dict, out: Path) -> str:
    plt = _plt()
    fig, axes = plt.subplots(2, 4, figsize=(12, 6), dpi=130)
    for j, c in enumerate(CASES):
        t = m["cases"][c]
        for i, (key, unit) in enumerate((("range", "km"), ("depth", "m"))):
            ax = axes[i, j]
            if key not in t:
                ax.set_axis_off()
                continue
            ax.plot(t[key]["true"], t[key]["true"], "k-", lw=1)
            ax.plot(t[key]["true"], t[key]["pred"], "o", ms=3, mfc="none", color="tab:blue")
            title = f"{c}: MAE {t[f'{key}_mae_{unit}']:.2f} {unit}"
            if (b := _mfp(m, c)) is not None:
                ax.plot(b[key]["true"], b[key]["pred"], "x", ms=3, color="tab:orange")
                title += f" (MFP {b[f'{key}_mae_{unit}']:.2f})"
            ax.set_title(title, fontsize=8)
            ax.set_xlabel(f"true {key} ({unit})")
            ax.set_ylabel(f"predicted {key} ({unit})")
    return _save(fig, out, "fig8_step2.png")


def fig9(m: dict, out: Path) -> str:
    """Case 3 with the source spectrum of Sec. III D 3: step 1, step-2 range and depth."""
    plt = _plt()
    t = m["spectrum"]
    fig, axes = plt.subplots(1, 3, figsize=(11, 3), dpi=130)
    s = t["step1"]
    axes[0].plot(s["range_km"], np.array(s["true"]) + 1, "k-", lw=1)
    axes[0].plot(s["range_km"], np.array(s["pred"]) + 1, "o", ms=3, mfc="none", color="tab:red")
    axes[0].set(xlabel="range (km)", ylabel="step-1 class", title=f"step 1: {t['step1_accuracy_percent']:.1f} %")
    for ax, key, unit in ((axes[1], "range", "km"), (axes[2], "depth", "m")):
        if key in t:
            ax.plot(t[key]["true"], t[key]["true"], "k-", lw=1)
            ax.plot(t[key]["true"], t[key]["pred"], "o", ms=3, mfc="none", color="tab:blue")
            ax.set(xlabel=f"true {key} ({unit})", ylabel=f"predicted {key} ({unit})",
                   title=f"MAE {t[f'{key}_mae_{unit}']:.2f} {unit}")
    fig.suptitle("case 3 with a source spectrum (Sec. III D 3)", fontsize=9)
    return _save(fig, out, "fig9_spectrum.png")


def fig10(m: dict, out: Path) -> str:
    """Against SNR; with a compared bundle (evaluate --compare, e.g. noise-augmented models), both."""
    plt = _plt()
    fig, axes = plt.subplots(1, 3, figsize=(11, 3), dpi=130)
    curves = [("models", m["snr"])] + ([(f"compared: {m['compare']['bundle']}", m["compare"]["snr"])]
                                       if "compare" in m else [])
    if "baseline" in m:
        curves.append(("MFP, exhaustive", {k: _mfp(m, f"case3-snr{k}") for k in m["snr"]}))
    for label_, snrs in curves:
        snr = sorted(snrs, key=float)
        x = [float(s) for s in snr]
        for ax, key, label in zip(axes, ("step1_accuracy_percent", "range_mae_km", "depth_mae_m"),
                                  ("step-1 accuracy (%)", "range MAE (km)", "depth MAE (m)")):
            y = np.array([snrs[s].get(key, np.nan) for s in snr])
            ci = np.array([snrs[s].get(f"{key.removesuffix('_percent')}_ci95", [np.nan, np.nan]) for s in snr], float)
            # the 95 % intervals over every noise realization, where the set's metrics carry them
            ax.errorbar(x, y, yerr=np.abs(ci.T - y), fmt="o-", capsize=3, label=label_)
            ax.set_xlabel("SNR (dB)")
            ax.set_ylabel(label)
            ax.grid(alpha=0.3)
    axes[0].set_title("case 3 with noise (Eq. 13); bars: 95 % intervals", fontsize=9)
    if len(curves) > 1:
        axes[0].legend(fontsize=6)
    return _save(fig, out, "fig10_snr.png")


def fig13(m: dict, out: Path) -> str:
    """Error percentages: the share of samples whose error is below x, range and depth."""
    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.2), dpi=130)
    for c in CASES:
        k = m["cascade"][c]
        for ax, key in zip(axes, ("range_errors_km", "depth_errors_m")):
            line, = _error_curve(ax, k[key], label=c)
            if (b := _mfp(m, c)) is not None:
                _error_curve(ax, b[key], ":", color=line.get_color(), label=f"{c}, MFP")
    _error_axes(axes, "samples")
    return _save(fig, out, "fig13_errors.png")


def _error_curve(ax, errors, *fmt, **kw):
    """Fig. 13's curve: the percentage of estimates whose error is below x."""
    e = np.sort(errors)
    return ax.plot(e, 100 * np.arange(1, len(e) + 1) / len(e), *fmt, **kw)


def _error_axes(axes, what: str):
    axes[0].set_xlabel("range error (km)")
    axes[1].set_xlabel("depth error (m)")
    for ax in axes:
        ax.set_ylabel(f"{what} with smaller error (%)")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)


def _mfp(m: dict, set_name: str):
    """The exhaustive MFP results of one evaluation set, if evaluate ran the baseline."""
    return m.get("baseline", {}).get("exhaustive", {}).get(set_name)


def _save(fig, out: Path, name: str) -> str:
    fig.tight_layout()
    fig.savefig(Path(out) / name)
    _plt().close(fig)
    return name


def draw_all(m: dict, out: Path) -> list[str]:
    return [fig7(m, out), fig8(m, out), *([fig9(m, out)] if "spectrum" in m else []), fig10(m, out), fig13(m, out)]


TRIAL_METHODS = (("cascade", "networks (cascade)", "o", "tab:red"),
                 ("mfp_exhaustive", "MFP, exhaustive", "x", "tab:blue"),
                 ("mfp_focalized", "MFP, focalized", "s", "tab:green"))


def trial_figures(m: dict, truth, out: Path) -> list[str]:
    """The synthetic sea trial: Fig. 12 (range and depth per pulse against truth) and Fig. 13."""
    plt = _plt()
    fig, axes = plt.subplots(2, 1, figsize=(8, 6), dpi=130, sharex=True)
    pulse = np.arange(len(truth.range_m)) + 1
    axes[0].plot(pulse, truth.range_m / 1e3, "k-", lw=1.2, label="truth")
    axes[1].plot(pulse, truth.depth_m, "k-", lw=1.2, label="truth")
    for key, label, marker, color in TRIAL_METHODS:
        if key in m:
            s = m[key]
            idx = np.asarray(s["pulses"]) + 1
            axes[0].plot(idx, s["range_km"], marker, ms=4, mfc="none", color=color,
                         label=f"{label}: MAE {s['range_mae_km']:.2f} km")
            axes[1].plot(idx, s["depth_m"], marker, ms=4, mfc="none", color=color,
                         label=f"{label}: MAE {s['depth_mae_m']:.1f} m")
    axes[0].set(ylabel="range (km)", title="synthetic sea trial (Sec. IV, Fig. 12)")
    axes[1].set(ylabel="depth (m)", xlabel="pulse")
    axes[1].invert_yaxis()
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    names = [_save(fig, out, "fig12_trial.png")]
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.2), dpi=130)
    for key, label, _, color in TRIAL_METHODS:
        if key in m:
            for ax, err in zip(axes, ("range_errors_km", "depth_errors_m")):
                _error_curve(ax, m[key][err], drawstyle="steps-post", color=color, label=label)
    axes[0].axvline(1.5, color="gray", ls=":", lw=1)  # the paper's 1.5 km and 10 m marks
    axes[1].axvline(10, color="gray", ls=":", lw=1)
    _error_axes(axes, "pulses")
    names.append(_save(fig, out, "fig13_trial.png"))
    return names
