"""The observation model: what a hydrophone records of a replica, shared by the evaluation sets,
training-time augmentation and the simulated sea trial. Arrays are (..., F), frequency last.

Source spectrum (Sec. III D 3): the received field is S(f) p(f). `source_spectrum` is the paper's
test spectrum |S(f)| = 2 + sin(2 pi f / 90 Hz) + u_f, u_f uniform in (0, 1), one draw per
frequency; `random_spectra` draws one of the same family per sample (period and phase drawn too)
for augmentation.

Noise (Eq. 13): SNR = 10 log10(||p||_2^2 / sigma^2) with p over the F frequencies. We read sigma^2
as the noise power over the whole band, the same normalization as the signal: each frequency gets
circular complex Gaussian noise of variance sigma^2 / F, so SNR is also the ratio of the mean
signal power per frequency to the noise variance per frequency. (Read as a per-frequency variance,
SNR would be 10 log10(F) = 20 dB lower per frequency.) sigma^2 is set per sample, i.e. per source
position, as the paper does. Because the noise is circular, |p + n| has the same distribution for
p and for |p| (zero phase): training draws it on the stored magnitudes (`noisy_magnitudes`).
"""
from __future__ import annotations

import numpy as np

from datagen.problem.suite_prior import PRIOR

NOISE_CONVENTION = "sigma^2 of Eq. 13 is the noise power over the band: variance sigma^2/F per frequency"
SPECTRUM_PERIOD_HZ = 90.0  # Sec. III D 3
RANDOM_PERIOD_HZ = (60.0, 120.0)  # the span `random_spectra` draws periods from


def source_spectrum(freqs_hz, rng: np.random.Generator) -> np.ndarray:
    """|S(f)| of Sec. III D 3 (float32, (F,))."""
    f = np.asarray(freqs_hz, float)
    return (2 + np.sin(2 * np.pi * f / SPECTRUM_PERIOD_HZ) + rng.uniform(0, 1, f.shape)).astype(np.float32)


def random_spectra(freqs_hz, n: int, rng: np.random.Generator) -> np.ndarray:
    """n source spectra (float32, (n, F)) of the Sec. III D 3 family, 2 + sin(2 pi f / P + phi) + u_f,
    with P uniform in RANDOM_PERIOD_HZ and phi uniform in [0, 2 pi) per spectrum: all >= 1."""
    f = np.asarray(freqs_hz, float)
    period = rng.uniform(*RANDOM_PERIOD_HZ, (n, 1))
    phase = rng.uniform(0, 2 * np.pi, (n, 1))
    return (2 + np.sin(2 * np.pi * f / period + phase) + rng.uniform(0, 1, (n, len(f)))).astype(np.float32)


def ship_spectrum(freqs_hz, rng: np.random.Generator) -> np.ndarray:
    """A towing ship's radiated spectrum (F,): log-normal per frequency (the mismatch suite's
    PRIOR["ship"]["spectrum_log_sd"]), a machine's rough broadband spectrum, not the towed source's
    family; the suite's ship factor and the sea trial's ship both draw it here."""
    return np.exp(rng.normal(0, PRIOR["ship"]["spectrum_log_sd"], np.shape(freqs_hz)))


def noise(p, snr_db, rng: np.random.Generator) -> np.ndarray:
    """Circular complex Gaussian noise (complex64, shaped like p) at SNR snr_db (dB; a scalar, or
    one per sample broadcasting against p's leading axes) per sample, in the reading of Eq. 13 above."""
    p = np.asarray(p)
    power = np.sum(np.abs(p.astype(np.complex128)) ** 2, axis=-1, keepdims=True)
    snr = np.asarray(snr_db, float)[..., None] if np.ndim(snr_db) else snr_db
    std = np.sqrt(power / 10 ** (snr / 10) / p.shape[-1] / 2)  # per real component
    return (std * (rng.standard_normal(p.shape) + 1j * rng.standard_normal(p.shape))).astype(np.complex64)


def observe(p, spectrum=None, snr_db=None, rng: np.random.Generator | None = None):
    """(received S p + n, the noise n or None): the field p shaped by a source spectrum (F,) or (..., F)
    if given, then noise at snr_db if given (the SNR of the shaped signal)."""
    received = p if spectrum is None else p * spectrum
    n = None if snr_db is None else noise(received, snr_db, rng)
    return (received if n is None else received + n), n


def noisy_magnitudes(mag, snr_db, rng: np.random.Generator) -> np.ndarray:
    """|q + n| (float32) for magnitudes q (..., F) and circular noise at snr_db per sample: the
    distribution of |p + n| for any p with |p| = q."""
    q = np.asarray(mag, np.float32)
    return np.abs(q + noise(q, snr_db, rng))
