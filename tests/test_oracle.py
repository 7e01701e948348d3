"""datagen.physics.modes.solve and datagen.physics.field.pressure against the converged pykrak oracle.

Run with -rP (or -s) to see the measured accuracy lines. pykrak is GPL-3 and used here only.
"""
import numpy as np
import pytest

pytest.importorskip("pykrak", reason="pykrak (the GPL-3 test oracle, `pip install pykrak==3.0.1`) is not importable")

import physics_checks as pc  # noqa: E402  (pytest puts tests/ on sys.path: no __init__.py here)
import pykrak_oracle as po  # noqa: E402

from datagen.physics.environment import Layer  # noqa: E402

ENVS = pc.oracle_environments()


@pytest.fixture(scope="module")
def comparison():
    """One engine call per environment, one pykrak run per environment and frequency."""
    out, t_engine, t_oracle = pc.against_oracle(ENVS)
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
    worst = pc.oracle_convergence(ENVS)
    print(f"\noracle 160 vs 320 points per wavelength: max |dk|/|k| = {worst:.2e}")
    assert worst < 5e-6


def test_modes_match_oracle(comparison):
    """Same trapped-mode count at every frequency and |k - k_ref| / |k_ref| <= 1e-5 for every mode."""
    s, failures = pc.mode_agreement(comparison)
    print(f"\nmodes: {s['environments']} environments, {s['modes']} modes; max |k - k_ref|/|k_ref| = {s['max_rel_k']:.2e} "
          f"({s['max_rel_k_where']}; real part {s['max_rel_k_real']:.2e}, imaginary part {s['max_rel_k_imag']:.2e}); "
          f"oracle modes with k^2 within 1e-4 of the cutoff: {s['oracle_modes_near_cutoff']}")
    assert not failures, report(f"{len(failures)} mismatches (max rel {s['max_rel_k']:.2e})", failures)


def test_tl_matches_oracle(comparison):
    """TL = -20 log10 |p| on 30 depths x 191 ranges within 0.1 dB at the 99th percentile of |dTL|,
    and the complex field (sign, convention) correlating with the oracle's at 1-2 km."""
    s, failures = pc.tl_agreement(comparison)
    print(f"\nTL: {s['environments']} environments x {len(s['freqs_hz'])} frequencies x {s['depths']} x "
          f"{s['ranges']}: |dTL| p99 {s['p99_db']:.4f} dB, p99.9 {s['p999_db']:.4f} dB, max {s['max_db']:.3f} dB")
    assert not failures, report(f"{len(failures)} failures", failures)
