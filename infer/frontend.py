"""Time series -> spectra (Sec. IV): the pulses of a single-hydrophone recording, each Fourier
transformed at the localizer's frequencies.

The paper's recording: 6 kHz sampling, 2-s airgun pulses (12,000 samples), 100-200 Hz every 1 Hz.

Two ways in:
- a whole recording (`pulses`): detection and segmentation. The recording is band-passed to the
  analysis band (4th-order Butterworth, zero phase: scipy.signal.sosfiltfilt), squared and averaged
  over blocks of ENVELOPE_S; the noise floor is the median block's power (pulses fill a small part
  of a recording, one 2-s pulse a minute in the paper). A pulse starts at the first block
  `threshold_db` above the floor; its window is `pulse_s` long from PRE_S before that onset, and the
  next pulse can start only after the window ends. A window running past the end of the recording
  is dropped (and said so).
- pre-cut clips (`clips`), the paper's own format: one pulse per window, consecutive windows of
  `pulse_s` (or the rows of a 2-D array). Nothing is detected; the median block is the pulse here,
  which is why a clip cannot go through `pulses`.

Transform. Each window of N samples is taken at the frequencies f exactly (not at FFT bins):
P(f) = (2 / N) sum_n x[n] exp(-2 pi i f n / fs), so a tone Re(A exp(2 pi i f t)) whose frequency
is a multiple of fs / N gives back A, and a transient inside the window gives its amplitude spectrum.
Resolving frequencies df apart needs a window of at least 1 / df.

Each pulse's SNR (Eq. 13 as datagen.problem.observation reads it: ||p||^2 over F times the noise's
power per frequency) is estimated from the recording before its window: up to NOISE_S of whole
windows, starting no earlier than one window after the previous pulse's window ends (a transient
outlasts its window), transformed like the pulse; SNR = ||P||^2 / (F mean|N|^2) - 1, as the pulse's
window holds the noise too. A clip has no noise of its own: its SNR is unknown (NaN).

Clipping is judged per pulse: a window with CLIP_RUN consecutive samples at the recording's largest
or smallest value is clipped. It is flagged and not localized; the other pulses are. A recording
normalized to full scale (one sample at the peak) is not clipped.

Refused before anything is written, each with one ConfigError line: a sampling rate whose Nyquist
frequency is not above the highest frequency, a window shorter than 1 / df, a recording shorter
than one window, a silent one, one whose every pulse is clipped, clips that do not fill whole
windows, and a recording in which no pulse stands out of the noise.
"""
from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from datagen.common.errors import ConfigError, check_range

SAMPLE_RATE_HZ = 6000.0  # the paper's recording
PULSE_S = 2.0  # the paper's window: 12,000 samples at 6 kHz
ENVELOPE_S = 0.05  # envelope smoothing
PRE_S = 0.1  # window start before the detected onset: the pulse's rise is below the threshold
THRESHOLD_DB = 10.0  # onset: envelope this far above the noise floor
CLIP_RUN = 3  # consecutive samples at the recording's extreme value that mean a clipped pulse
NOISE_S = 8.0  # a pulse's SNR: at most this much noise before its window, in whole windows
MIN_SNR_DB = 15.0  # pulses below are flagged: "a relatively high SNR (>= 15 dB) is necessary" (Sec. III D 4)
SNR_FLOOR_DB = -30.0  # an estimate at or below the noise reads this


@dataclass(frozen=True)
class Pulses:
    spectra: np.ndarray  # (P, F) complex128: P(f) of each pulse window
    start_s: np.ndarray  # (P,) window start, s from the recording's first sample
    onset_s: np.ndarray  # (P,) detected onset, s (NaN for clips: nothing is detected)
    snr_db: np.ndarray  # (P,) estimated in-band SNR, dB (NaN: no noise window before the pulse)
    clipped: np.ndarray  # (P,) bool: CLIP_RUN samples at the recording's extreme inside the window
    dropped: int  # windows that ran past the end


def read_recording(path, fs_hz: float | None = None, clips: bool = False) -> tuple[np.ndarray, float]:
    """(samples float64, sampling rate Hz) of a .wav (its own rate, 8/16/24/32-bit PCM or float; --fs is
    refused) or a .npy (with fs_hz): (N,) one channel, or with `clips` also (P, N), one clip per row."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError("--input", str(path), "an existing .wav or .npy file")
    if path.suffix.lower() == ".wav":
        from scipy.io import wavfile
        if fs_hz is not None:
            raise ConfigError("--fs", fs_hz, "not given for a .wav (its header says its sampling rate)")
        import struct
        import warnings
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("error", wavfile.WavFileWarning)  # a data chunk cut short is refused too
                rate, x = wavfile.read(path)  # 24-bit PCM comes back as int32, left-justified
        except (ValueError, EOFError, struct.error, wavfile.WavFileWarning) as e:
            raise ConfigError("--input", str(path), f"a complete, readable .wav ({e})") from None
        x, fs_hz = x.astype(np.float64), float(rate)
        if x.ndim == 2 and x.shape[1] > 1:
            raise ConfigError("--input channels", x.shape[1], "one channel")
    elif path.suffix.lower() == ".npy":
        if fs_hz is None:
            raise ConfigError("--fs", None, "the sampling rate in Hz of a .npy time series")
        try:
            x = np.load(path, allow_pickle=False)
        except (ValueError, OSError, EOFError) as e:
            raise ConfigError("--input", str(path), f"a complete .npy of numbers ({e})") from None
        # a complex series would lose its imaginary part to astype with only a warning; text would
        # pass it where it reads as numbers
        if not np.issubdtype(x.dtype, np.number) or np.iscomplexobj(x):
            raise ConfigError("--input dtype", str(x.dtype), "real numbers: pressure samples of one hydrophone")
        x = x.astype(np.float64)
    else:
        raise ConfigError("--input", str(path), "a .wav or .npy time series")
    if clips and x.ndim == 2 and x.shape[0] > 1 and x.shape[1] > 1 and path.suffix.lower() == ".npy":
        return x, float(fs_hz)
    if x.ndim == 2 and 1 in x.shape:
        x = x.ravel()
    if x.ndim != 1:
        raise ConfigError("--input shape", tuple(x.shape), "one channel: (N,) samples" + (", or (clips, N)" if clips else ""))
    return x, float(fs_hz)


def check_recording(x: np.ndarray, fs_hz: float, freqs_hz, pulse_s: float):
    """Refuse what cannot be localized, before any work (see the module docstring)."""
    freqs_hz = np.asarray(freqs_hz, float)
    check_range("sampling rate", fs_hz, 0, None, lo_open=True, unit="Hz")  # NaN and inf too: they reach int()
    check_range("--pulse-s", pulse_s, 0, None, lo_open=True, unit="s")
    if fs_hz / 2 <= freqs_hz.max():
        raise ConfigError("sampling rate", fs_hz, f"> {2 * freqs_hz.max():g} Hz (Nyquist above {freqs_hz.max():g} Hz)")
    df = np.min(np.diff(freqs_hz)) if len(freqs_hz) > 1 else freqs_hz[0]
    if pulse_s * df < 1 - 1e-9:
        raise ConfigError("--pulse-s", pulse_s, f">= {1 / df:g} s (frequencies {df:g} Hz apart need a window of 1/df)")
    n = int(round(pulse_s * fs_hz))
    if x.size < n:
        raise ConfigError("recording length", f"{x.size / fs_hz:g} s", f">= one window of {pulse_s:g} s")
    if not np.isfinite(x).all():
        raise ConfigError("recording", "NaN or inf samples", "finite samples")
    if np.ptp(x) == 0:
        raise ConfigError("recording", "silent (constant samples)", "a recording with signal")


def clipped(x: np.ndarray, start: np.ndarray, n: int) -> np.ndarray:
    """(P,) bool: the window of n samples from each start holds CLIP_RUN consecutive samples at the
    recording's largest or smallest value (what an ADC or a float file clipped at +-1 leaves)."""
    hi, lo = x.max(), x.min()
    tol = 1e-9 * max(abs(hi), abs(lo))
    at = (x >= hi - tol) | (x <= lo + tol)
    run = np.convolve(at, np.ones(CLIP_RUN, int), "valid") >= CLIP_RUN  # a run starting at each sample
    before = np.concatenate([[0], np.cumsum(run)])
    last = np.minimum(start + n - CLIP_RUN + 1, len(run))
    return before[last] > before[np.minimum(start, len(run))]


def snr_db(x: np.ndarray, start: np.ndarray, n: int, fs_hz: float, freqs_hz, spectra: np.ndarray) -> np.ndarray:
    """(P,) in-band SNR of each window (module docstring) from whole windows of noise before it."""
    out = np.full(len(start), np.nan)
    longest = int(NOISE_S * fs_hz) // n
    floor = np.concatenate([[0], np.asarray(start[:-1]) + 2 * n])
    k = np.minimum(longest, (np.asarray(start) - floor) // n)
    has = np.flatnonzero(k >= 1)
    if not len(has):
        return out
    # every pulse's noise windows in one transform (the DFT basis is built once)
    windows = np.concatenate([x[start[i] - k[i] * n:start[i]].reshape(k[i], n) for i in has])
    power = np.mean(np.abs(dft(windows, fs_hz, freqs_hz)) ** 2, axis=1)
    noise = np.add.reduceat(power, np.concatenate([[0], np.cumsum(k[has])[:-1]])) / k[has]
    for i, nz in zip(has, noise):
        if nz == 0:  # digital silence before the pulse: nothing to measure against
            continue
        ratio = np.sum(np.abs(spectra[i]) ** 2) / (spectra.shape[1] * nz) - 1
        out[i] = max(10 * np.log10(max(ratio, 1e-300)), SNR_FLOOR_DB)
    return out


def refuse_all_clipped(flags: np.ndarray):
    if flags.all():
        raise ConfigError("recording", f"every pulse clipped ({len(flags)} of {len(flags)}: {CLIP_RUN} consecutive "
                          "samples at the recording's extreme)", "at least one unclipped pulse")


def envelope(x: np.ndarray, fs_hz: float, band_hz) -> tuple[np.ndarray, int]:
    """(band-passed power averaged over consecutive blocks of ENVELOPE_S, the block length in samples).
    Block sums, not a running sum: a running sum's differences lose the noise floor behind a loud pulse."""
    from scipy.signal import butter, sosfiltfilt
    lo, hi = band_hz
    sos = butter(4, [lo, min(hi, 0.45 * fs_hz)], btype="bandpass", fs=fs_hz, output="sos")
    y = sosfiltfilt(sos, x)
    w = max(1, int(round(ENVELOPE_S * fs_hz)))
    m = len(y) // w
    return (y[:m * w] ** 2).reshape(m, w).mean(axis=1), w


def onsets(env: np.ndarray, block: int, window: int, threshold_db: float) -> np.ndarray:
    """Sample index of every onset: the first block whose power is threshold_db above the median
    block's, one onset per window."""
    floor = np.median(env)
    above = env > max(floor, 1e-300) * 10 ** (threshold_db / 10)
    rising = np.flatnonzero(above & ~np.concatenate([[False], above[:-1]])) * block
    out, free = [], 0
    for i in rising:
        if i >= free:
            out.append(i)
            free = i + window
    return np.asarray(out, np.int64)


def dft(windows: np.ndarray, fs_hz: float, freqs_hz) -> np.ndarray:
    """(P, N) windows -> (P, F) P(f) = (2/N) sum_n x[n] exp(-2 pi i f n / fs)."""
    n = windows.shape[1]
    basis = np.exp(-2j * np.pi * np.outer(np.arange(n) / fs_hz, np.asarray(freqs_hz, float)))
    return windows @ basis * (2.0 / n)


def pulses(x: np.ndarray, fs_hz: float, freqs_hz, pulse_s: float = PULSE_S,
           threshold_db: float = THRESHOLD_DB) -> Pulses:
    """Detect, segment and transform every pulse of a recording, each with its SNR and clipping."""
    check_recording(x, fs_hz, freqs_hz, pulse_s)
    # at or below 0 dB half the noise's blocks cross the median floor: every one an onset
    check_range("--threshold-db", threshold_db, 0, 80, lo_open=True, unit="dB above the noise floor")
    freqs_hz = np.asarray(freqs_hz, float)
    n = int(round(pulse_s * fs_hz))
    on = onsets(*envelope(x, fs_hz, (freqs_hz.min(), freqs_hz.max())), n, threshold_db)
    start = np.maximum(on - int(round(PRE_S * fs_hz)), 0)
    keep = start + n <= len(x)
    if not keep.all():
        print(f"frontend: {int((~keep).sum())} pulse(s) too close to the end for a {pulse_s:g}-s window, dropped",
              file=sys.stderr)
    on, start = on[keep], start[keep]
    if not len(on):
        raise ConfigError("recording", "no pulse found",
                          f"pulses {threshold_db:g} dB above the noise floor in {freqs_hz.min():g}-{freqs_hz.max():g} Hz")
    flags = clipped(x, start, n)
    refuse_all_clipped(flags)
    spectra = dft(np.stack([x[s:s + n] for s in start]), fs_hz, freqs_hz)
    return Pulses(spectra, start / fs_hz, on / fs_hz, snr_db(x, start, n, fs_hz, freqs_hz, spectra), flags,
                  int((~keep).sum()))


def clips(x: np.ndarray, fs_hz: float, freqs_hz, pulse_s: float | None = None) -> Pulses:
    """Transform pre-cut clips, one pulse each: the rows of a (P, N) array (N / fs_hz s each, which
    pulse_s, if given, must equal), or consecutive windows of pulse_s (default PULSE_S) of a 1-D series
    whose length must be a whole number of them."""
    check_range("sampling rate", fs_hz, 0, None, lo_open=True, unit="Hz")  # before it sizes the clips
    if x.ndim == 2:
        if pulse_s is not None and abs(pulse_s * fs_hz - x.shape[1]) > 0.5:
            raise ConfigError("--pulse-s", pulse_s, f"{x.shape[1] / fs_hz:g} s, the clips' own length, or not given")
        pulse_s = x.shape[1] / fs_hz
    pulse_s = PULSE_S if pulse_s is None else pulse_s
    check_recording(x, fs_hz, freqs_hz, pulse_s)
    n = int(round(pulse_s * fs_hz))
    if x.ndim == 1:
        if len(x) % n:
            raise ConfigError("recording length", f"{len(x)} samples",
                              f"a whole number of {pulse_s:g}-s clips ({n} samples each) with --clips")
        x = x.reshape(-1, n)
    start = np.arange(len(x)) * n
    flags = clipped(x.ravel(), start, n)
    refuse_all_clipped(flags)
    p = len(x)
    return Pulses(dft(x, fs_hz, freqs_hz), start / fs_hz, np.full(p, np.nan), np.full(p, np.nan), flags, 0)


def synthesize(freqs_hz, amplitudes, fs_hz: float, n: int) -> np.ndarray:
    """The inverse of `dft` over one window of n samples: x[k] = sum_f Re(A(f) exp(2 pi i f k / fs))
    for frequencies on the window's grid (multiples of fs / n); float64 (n,)."""
    freqs_hz = np.asarray(freqs_hz, float)
    bins = freqs_hz * n / fs_hz
    idx = np.rint(bins).astype(int)
    if not np.allclose(bins, idx, atol=1e-6) or idx.min() < 1 or idx.max() >= n // 2:
        raise ConfigError("synthesis frequencies", [freqs_hz.min(), freqs_hz.max()],
                          f"multiples of fs/n = {fs_hz / n:g} Hz strictly between 0 and Nyquist")
    spec = np.zeros(n // 2 + 1, complex)
    spec[idx] = np.asarray(amplitudes) * n / 2
    return np.fft.irfft(spec, n)
