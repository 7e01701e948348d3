"""The mode solver against an independent dispersion relation, and its own invariants."""
import numpy as np
import pytest
from scipy.integrate import simpson

import physics_checks as pc  # pytest puts tests/ on sys.path: no __init__.py here
from datagen.physics import modes
from datagen.physics.environment import BASELINE

GRADIENT_ENVS = pc.GRADIENT_ENVS


@pytest.mark.parametrize("env", pc.dispersion_environments())
def test_count_and_wavenumbers_match_an_independent_dispersion_relation(env):
    for f, (count, ref_count, rel, real) in zip(pc.DISPERSION_FREQS_HZ, pc.dispersion_agreement(env)):
        assert count == ref_count, f"{f} Hz: {count} modes, dispersion relation has {ref_count}"
        assert real and rel <= pc.DISPERSION_K_RTOL, (f, rel)


@pytest.mark.parametrize("name", GRADIENT_ENVS)
def test_modes_are_orthonormal(name):
    """integral(phi_m phi_n / rho dz) = delta_mn over water, sediment and the basement tail:
    checks the shapes of both sweeps, their matching and the normalization. Lossless: KRAKEN's
    halfspace condition Re sqrt(k^2 - omega^2/c~^2) makes lossy modes orthogonal only to ~1e-5."""
    env = pc.lossless(GRADIENT_ENVS[name])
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
def test_magnus_sublayers_are_converged(name):
    assert np.max(pc.sublayer_refinement(GRADIENT_ENVS[name], 4)) <= pc.SUBLAYER_4X_RTOL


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
