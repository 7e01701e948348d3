"""Point-source pressure at the receiver, summed over the trapped modes.

KRAKEN FIELD's normalization (pressure re the free-field value at 1 m, so TL = -20 log10|p|
dB re 1 m), with its convention exp(-i k r), Im k < 0, and no 1/rho(z_s) factor:

    p(f, z_s, r) = i sqrt(2 pi) exp(i pi/4) sum_m phi_m(z_s) phi_m(z_r) exp(-i k_m r) / sqrt(k_m r)

The phase k r reaches 1.7e4 rad at 20 km, so it is formed in float64 (complex128); only the
final sum is complex64.
"""
from __future__ import annotations

import numpy as np

from .environment import Environment
from .errors import ConfigError, check_range
from .modes import Modes, solve

KRAKEN_FIELD_FACTOR = 1j * np.sqrt(2 * np.pi) * np.exp(1j * np.pi / 4)


def check_positions(env: Environment, source_depths_m, ranges_m):
    """Sources must sit in the water (0, depth) and ranges be positive, before any work."""
    for i, z in enumerate(np.atleast_1d(source_depths_m)):
        check_range(f"source_depths[{i}]", z, 0, env.water_depth_m, lo_open=True, hi_open=True,
                    unit=f"m (in the water of depth {env.water_depth_m:g} m)")
    for i, r in enumerate(np.atleast_1d(ranges_m)):
        check_range(f"ranges[{i}]", r, 0, None, lo_open=True, unit="m")


def range_phasors(k, ranges_m) -> np.ndarray:
    """exp(-i k r) / sqrt(k) for k (..., M) and ranges (R,) -> (..., M, R) complex128
    (the 1/sqrt(r) spreading is left to the caller, who applies it in single precision).

    On a uniform range grid the phasors are a geometric progression, built in float64 from
    one exp per mode as an outer product of two short cumulative products (blocks of about
    sqrt(R) steps), so rounding stays ~ sqrt(R) * 1e-16, far below the phase budget."""
    r = np.asarray(ranges_m, float)
    k = np.asarray(k)[..., None]
    with np.errstate(divide="ignore", invalid="ignore"):
        first = np.where(k != 0, np.exp(-1j * k * r[0]) / np.sqrt(k), 0)
    steps = np.diff(r)
    if len(r) > 2 and np.allclose(steps, steps[0], rtol=1e-12, atol=0):
        block = int(np.ceil(np.sqrt(len(r))))
        ratio = np.exp(-1j * k * steps[0])
        inner = np.cumprod(np.concatenate([np.ones_like(ratio), np.repeat(ratio, block - 1, -1)], -1), -1)
        outer = np.cumprod(np.concatenate([first, np.repeat(inner[..., -1:] * ratio, block - 1, -1)], -1), -1)
        ph = (outer[..., :, None] * inner[..., None, :]).reshape(k.shape[:-1] + (block * block,))[..., : len(r)]
    else:
        ph = first * np.exp(-1j * k * (r - r[0]))
    return ph


def pressure_from_modes(modes: Modes, source_depths_m, ranges_m) -> np.ndarray:
    """Field (F, Z, R) complex64 from already solved modes."""
    phi = modes.shapes(np.append(np.asarray(source_depths_m, float), modes.env.receiver_depth_m))
    amp = phi[:, :, :-1] * phi[:, :, -1:]  # (F, M, Z): phi(z_s) phi(z_r), real
    ph = range_phasors(modes.k, ranges_m).astype(np.complex64)  # (F, M, R)
    ph *= (KRAKEN_FIELD_FACTOR / np.sqrt(np.asarray(ranges_m, float))).astype(np.complex64)
    # real amplitudes times complex phasors: one real matmul over interleaved (re, im) pairs
    p = np.matmul(amp.transpose(0, 2, 1).astype(np.float32), ph.view(np.float32))
    return p.view(np.complex64)


def pressure(env: Environment, freqs_hz, source_depths_m, ranges_m) -> np.ndarray:
    """Complex pressure (F, Z, R) complex64 at the receiver for every frequency (Hz),
    source depth (m) and range (m)."""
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
