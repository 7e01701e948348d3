"""Eq. 11 parameter sensitivity around the Sec. III B baseline (the paper's Fig. 5).

E_MSE = mean over the F frequencies of |q_b(f) - q_v(f)|^2, q the Eq. 2-4 features of the
baseline (q_b) and of the waveguide with one parameter varied (q_v), the others held fixed.
`write_sensitivity(DIR, ...)` (`python -m datagen sensitivity --out DIR`) writes DIR/sensitivity.csv
and DIR/sensitivity.png.
"""
from __future__ import annotations

from pathlib import Path
from typing import NamedTuple

import numpy as np

from datagen.common.errors import check_out_dir
from datagen.common.files import atomic_path


class Sweep(NamedTuple):
    name: str  # Environment field, or "source_range_m" / "source_depth_m"
    label: str  # panel title
    unit: str  # unit shown on the axis (km for range: the edge)
    lo: float  # sweep bounds and step, in the internal unit (m, m/s, g/cm3, dB/wavelength)
    hi: float
    step: float
    scale: float = 1.0  # internal unit -> axis unit


#: The ten panels of Fig. 5, swept over the Table 2 span and a little beyond.
SWEEPS = (
    Sweep("source_range_m", "(a) source range", "km", 1000.0, 20000.0, 50.0, 1e-3),
    Sweep("source_depth_m", "(b) source depth", "m", 2.0, 60.0, 1.0),
    Sweep("water_depth_m", "(c) water depth", "m", 65.0, 75.0, 0.1),
    Sweep("sediment_thickness_m", "(d) sediment thickness", "m", 2.0, 30.0, 0.25),
    Sweep("sediment_speed_m_s", "(e) sediment sound speed", "m/s", 1550.0, 1700.0, 1.0),
    Sweep("sediment_density_g_cm3", "(f) sediment density", "g/cm3", 1.4, 1.9, 0.01),
    Sweep("sediment_attenuation_db_wl", "(g) sediment attenuation", "dB/wavelength", 0.0, 0.2, 0.005),
    Sweep("basement_speed_m_s", "(h) basement sound speed", "m/s", 1650.0, 1950.0, 2.0),
    Sweep("basement_density_g_cm3", "(i) basement density", "g/cm3", 1.5, 2.1, 0.01),
    Sweep("basement_attenuation_db_wl", "(j) basement attenuation", "dB/wavelength", 0.0, 0.2, 0.005),
)


def sweep_values(s: Sweep) -> np.ndarray:
    n = int(round((s.hi - s.lo) / s.step)) + 1
    return s.lo + s.step * np.arange(n)


def sensitivity(env, freqs_hz, source_range_m: float, source_depth_m: float, progress=None) -> dict:
    """{sweep name: (values, mse)} for every sweep of SWEEPS around env."""
    from datagen.physics.field import pressure, pressure_from_modes
    from datagen.physics.modes import solve
    from datagen.problem.features import features

    def spectra(p):  # (Z, R, F) field -> (Z, R, F) features
        return features(p, dtype=np.float64)

    def at_source(e):
        return spectra(pressure(e, freqs_hz, [source_depth_m], [source_range_m]))[0, 0]

    base = at_source(env)
    out = {}
    for s in SWEEPS:
        values = sweep_values(s)
        if s.name == "source_range_m":
            q = spectra(pressure_from_modes(solve(env, freqs_hz), [source_depth_m], values))[0]
        elif s.name == "source_depth_m":
            q = spectra(pressure_from_modes(solve(env, freqs_hz), values, [source_range_m]))[:, 0]
        else:
            q = np.stack([at_source(env.replace(**{s.name: v})) for v in values])
        out[s.name] = (values, np.mean((q - base) ** 2, axis=-1))
        if progress:
            progress(s)
    return out


def check_sweeps(env, source_range_m: float, source_depth_m: float):
    """Every environment and position of every sweep is valid, before any work: the source must
    stay in the water of the shallowest swept water depth, and the depth sweep in env's water."""
    from datagen.physics.field import check_positions

    for s in SWEEPS:
        values = sweep_values(s)
        if s.name == "source_depth_m":
            check_positions(env, values, [source_range_m], f"sweep {s.label}")
        elif s.name != "source_range_m":
            for v in values:
                check_positions(env.replace(**{s.name: v}), [source_depth_m], [source_range_m], "--source-depth")


def baseline_value(env, s: Sweep, source_range_m, source_depth_m) -> float:
    return {"source_range_m": source_range_m, "source_depth_m": source_depth_m}.get(s.name) or getattr(env, s.name)


def write_csv(path, result, env, source_range_m, source_depth_m):
    with atomic_path(path) as tmp, open(tmp, "w") as f:
        f.write("parameter,unit,value,baseline,mse\n")
        for s in SWEEPS:
            values, mse = result[s.name]
            b = baseline_value(env, s, source_range_m, source_depth_m) * s.scale
            for v, e in zip(values, mse):
                f.write(f"{s.name},{s.unit},{v * s.scale:.6g},{b:.6g},{e:.6e}\n")


def plot(path, result, env, source_range_m, source_depth_m):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 5, figsize=(18, 6.5), sharey=True)
    for ax, s in zip(axes.flat, SWEEPS):
        values, mse = result[s.name]
        ax.plot(values * s.scale, mse, lw=1.2)
        ax.axvline(baseline_value(env, s, source_range_m, source_depth_m) * s.scale, ls="--", c="k", lw=0.8)
        ax.set_title(s.label, fontsize=10)
        ax.set_xlabel(s.unit)
        ax.grid(alpha=0.3)
    for ax in axes[:, 0]:
        ax.set_ylabel("MSE (Eq. 11)")
    fig.suptitle(f"Feature sensitivity around the baseline (source {source_range_m / 1e3:g} km, "
                 f"{source_depth_m:g} m; 100-200 Hz)")
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110)
    plt.close(fig)


def write_sensitivity(out, env=None, source_range_m: float = 12000.0, source_depth_m: float = 28.0,
                      progress=None) -> tuple[Path, Path]:
    """Check every sweep, compute Fig. 5 around env (default: the Sec. III B baseline) and write
    OUT/sensitivity.csv and OUT/sensitivity.png; returns their paths. progress(sweep) after each."""
    from datagen.physics.environment import BASELINE
    from datagen.physics.field import check_positions
    from datagen.problem.grids import FREQS_HZ

    env = BASELINE if env is None else env
    out = check_out_dir("--out", out)
    check_positions(env, [source_depth_m], [source_range_m], "--source-depth", "--source-range-km", ("km", 1000.0))
    check_sweeps(env, source_range_m, source_depth_m)
    out.mkdir(parents=True, exist_ok=True)
    result = sensitivity(env, FREQS_HZ, source_range_m, source_depth_m, progress)
    paths = out / "sensitivity.csv", out / "sensitivity.png"
    write_csv(paths[0], result, env, source_range_m, source_depth_m)
    plot(paths[1], result, env, source_range_m, source_depth_m)
    return paths
