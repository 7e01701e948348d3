"""Point-source pressure at the receiver, summed over the trapped modes.

KRAKEN FIELD's normalization (pressure re the free-field value at 1 m, so TL = -20 log10|p|
dB re 1 m), with its convention exp(-i k r), Im k < 0, and no 1/rho(z_s) factor:

    p(f, z_s, r) = i sqrt(2 pi) exp(i pi/4) sum_m phi_m(z_s) phi_m(z_r) exp(-i k_m r) / sqrt(k_m r)

The phase k r reaches 1.7e4 rad at 20 km, so it is formed in float64 (complex128); only the
final sum is complex64.
"""
from __future__ import annotations

import cmath

import numpy as np
from numba import njit

from datagen.common.errors import ConfigError, check_range
from datagen.physics.environment import Environment
from datagen.physics.modes import Modes, solve

KRAKEN_FIELD_FACTOR = 1j * np.sqrt(2 * np.pi) * np.exp(1j * np.pi / 4)


def check_positions(env: Environment, source_depths_m, ranges_m, depth_field="source_depths",
                    range_field="ranges", range_unit=("m", 1.0)):
    """Sources must sit in the water (0, depth) and ranges be positive, before any work. Errors
    name the caller's fields; range_unit (name, metres per unit) says how the user gave ranges."""
    for i, z in enumerate(np.atleast_1d(source_depths_m)):
        check_range(f"{depth_field}[{i}]", z, 0, env.water_depth_m, lo_open=True, hi_open=True,
                    unit=f"m (in the water of depth {env.water_depth_m:g} m)")
    unit, per = range_unit
    for i, r in enumerate(np.atleast_1d(ranges_m)):
        check_range(f"{range_field}[{i}]", r / per, 0, None, lo_open=True, unit=unit)


@njit(cache=True)
def _phasor_kernel(k, r, weight, out):
    """out[f, m, j] = weight[j] exp(-i k r_j) / sqrt(k), complex64, from a complex128 running
    product: exp(-i k dr) is recomputed only where the range step changes. The modes of a
    frequency advance together, each range step one multiply per mode, in real and imaginary
    parts of their own: the products are independent, so they vectorize and overlap, where one
    mode's chain of 191 dependent complex multiplies ran at the multiplier's latency."""
    F, M = k.shape
    pr, pi = np.empty(M), np.empty(M)
    sr, si = np.empty(M), np.empty(M)
    for f in range(F):
        n = M  # trailing zeros (the padding past a frequency's trapped modes) are skipped
        while n > 0 and k[f, n - 1] == 0:
            n -= 1
        out[f, n:, :] = 0
        for m in range(n):  # a zero k inside the row stays an all-zero mode: phasor and step 0
            km = k[f, m]
            ph = cmath.exp(-1j * km * r[0]) / cmath.sqrt(km) if km != 0 else 0j
            pr[m], pi[m] = ph.real, ph.imag
            sr[m], si[m] = (1.0, 0.0) if km != 0 else (0.0, 0.0)  # a first step of 0 m keeps the phasor
        dr = 0.0
        for j in range(len(r)):
            if j > 0:
                if r[j] - r[j - 1] != dr:
                    dr = r[j] - r[j - 1]
                    for m in range(n):
                        st = cmath.exp(-1j * k[f, m] * dr) if k[f, m] != 0 else 0j
                        sr[m], si[m] = st.real, st.imag
                for m in range(n):
                    a, b = pr[m], pi[m]
                    pr[m] = a * sr[m] - b * si[m]
                    pi[m] = a * si[m] + b * sr[m]
            w = weight[j]
            for m in range(n):
                out[f, m, j] = w * complex(pr[m], pi[m])


def range_phasors(k, ranges_m) -> np.ndarray:
    """KRAKEN's range factor i sqrt(2 pi) exp(i pi/4) exp(-i k r) / sqrt(k r) for k (F, M) and
    ranges (R,) -> (F, M, R) complex64; the phase is carried in float64 (rounding grows as
    R * 1e-16 along the grid) and only the result is rounded to single precision."""
    k = np.ascontiguousarray(np.atleast_2d(k), dtype=np.complex128)
    r = np.ascontiguousarray(ranges_m, dtype=np.float64)
    out = np.empty(k.shape + r.shape, np.complex64)
    _phasor_kernel(k, r, KRAKEN_FIELD_FACTOR / np.sqrt(r), out)
    return out


@njit(cache=True)
def _modulus_kernel(p, out):
    """(F, Z, 2R) interleaved re/im -> |p| as (Z, R, F), in one pass. A row's moduli are taken into a
    contiguous buffer first, where the float32 square roots vectorize, and only then spread over
    out's frequency-last layout (a square root per strided store ran at half the speed); float32's
    sqrt equals the float64 one rounded, so the values are the same."""
    F, Z, R2 = p.shape
    row = np.empty(R2 // 2, np.float32)
    for f in range(F):
        for z in range(Z):
            pz = p[f, z]
            for j in range(R2 // 2):
                re, im = pz[2 * j], pz[2 * j + 1]
                row[j] = np.sqrt(re * re + im * im)
            for j in range(R2 // 2):
                out[z, j, f] = row[j]


def _modal_sum(modes: Modes, source_depths_m, ranges_m) -> np.ndarray:
    """(F, Z, 2R) float32: real and imaginary parts of the field, interleaved along ranges."""
    phi = modes.shapes(np.append(np.asarray(source_depths_m, float), modes.env.receiver_depth_m))
    amp = (phi[:, :, :-1] * phi[:, :, -1:]).transpose(0, 2, 1).astype(np.float32)  # (F, Z, M): phi(z_s) phi(z_r)
    ph = range_phasors(modes.k, ranges_m).view(np.float32)  # (F, M, 2R)
    # real amplitudes times complex phasors: a real matmul over interleaved (re, im) pairs, one per
    # run of frequencies with as many trapped modes, over those modes only (not the padding)
    count = modes.count
    out = np.empty((amp.shape[0], amp.shape[1], ph.shape[2]), np.float32)
    edges = np.flatnonzero(np.diff(count)) + 1
    for f0, f1 in zip(np.r_[0, edges], np.r_[edges, len(count)]):
        n = int(count[f0])
        if n:
            np.matmul(amp[f0:f1, :, :n], ph[f0:f1, :n], out=out[f0:f1])
        else:
            out[f0:f1] = 0
    return out


def modal_sum(modes: Modes, source_depths_m, ranges_m) -> np.ndarray:
    """Field (F, Z, R) complex64 from already solved modes, frequency first as the sum makes it:
    for datagen.problem.features.features_frequency_major, which takes |p| and Eqs. 2-4 from it
    without a transposed copy."""
    return _modal_sum(modes, source_depths_m, ranges_m).view(np.complex64)


def pressure_from_modes(modes: Modes, source_depths_m, ranges_m) -> np.ndarray:
    """Field (Z, R, F) complex64 from already solved modes: one spectrum per (source depth, range),
    frequency last, the layout of the features, the shards and every caller."""
    return np.ascontiguousarray(modal_sum(modes, source_depths_m, ranges_m).transpose(1, 2, 0))


def magnitudes_from_modes(modes: Modes, source_depths_m, ranges_m) -> np.ndarray:
    """|p| as samples (Z, R, F) float32: one spectrum per (source depth, range), frequency last,
    the layout the features (Eqs. 2-4) and the shards use."""
    p = _modal_sum(modes, source_depths_m, ranges_m)
    out = np.empty((p.shape[1], p.shape[2] // 2, p.shape[0]), np.float32)
    _modulus_kernel(p, out)
    return out


def pressure(env: Environment, freqs_hz, source_depths_m, ranges_m) -> np.ndarray:
    """Complex pressure (Z, R, F) complex64 at the receiver for every source depth (m), range (m)
    and frequency (Hz)."""
    freqs_hz = np.atleast_1d(np.asarray(freqs_hz, float))
    if len(freqs_hz) == 0:
        raise ConfigError("freqs", [], "at least one frequency")
    for i, f in enumerate(freqs_hz):
        check_range(f"freqs[{i}]", f, 0, None, lo_open=True, unit="Hz")
    check_positions(env, source_depths_m, ranges_m)
    return pressure_from_modes(solve(env, freqs_hz), source_depths_m, ranges_m)


def transmission_loss_db(p) -> np.ndarray:
    """TL = -20 log10 |p| (dB re 1 m); an exact zero gives +inf."""
    with np.errstate(divide="ignore"):
        return -20 * np.log10(np.abs(p))
