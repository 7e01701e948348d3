"""The observation model (datagen.problem.observation): Eq. 13 noise at the requested SNR, on complex
fields and on stored magnitudes alike, and source spectra."""
import numpy as np
import pytest

from datagen.problem.observation import (
    noise,
    noisy_magnitudes,
    observe,
    random_spectra,
    source_spectrum,
)

F = 101


def field(n, rng):
    return ((rng.standard_normal((n, F)) + 1j * rng.standard_normal((n, F))) * rng.uniform(0.1, 10, (n, 1))
            ).astype(np.complex64)


@pytest.mark.parametrize("snr_db", [5.0, 20.0])
def test_noise_has_the_requested_snr_per_sample(snr_db):
    rng = np.random.default_rng(0)
    p = field(4000, rng)
    n = noise(p, snr_db, rng)
    ratio = np.sum(np.abs(p) ** 2, -1) / np.sum(np.abs(n) ** 2, -1)  # Eq. 13, sample by sample
    assert abs(10 * np.log10(ratio.mean()) - snr_db) < 0.1
    assert abs(np.mean(n.real ** 2) - np.mean(n.imag ** 2)) < 0.02 * np.mean(np.abs(n) ** 2)  # circular


def test_per_sample_snrs_broadcast():
    rng = np.random.default_rng(1)
    p = field(3000, rng)
    snr = rng.uniform(0, 30, 3000)
    n = noise(p, snr, rng)
    measured = 10 * np.log10(np.sum(np.abs(p) ** 2, -1) / np.sum(np.abs(n) ** 2, -1))
    assert abs(np.mean(measured - snr)) < 0.2 and np.corrcoef(measured, snr)[0, 1] > 0.95


def test_noise_on_magnitudes_matches_noise_on_the_complex_field():
    """Circular noise: |p + n| and ||p| + n| have one distribution, so training can draw it on |p|."""
    rng = np.random.default_rng(2)
    p = np.repeat(field(1, rng), 20000, axis=0)
    a = np.abs(observe(p, snr_db=10.0, rng=rng)[0])
    b = noisy_magnitudes(np.abs(p), 10.0, rng)
    assert b.dtype == np.float32
    np.testing.assert_allclose(a.mean(0), b.mean(0), rtol=0.02)
    np.testing.assert_allclose(a.std(0), b.std(0), rtol=0.05)


def test_spectra_are_positive_and_the_paper_one_is_seeded():
    f = np.arange(100, 201.0)
    s = source_spectrum(f, np.random.default_rng(0))
    assert s.shape == (F,) and np.array_equal(s, source_spectrum(f, np.random.default_rng(0)))
    assert 1 <= s.min() and s.max() <= 4
    r = random_spectra(f, 500, np.random.default_rng(3))
    assert r.shape == (500, F) and r.min() >= 1 and r.max() <= 4
    assert np.std(r[:, 0]) > 0.3  # they differ from sample to sample
    shaped, n = observe(field(2, np.random.default_rng(4)), spectrum=s)
    assert n is None and shaped.shape == (2, F)
