"""The mode solver against an independent dispersion relation, and its own invariants."""
import numpy as np
import pytest
from scipy.integrate import simpson
from scipy.optimize import brentq

from datagen.physics import modes
from datagen.physics.environment import BASELINE, Environment

FREQS = np.array([100.0, 137.0, 200.0])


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


def random_envs(n, seed):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        yield BASELINE.replace(
            water_depth_m=rng.uniform(68, 73), sediment_thickness_m=rng.uniform(2, 30),
            sediment_speed_m_s=rng.uniform(1550, 1650), sediment_density_g_cm3=rng.uniform(1.55, 1.7),
            basement_speed_m_s=rng.uniform(1650, 1890))


@pytest.mark.parametrize("env", list(random_envs(12, seed=1)) + [BASELINE])
def test_count_and_wavenumbers_match_an_independent_dispersion_relation(env):
    env = lossless(env)
    m = modes.solve(env, FREQS)
    for i, f in enumerate(FREQS):
        ref = reference_roots(env, f)
        assert m.count[i] == len(ref), f"{f} Hz: {m.count[i]} modes, dispersion relation has {len(ref)}"
        k = m.k[i, : m.count[i]]
        assert np.all(k.imag == 0)
        np.testing.assert_allclose(k.real, ref, rtol=1e-11)


GRADIENT_ENVS = {
    "thermocline": BASELINE.replace(ssp=((0, 1520.0), (15, 1520.0), (35, 1480.0), (70, 1478.0))),
    "mid-water minimum": BASELINE.replace(ssp=((0, 1500.0), (30, 1478.0), (70, 1500.0))),
    "slow sediment": BASELINE.replace(sediment_speed_m_s=1460.0, basement_speed_m_s=1700.0),
    "ssp deeper than the water": BASELINE.replace(ssp=((0, 1490.0), (50, 1482.0), (90, 1470.0))),
}


@pytest.mark.parametrize("name", GRADIENT_ENVS)
def test_modes_are_orthonormal(name):
    """integral(phi_m phi_n / rho dz) = delta_mn over water, sediment and the basement tail:
    checks the shapes of both sweeps, their matching and the normalization. Lossless: KRAKEN's
    halfspace condition Re sqrt(k^2 - omega^2/c~^2) makes lossy modes orthogonal only to ~1e-5."""
    env = lossless(GRADIENT_ENVS[name])
    m = modes.solve(env, [150.0])
    n = m.count[0]
    assert n >= 5
    gram = np.zeros((n, n))
    for top, bottom, rho in ((0.0, env.water_depth_m, env.water_density_g_cm3),
                             (env.water_depth_m, env.bottom_depth_m, env.sediment_density_g_cm3)):
        z = np.linspace(top, bottom, 8001)
        phi = m.shapes(z)[0, :n]
        gram += simpson(phi[:, None, :] * phi[None, :, :], x=z) / rho
    slow2_b = modes.complex_slowness2(env.basement_speed_m_s, env.basement_attenuation_db_wl)
    gamma = modes.basement_decay(m._lam[0, :n], (2 * np.pi * 150.0) ** 2, slow2_b)
    phi_b = m.shapes([env.bottom_depth_m])[0, :n, 0]
    gram += np.outer(phi_b, phi_b) / (env.basement_density_g_cm3 * (gamma[:, None] + gamma[None, :]))
    np.testing.assert_allclose(gram, np.eye(n), atol=1e-6)


@pytest.mark.parametrize("name", GRADIENT_ENVS)
def test_magnus_sublayers_are_converged(name, monkeypatch):
    env = GRADIENT_ENVS[name]
    k = modes.solve(env, FREQS).k
    monkeypatch.setattr(modes, "MAGNUS_PER_WAVELENGTH", 4 * modes.MAGNUS_PER_WAVELENGTH)
    fine = modes.solve(env, FREQS)
    assert fine.k.shape == k.shape
    np.testing.assert_allclose(k, fine.k, rtol=1e-7)  # 100x below the 1e-5 budget


def test_mode_count_grows_with_frequency_and_phase_speeds_are_trapped():
    m = modes.solve(BASELINE, np.arange(100.0, 201.0))
    assert np.all(np.diff(m.count) >= 0)
    c = m.phase_speed_m_s[m.valid]
    assert np.all((c > 1480.0) & (c < BASELINE.basement_speed_m_s))
    assert np.all(m.k.imag[m.valid] < 0)  # KRAKEN's exp(-i k r): decaying
    assert np.all(m.k[~m.valid] == 0)


def test_attenuation_is_first_order_in_the_loss():
    """Im k scales linearly with the attenuation of every layer (perturbation theory)."""
    env = BASELINE
    double = env.replace(sediment_attenuation_db_wl=2 * env.sediment_attenuation_db_wl,
                         basement_attenuation_db_wl=2 * env.basement_attenuation_db_wl)
    a, b = modes.solve(env, [150.0]), modes.solve(double, [150.0])
    n = a.count[0]
    np.testing.assert_allclose(b.k.imag[0, :n], 2 * a.k.imag[0, :n], rtol=1e-3)


def test_no_trapped_mode_when_the_basement_is_the_slowest_medium():
    env = BASELINE.replace(sediment_speed_m_s=1450.0, basement_speed_m_s=1440.0)
    m = modes.solve(env, [150.0])
    assert m.count.tolist() == [0] and m.k.shape == (1, 0)
