"""The physics checks' measurements, defined once: the tests bound them (tests/test_oracle.py,
tests/test_modes.py, tests/test_track.py) and `python bench/physics_checks.py` records them in
bench/results/physics_checks.json, from which docs/concepts/physics.md renders its tables. Two are
recorded only, with no bound in a test: the node spacing's convergence and the 16x sublayer check
on drawn profiles (the tests bound the 4x one).

- the engine against pykrak 3.0.1 run converged (KRAKEN's model, GPL-3: imported only where asked);
- the engine against a closed-form three-medium dispersion relation (no shooting of its own);
- the engine against its own solve with finer Magnus sublayers;
- the adiabatic track against today's field, a point written out by hand and denser nodes.
"""
from __future__ import annotations

import time
from contextlib import contextmanager
from functools import cache

import numpy as np
from scipy.optimize import brentq

from datagen.physics import field, modes
from datagen.physics.environment import BASELINE, Environment
from datagen.physics.track import Track, track_pressure
from datagen.problem.grids import RANGES_M, SOURCE_DEPTHS_M

# ---- the engine against pykrak -------------------------------------------------------------------

SEED = 20190604
N_RANDOM = 120
MODE_FREQS_HZ = (100.0, 150.0, 200.0)  # plus one random frequency per environment
TL_FREQS_HZ = (100.0, 150.0, 200.0)
K_REL_TOL = 1e-5
NEAR_CUTOFF = 1.0001  # k^2 within 1e-4 of the cutoff: where pykrak's 1e-5 exclusion band and mesh decide
TL_P99_TOL_DB = 0.1
PHASE_MAX_RANGE_M = 2e3  # complex comparison only this close: a 1e-6 k error keeps k r error < 0.01 rad
#: the environments (and frequencies) of the oracle's own convergence check, 160 against 320 points per wavelength
CONVERGENCE_ENVS = ("baseline", "thermocline", "deep-ssp-cut", *(f"random{i:03d}" for i in range(8)))
CONVERGENCE_FREQS_HZ = (100.0, 200.0)

#: Table 2 training bounds; basement density and attenuation are fixed there.
BOUNDS = dict(water_depth_m=(68.0, 73.0), sediment_thickness_m=(2.0, 30.0), sediment_speed_m_s=(1550.0, 1650.0),
              sediment_density_g_cm3=(1.55, 1.7), sediment_attenuation_db_wl=(0.01, 0.1),
              basement_speed_m_s=(1650.0, 1890.0))
#: Summer thermocline: 1520 m/s to 15 m, down to 1480 at 35 m, 1478 at 70 m.
THERMOCLINE = ((0.0, 1520.0), (15.0, 1520.0), (35.0, 1480.0), (70.0, 1478.0))
#: Nodes down to 100 m: cut (and interpolated) at the water depth, which falls between nodes.
DEEP_SSP = ((0.0, 1485.0), (12.0, 1483.0), (30.0, 1476.0), (50.0, 1479.0), (69.0, 1482.0), (85.0, 1486.0), (100.0, 1490.0))


def random_environments(n, seed):
    rng = np.random.default_rng(seed)
    return [Environment(**{k: float(rng.uniform(*b)) for k, b in BOUNDS.items()}, ssp=((0.0, 1480.0),),
                        basement_density_g_cm3=1.8, basement_attenuation_db_wl=0.05) for _ in range(n)]


def prior_environments(n, seed):
    """Environments of the profile-varied training grid (configs/paper-ssp.yaml): drawn columns over
    Table 2 seabeds, what the -ssp datasets are made of."""
    from datagen.problem.grids import load_config
    grid = load_config("paper-ssp").grid
    picks = np.random.default_rng(seed).choice(len(grid), n, replace=False)
    return {f"ssp-prior-{int(i)}": grid.environment(int(i)) for i in picks}


def special_environments():
    rnd = random_environments(2, SEED + 1)
    return {
        "baseline": BASELINE,
        "thermocline": BASELINE.replace(ssp=THERMOCLINE),
        "thermocline-random": rnd[0].replace(ssp=THERMOCLINE),
        "deep-ssp-cut": rnd[1].replace(water_depth_m=68.7, ssp=DEEP_SSP),
        "short-ssp-held": BASELINE.replace(water_depth_m=72.3, ssp=((0.0, 1490.0), (30.0, 1482.0))),
        **prior_environments(3, SEED + 2),
    }


@cache
def oracle_environments() -> dict:
    """name -> Environment: 120 random inside Table 2, the baseline, 4 non-isovelocity SSPs and 3 of
    configs/paper-ssp.yaml's drawn profiles."""
    return {**special_environments(), **{f"random{i:03d}": e for i, e in enumerate(random_environments(N_RANDOM, SEED))}}


def mode_freqs(name):
    rng = np.random.default_rng([SEED, sum(map(ord, name))])
    return np.array(MODE_FREQS_HZ + (float(rng.uniform(100.0, 200.0)),))


def against_oracle(envs: dict) -> tuple[dict, float, float]:
    """One engine call per environment, one pykrak run per environment and frequency:
    (name -> the two codes' modes and fields, engine seconds, pykrak seconds)."""
    import pykrak_oracle as po
    out, t_engine, t_oracle = {}, 0.0, 0.0
    for name, env in envs.items():
        freqs = mode_freqs(name)
        t0 = time.perf_counter()
        m = modes.solve(env, freqs)
        p = np.moveaxis(field.pressure(env, TL_FREQS_HZ, SOURCE_DEPTHS_M, RANGES_M), -1, 0)  # (F, Z, R) as the oracle's
        t1 = time.perf_counter()
        penv, layers = po.environment_env(env), env.layers()
        ref = [po.modes_of(penv, layers, f, po.CONVERGED_PPW) for f in freqs]
        p_ref = np.stack([po.field_of(ref[list(freqs).index(f)], f, SOURCE_DEPTHS_M, env.receiver_depth_m, RANGES_M)
                          for f in TL_FREQS_HZ])
        t_oracle += time.perf_counter() - t1
        t_engine += t1 - t0
        out[name] = dict(env=env, freqs=freqs, modes=m, ref=ref, p=p, p_ref=p_ref)
    return out, t_engine, t_oracle


def mode_agreement(comparison: dict) -> tuple[dict, list[str]]:
    """Trapped-mode counts and |k - k_ref| / |k_ref| mode by mode: (the figures, one line per mode
    count that differs or k beyond K_REL_TOL)."""
    import pykrak_oracle as po
    failures, worst, checked, near, worst_re, worst_im, counts, differ = [], (0.0, None), 0, 0, 0.0, 0.0, 0, 0
    for name, c in comparison.items():
        env, m = c["env"], c["modes"]
        for i, f in enumerate(c["freqs"]):
            counts += 1
            k = np.asarray(m.k[i, : int(m.count[i])], np.complex128)
            k = k[np.argsort(-k.real, kind="stable")]
            k_ref = c["ref"][i].k
            near += int(po.near_cutoff(env, f, k_ref, NEAR_CUTOFF).sum())
            if k.size != k_ref.size:
                extra = k[k_ref.size:] if k.size > k_ref.size else k_ref[k.size:]
                why = ("(near the cutoff: pykrak drops modes with k^2 within 1e-5 of it, on its own mesh)"
                       if po.near_cutoff(env, f, extra, NEAR_CUTOFF).all() else "")
                failures.append(f"{name} f={f:g} Hz: {k.size} modes, oracle {k_ref.size}; unmatched {extra} {why}")
                differ += 1
                continue
            checked += k.size
            rel = np.abs(k - k_ref) / np.abs(k_ref)
            worst_re = max(worst_re, float(np.max(np.abs(k.real - k_ref.real) / np.abs(k_ref), initial=0)))
            worst_im = max(worst_im, float(np.max(np.abs(k.imag - k_ref.imag) / np.abs(k_ref), initial=0)))
            j = int(np.argmax(rel)) if rel.size else 0
            if rel.size and rel[j] > worst[0]:
                worst = (float(rel[j]), f"{name} f={f:g} Hz mode {j}")
            for j in np.flatnonzero(rel > K_REL_TOL):
                failures.append(f"{name} f={f:g} Hz mode {j}/{k.size}: k={k[j]:.12g} oracle={k_ref[j]:.12g} "
                                f"rel={rel[j]:.2e}")
    return {"environments": len(comparison), "counts": counts, "counts_differing": differ, "modes": checked, "max_rel_k": worst[0],
            "max_rel_k_where": worst[1], "max_rel_k_real": worst_re, "max_rel_k_imag": worst_im,
            "oracle_modes_near_cutoff": near, "k_rel_bound": K_REL_TOL}, failures


def tl_agreement(comparison: dict) -> tuple[dict, list[str]]:
    """|TL - TL_ref| on 30 depths x 191 ranges (percentiles over all environments), and the complex
    field's correlation with the oracle's at 1-2 km: (the figures, one line per environment-frequency
    beyond TL_P99_TOL_DB at its 99th percentile or below 0.99 in correlation)."""
    failures, all_dtl = [], []
    short = RANGES_M <= PHASE_MAX_RANGE_M
    for name, c in comparison.items():
        p, p_ref = c["p"], c["p_ref"]
        assert p.shape == p_ref.shape == (len(TL_FREQS_HZ), SOURCE_DEPTHS_M.size, RANGES_M.size)
        dtl = np.abs(20 * np.log10(np.abs(p_ref)) - 20 * np.log10(np.abs(p)))
        all_dtl.append(dtl.ravel())
        for i, f in enumerate(TL_FREQS_HZ):
            p99 = float(np.percentile(dtl[i], 99))
            if not p99 <= TL_P99_TOL_DB:
                failures.append(f"{name} f={f:g} Hz: TL p99 {p99:.3f} dB, max {dtl[i].max():.3f} dB")
            a, b = p[i][:, short].ravel(), p_ref[i][:, short].ravel()
            corr = float(np.real(np.vdot(b, a)) / (np.linalg.norm(a) * np.linalg.norm(b)))
            if not corr >= 0.99:
                failures.append(f"{name} f={f:g} Hz: Re <p_ref, p> / (|p||p_ref|) = {corr:.4f} at 1-2 km "
                                f"(-1: sign, ~0: conjugate convention)")
    d = np.concatenate(all_dtl)
    return {"environments": len(comparison), "freqs_hz": list(TL_FREQS_HZ), "depths": int(SOURCE_DEPTHS_M.size),
            "ranges": int(RANGES_M.size), "p99_db": float(np.percentile(d, 99)),
            "p999_db": float(np.percentile(d, 99.9)), "max_db": float(d.max()), "p99_bound_db": TL_P99_TOL_DB}, failures


def oracle_convergence(envs: dict) -> float:
    """The oracle's own error: max |dk| / |k| between 160 and 320 points per wavelength, over
    CONVERGENCE_ENVS x CONVERGENCE_FREQS_HZ (a mode count that moves is an AssertionError)."""
    import pykrak_oracle as po
    worst = 0.0
    for name in CONVERGENCE_ENVS:
        for f in CONVERGENCE_FREQS_HZ:
            a, b = po.oracle_modes(envs[name], f).k, po.oracle_modes(envs[name], f, 2 * po.CONVERGED_PPW).k
            assert a.size == b.size, (name, f)
            worst = max(worst, float(np.max(np.abs(a - b) / np.abs(b))))
    return worst


# ---- the engine against a closed-form dispersion relation ------------------------------------------

DISPERSION_FREQS_HZ = np.array([100.0, 137.0, 200.0])
DISPERSION_K_RTOL = 1e-11


def lossless(env: Environment) -> Environment:
    return env.replace(water_attenuation_db_wl=0.0, sediment_attenuation_db_wl=0.0, basement_attenuation_db_wl=0.0)


def characteristic(k, f, env):
    """u(0) of the solution that decays in the basement, shot upward with closed-form
    cos/sin through isovelocity sediment and water (complex vertical wavenumbers)."""
    w = 2 * np.pi * f
    c_w = env.ssp[0][1]
    gamma = np.sqrt(k * k - (w / env.basement_speed_m_s) ** 2 + 0j)
    u, du = 1.0 + 0j, -gamma * env.sediment_density_g_cm3 / env.basement_density_g_cm3
    for c, h, rho_ratio in ((env.sediment_speed_m_s, env.sediment_thickness_m, env.water_density_g_cm3 / env.sediment_density_g_cm3),
                            (c_w, env.water_depth_m, None)):
        kz = np.sqrt((w / c) ** 2 - k * k + 0j)
        sinc = np.sinc(kz * h / np.pi) * h  # sin(kz h) / kz
        u, du = u * np.cos(kz * h) - du * sinc, u * kz * np.sin(kz * h) + du * np.cos(kz * h)
        if rho_ratio is not None:
            du = du * rho_ratio
    return u.real


def reference_roots(env, f, n=40000):
    w = 2 * np.pi * f
    k_lo = np.sqrt(modes.CUTOFF_MARGIN) * w / env.basement_speed_m_s
    k_hi = w / min(env.ssp[0][1], env.sediment_speed_m_s)
    ks = np.linspace(k_lo, k_hi, n)
    F = characteristic(ks, f, env)
    idx = np.nonzero(np.sign(F[:-1]) * np.sign(F[1:]) < 0)[0]
    roots = [brentq(characteristic, ks[i], ks[i + 1], args=(f, env), xtol=1e-15, rtol=1e-15) for i in idx]
    return np.sort(roots)[::-1]


def dispersion_environments(n=12, seed=1):
    """n random isovelocity Table 2 seabeds (lossless) and the baseline."""
    rng = np.random.default_rng(seed)
    envs = [BASELINE.replace(
        water_depth_m=rng.uniform(68, 73), sediment_thickness_m=rng.uniform(2, 30),
        sediment_speed_m_s=rng.uniform(1550, 1650), sediment_density_g_cm3=rng.uniform(1.55, 1.7),
        basement_speed_m_s=rng.uniform(1650, 1890)) for _ in range(n)]
    return [lossless(e) for e in envs + [BASELINE]]


def dispersion_agreement(env) -> list[tuple[int, int, float, bool]]:
    """Per frequency of DISPERSION_FREQS_HZ: (the engine's mode count, the dispersion relation's,
    max |k - k_ref| / k_ref where the counts agree (else nan), whether every k is real)."""
    m = modes.solve(env, DISPERSION_FREQS_HZ)
    out = []
    for i, f in enumerate(DISPERSION_FREQS_HZ):
        ref, k = reference_roots(env, f), m.k[i, : m.count[i]]
        rel = float(np.max(np.abs(k.real - ref) / ref, initial=0.0)) if k.size == ref.size else float("nan")
        out.append((int(m.count[i]), int(ref.size), rel, bool(np.all(k.imag == 0))))
    return out


# ---- the engine against its own finer sublayers ----------------------------------------------------

SUBLAYER_FREQS_HZ = np.array([100.0, 137.0, 200.0])
SUBLAYER_4X_RTOL = 1e-7  # 100x below the oracle check's 1e-5
GRADIENT_ENVS = {
    "thermocline": BASELINE.replace(ssp=THERMOCLINE),
    "mid-water minimum": BASELINE.replace(ssp=((0, 1500.0), (30, 1478.0), (70, 1500.0))),
    "slow sediment": BASELINE.replace(sediment_speed_m_s=1460.0, basement_speed_m_s=1700.0),
    "ssp deeper than the water": BASELINE.replace(ssp=((0, 1490.0), (50, 1482.0), (90, 1470.0))),
}


@contextmanager
def magnus_per_wavelength(n):
    """The engine's Magnus sublayer density set to n inside the block (modes.solve reads it per call)."""
    before = modes.MAGNUS_PER_WAVELENGTH
    modes.MAGNUS_PER_WAVELENGTH = n
    try:
        yield
    finally:
        modes.MAGNUS_PER_WAVELENGTH = before


def sublayer_refinement(env, factor: int, freqs=SUBLAYER_FREQS_HZ) -> np.ndarray:
    """|k - k_fine| / |k_fine| of every mode, k_fine solved with `factor` times as many Magnus
    sublayers (an AssertionError where the mode counts differ)."""
    k = modes.solve(env, freqs)
    with magnus_per_wavelength(factor * modes.MAGNUS_PER_WAVELENGTH):
        fine = modes.solve(env, freqs)
    assert fine.count.tolist() == k.count.tolist(), (env, k.count, fine.count)
    return np.abs(k.k - fine.k)[k.valid] / np.abs(fine.k[k.valid])


# ---- the adiabatic track ----------------------------------------------------------------------------

TRACK_FREQS_HZ = np.arange(100.0, 201.0, 10.0)
TRACK_DEPTHS_M = np.arange(2.0, 61.0, 4.0)
TRACK_RANGES_M = np.arange(1000.0, 20001.0, 250.0)
#: the node-rule wedge: a 5 m rise over 2 km (steeper than the paper's 68-73 m over the track)
RULE_WEDGE = (70.0, 65.0, 2000.0)
CONVERGENCE_SPACINGS_M = (200.0, 100.0, 50.0, 25.0, 12.5)
CONVERGENCE_REFERENCE_M = 6.25
#: the tests' bounds: a uniform track against today's field (complex64 round-off; the phase sums over
#: segments in float64), the point by hand, the node rule against nodes 4x as dense
UNIFORM_TRACK_RTOL, HAND_WRITTEN_RTOL, NODE_RULE_RTOL, NODE_RULE_P99_DB = 5e-7, 1e-5, 1e-3, 0.05


def wedge(d0, d1, length, step=None, far=20000.0):
    """Water depth d0 at the receiver to d1 at `length`, flat beyond; nodes only at the corners, or every `step`."""
    r = np.array([0.0, length, far]) if step is None else np.arange(0.0, far + 1, step)
    return Track(tuple(r), tuple(BASELINE.replace(water_depth_m=d0 + (d1 - d0) * min(x, length) / length) for x in r))


def track_field(track):
    return track_pressure(track, TRACK_FREQS_HZ, TRACK_DEPTHS_M, TRACK_RANGES_M)


def relative_difference(p, ref) -> float:
    return float(np.linalg.norm(p - ref) / np.linalg.norm(ref))


def p99_abs_dtl_db(p, ref) -> float:
    return float(np.percentile(np.abs(20 * np.log10(np.abs(p) / np.abs(ref))), 99))


def uniform_track_difference(nodes_m) -> float:
    """max |p_track - p| / max |p| of a track of one environment at `nodes_m` against today's field."""
    env = BASELINE.replace(ssp=THERMOCLINE)
    ref = field.pressure(env, TRACK_FREQS_HZ, TRACK_DEPTHS_M, TRACK_RANGES_M)
    p = track_field(Track(tuple(nodes_m), (env,) * len(nodes_m)))
    assert p.dtype == np.complex64 and p.shape == ref.shape
    return float(np.max(np.abs(p - ref)) / np.max(np.abs(ref)))


def hand_written_difference() -> float:
    """One point by hand against track_pressure, relative: K_m = trapezoids of k_m over the nodes,
    the shapes linear between nodes."""
    tr = Track((0.0, 2000.0, 6000.0), (BASELINE, BASELINE.replace(water_depth_m=72.0),
                                        BASELINE.replace(water_depth_m=69.0, sediment_speed_m_s=1580.0)))
    f, zs, r = 150.0, 20.0, 4500.0
    m = [modes.solve(e, [f]) for e in tr.envs]
    n = min(int(x.count[0]) for x in m)
    k = [x.k[0, :n] for x in m]
    t = (r - 2000.0) / 4000.0
    kr = (1 - t) * k[1] + t * k[2]
    big_k = 0.5 * (k[0] + k[1]) * 2000.0 + 0.5 * (k[1] + kr) * (r - 2000.0)
    phi_s = (1 - t) * m[1].shapes([zs])[0, :n, 0] + t * m[2].shapes([zs])[0, :n, 0]
    phi_r = m[0].shapes([BASELINE.receiver_depth_m])[0, :n, 0]
    ref = field.KRAKEN_FIELD_FACTOR * np.sum(phi_r * phi_s * np.exp(-1j * big_k) / np.sqrt(big_k))
    return float(abs(track_pressure(tr, [f], [zs], [r])[0, 0, 0] - ref) / abs(ref))


def node_rule() -> dict:
    """Track.refined()'s default rule on RULE_WEDGE against nodes 4x as dense: its node count and
    steps, and the field's relative difference and 99th-percentile |dTL|."""
    coarse = wedge(*RULE_WEDGE)
    tr, fine = coarse.refined(), coarse.refined(25.0, 0.0625)
    p, ref = track_field(tr), track_field(fine)
    return {"nodes": len(tr.ranges_m), "max_depth_step_m": float(np.max(np.abs(np.diff(tr.water_depth_m(np.asarray(tr.ranges_m)))))),
            "max_range_step_m_on_the_slope": float(np.max(np.diff(tr.ranges_m)[:20])),
            "relative_difference": relative_difference(p, ref), "p99_abs_dtl_db": p99_abs_dtl_db(p, ref)}


def node_convergence() -> list[dict]:
    """RULE_WEDGE with nodes every CONVERGENCE_SPACINGS_M on the slope against CONVERGENCE_REFERENCE_M."""
    at = lambda s: track_field(wedge(*RULE_WEDGE).refined(s, 1e9, 1e9))  # noqa: E731 (the range spacing alone rules)
    ref = at(CONVERGENCE_REFERENCE_M)
    return [{"spacing_m": s, "relative_difference": relative_difference(at(s), ref)} for s in CONVERGENCE_SPACINGS_M]


def field_agreement(pa, pc) -> dict:
    """Two complex fields of different conventions: their correlation, relative difference after one
    fitted complex factor, and median and 90th-percentile |TL difference|."""
    a, c = np.asarray(pa, complex).ravel(), np.asarray(pc, complex).ravel()
    g = np.vdot(c, a) / np.vdot(c, c)
    tl = np.abs(20 * np.log10(np.abs(a) / np.abs(c)))
    return {"correlation": float(abs(np.vdot(c, a)) / np.linalg.norm(a) / np.linalg.norm(c)),
            "relative_difference": float(np.linalg.norm(a - g * c) / np.linalg.norm(a)),
            "factor": [float(g.real), float(g.imag)], "median_abs_dtl_db": float(np.median(tl)),
            "p90_abs_dtl_db": float(np.percentile(tl, 90))}
