"""datagen.physics.modes.solve and datagen.physics.field.pressure against the converged pykrak oracle.

Run with -rP (or -s) to see the measured accuracy lines. pykrak is GPL-3 and used here only.
"""
import time

import numpy as np
import pytest

pytest.importorskip("pykrak", reason="pykrak (the GPL-3 test oracle, `pip install pykrak==3.0.1`) is not importable")

import pykrak_oracle as po  # noqa: E402  (pytest puts tests/ on sys.path: no __init__.py here)

from datagen.physics.environment import BASELINE, Environment, Layer
from datagen.problem.grids import RANGES_M, SOURCE_DEPTHS_M

SEED = 20190604
N_RANDOM = 120
MODE_FREQS_HZ = (100.0, 150.0, 200.0)  # plus one random frequency per environment
TL_FREQS_HZ = (100.0, 150.0, 200.0)
K_REL_TOL = 1e-5
NEAR_CUTOFF = 1.0001  # k^2 within 1e-4 of the cutoff: where pykrak's 1e-5 exclusion band and mesh decide
TL_P99_TOL_DB = 0.1
PHASE_MAX_RANGE_M = 2e3  # complex comparison only this close: a 1e-6 k error keeps k r error < 0.01 rad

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


def prior_environments(n, seed):
    """Environments of the profile-varied training grid (configs/paper-ssp.yaml): drawn columns over
    Table 2 seabeds, what the -ssp datasets are made of."""
    from datagen.problem.grids import load_config
    grid = load_config("paper-ssp").grid
    picks = np.random.default_rng(seed).choice(len(grid), n, replace=False)
    return {f"ssp-prior-{int(i)}": grid.environment(int(i)) for i in picks}


ENVS = {**special_environments(), **{f"random{i:03d}": e for i, e in enumerate(random_environments(N_RANDOM, SEED))}}


def mode_freqs(name):
    rng = np.random.default_rng([SEED, sum(map(ord, name))])
    return np.array(MODE_FREQS_HZ + (float(rng.uniform(100.0, 200.0)),))


@pytest.fixture(scope="module")
def engine():
    """The lead's engine; a missing module is an error here, not a skip."""
    from datagen.physics.field import pressure
    from datagen.physics.modes import solve
    return solve, pressure


@pytest.fixture(scope="module")
def comparison(engine):
    """One engine call per environment, one pykrak run per environment and frequency."""
    solve, pressure = engine
    out, t_engine, t_oracle = {}, 0.0, 0.0
    for name, env in ENVS.items():
        freqs = mode_freqs(name)
        t0 = time.perf_counter()
        modes = solve(env, freqs)
        p = np.moveaxis(pressure(env, TL_FREQS_HZ, SOURCE_DEPTHS_M, RANGES_M), -1, 0)  # (F, Z, R) as the oracle's
        t1 = time.perf_counter()
        penv, layers = po.environment_env(env), env.layers()
        ref = [po.modes_of(penv, layers, f, po.CONVERGED_PPW) for f in freqs]
        p_ref = np.stack([po.field_of(ref[list(freqs).index(f)], f, SOURCE_DEPTHS_M, env.receiver_depth_m, RANGES_M)
                          for f in TL_FREQS_HZ])
        t_oracle += time.perf_counter() - t1
        t_engine += t1 - t0
        out[name] = dict(env=env, freqs=freqs, modes=modes, ref=ref, p=p, p_ref=p_ref)
    print(f"\n{len(ENVS)} environments: engine {t_engine:.1f} s, pykrak {t_oracle:.1f} s")
    return out


def report(title, failures, shown=40):
    """Failure lines, then the environments they name (each once)."""
    names = dict.fromkeys(line.split(" ", 1)[0] for line in failures[:shown])
    return "\n".join([title + ":", *failures[:shown], *(["..."] if len(failures) > shown else []),
                      "environments:", *(f"{n}: {ENVS[n]!r}" for n in names)])


def test_oracle_ideal_waveguide():
    """Oracle conventions against the closed form: pressure-release top and bottom, lossy water.

    k_m^2 = kw^2 - (m pi / D)^2 and phi_m = sqrt(2 / D) sin(m pi z / D) exactly; the field against the
    image sum of the Green's function G = exp(-i kw R) / (4 pi R) (the exp(+i omega t) convention):
    the oracle's field is -4 pi G, up to pykrak's far-field Hankel form with sqrt(Re k) (a few 1e-4)."""
    depth_m, c, f, att = 70.0, 1500.0, 117.0, 0.02
    lay = Layer(np.array([0.0, depth_m]), np.array([c, c]), 1.0, att)
    m = po.modes_of(po.pykrak_env([lay], 1e4, 0.0, 0.0), [lay], f, po.CONVERGED_PPW)
    omega = 2 * np.pi * f
    kw = omega / (c * (1 + 1j * att / (40 * np.pi * np.log10(np.e))))  # dB/wavelength -> complex speed
    n = np.arange(1, m.k.size + 1)
    assert m.k.size == int(kw.real * depth_m / np.pi)
    np.testing.assert_allclose(m.k, np.sqrt(kw**2 - (n * np.pi / depth_m) ** 2), rtol=1e-8)
    assert np.all(m.k.imag < 0)
    exact = np.sqrt(2 / depth_m) * np.sin(np.outer(m.depth_m, n) * np.pi / depth_m)
    np.testing.assert_allclose(np.abs(m.phi), np.abs(exact), atol=1e-6)
    np.testing.assert_allclose(np.trapezoid(m.phi**2, m.depth_m, axis=0), 1.0, rtol=1e-4)

    zs, zr, r = np.array([23.0]), 61.0, np.array([1e3, 3e3, 5e3])
    g = 0
    for j in range(-500, 501):
        for sign, z_image in ((1, 2 * j * depth_m + zs[0]), (-1, 2 * j * depth_m - zs[0])):
            dist = np.hypot(r, zr - z_image)
            g = g + sign * np.exp(-1j * kw * dist) / (4 * np.pi * dist)
    p = po.field_of(m, f, zs, zr, r)[0]
    np.testing.assert_allclose(p / (-4 * np.pi * g), 1.0, atol=2e-3)


def test_oracle_basement_terms():
    """The oracle's normalization and attenuation, basement terms included, are KRAKEN's (module doc):
    layers' integral of phi^2/rho + phi_b^2/rho_b Re(1/(2 gamma~)) = 1, and
    Im k^2 = omega^2 sum Im(1/c~^2) integral phi^2/rho - Im(gamma~) phi_b^2/rho_b, with
    gamma~ = sqrt(Re k^2 - omega^2/c~_b^2). Checked on a mode close to the cutoff (random069, 200 Hz)."""
    env, f = ENVS["random069"], 200.0
    m = po.oracle_modes(env, f)
    w2, rho_b = (2 * np.pi * f) ** 2, env.basement_density_g_cm3
    slow2 = lambda c, a: 1 / (c * (1 + 1j * a / (40 * np.pi * np.log10(np.e)))) ** 2  # noqa: E731
    gamma = np.sqrt((m.k**2).real - w2 * slow2(env.basement_speed_m_s, env.basement_attenuation_db_wl))
    assert np.min(gamma.real) < 0.03 and np.max(gamma.imag / gamma.real) > 0.5  # Im gamma~ ~ Re gamma~
    water, sed = m.depth_m <= env.water_depth_m, m.depth_m >= env.water_depth_m  # the interface is in both
    water_sed = [np.trapezoid(m.phi[water] ** 2, m.depth_m[water], axis=0),
                 np.trapezoid(m.phi[sed] ** 2, m.depth_m[sed], axis=0) / env.sediment_density_g_cm3]
    phi_b2 = m.phi[-1] ** 2 / rho_b
    np.testing.assert_allclose(sum(water_sed) + phi_b2 * np.real(1 / (2 * gamma)), 1.0, atol=1e-4)
    im_k2 = w2 * slow2(env.sediment_speed_m_s, env.sediment_attenuation_db_wl).imag * water_sed[1] \
        - gamma.imag * phi_b2
    np.testing.assert_allclose(im_k2, (m.k**2).imag, rtol=5e-4)


def test_oracle_converged():
    """160 points per wavelength is converged: k moves by < 5e-6 (relative) going to 320."""
    worst = 0.0
    for name in ("baseline", "thermocline", "deep-ssp-cut", *(f"random{i:03d}" for i in range(8))):
        for f in (100.0, 200.0):
            a, b = po.oracle_modes(ENVS[name], f).k, po.oracle_modes(ENVS[name], f, 2 * po.CONVERGED_PPW).k
            assert a.size == b.size, (name, f)
            worst = max(worst, float(np.max(np.abs(a - b) / np.abs(b))))
    print(f"\noracle 160 vs 320 points per wavelength: max |dk|/|k| = {worst:.2e}")
    assert worst < 5e-6


def test_modes_match_oracle(comparison):
    """Same trapped-mode count at every frequency and |k - k_ref| / |k_ref| <= 1e-5 for every mode."""
    failures, worst, checked, near, worst_re, worst_im = [], (0.0, None), 0, 0, 0.0, 0.0
    for name, c in comparison.items():
        env, modes = c["env"], c["modes"]
        for i, f in enumerate(c["freqs"]):
            k = np.asarray(modes.k[i, : int(modes.count[i])], np.complex128)
            k = k[np.argsort(-k.real, kind="stable")]
            k_ref = c["ref"][i].k
            near += int(po.near_cutoff(env, f, k_ref, NEAR_CUTOFF).sum())
            if k.size != k_ref.size:
                extra = k[k_ref.size:] if k.size > k_ref.size else k_ref[k.size:]
                why = ("(near the cutoff: pykrak drops modes with k^2 within 1e-5 of it, on its own mesh)"
                       if po.near_cutoff(env, f, extra, NEAR_CUTOFF).all() else "")
                failures.append(f"{name} f={f:g} Hz: {k.size} modes, oracle {k_ref.size}; unmatched {extra} {why}")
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
    print(f"\nmodes: {len(comparison)} environments, {checked} modes; max |k - k_ref|/|k_ref| = {worst[0]:.2e} "
          f"({worst[1]}; real part {worst_re:.2e}, imaginary part {worst_im:.2e}); "
          f"oracle modes with k^2 within 1e-4 of the cutoff: {near}")
    assert not failures, report(f"{len(failures)} mismatches (max rel {worst[0]:.2e})", failures)


def test_tl_matches_oracle(comparison):
    """TL = -20 log10 |p| on 30 depths x 191 ranges within 0.1 dB at the 99th percentile of |dTL|,
    and the complex field (sign, convention) correlating with the oracle's at 1-2 km."""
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
    print(f"\nTL: {len(comparison)} environments x {len(TL_FREQS_HZ)} frequencies x {SOURCE_DEPTHS_M.size} x "
          f"{RANGES_M.size}: |dTL| p99 {np.percentile(d, 99):.4f} dB, p99.9 {np.percentile(d, 99.9):.4f} dB, "
          f"max {d.max():.3f} dB")
    assert not failures, report(f"{len(failures)} failures", failures)
