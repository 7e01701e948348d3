"""Input features of Niu et al. 2019, Sec. II A: magnitudes (Eq. 2), min-max normalization (Eq. 3),
piecewise normalization by each segment's maximum (Eq. 4).

Frequency is the last axis; any leading axes are samples. Eq. 2 takes the magnitude of whatever comes
in: |x| of complex input, and of real input too, so a signed spectrum (a real part, say) gives the
features of its magnitude, never other ones.

Segments (Eq. 4). The last axis is cut into segments of n_f elements from the first frequency on;
a remainder shorter than n_f is MERGED INTO THE LAST SEGMENT instead of forming a segment of its own.
With 101 frequencies and n_f = 20 the segments are 20, 20, 20, 20 and 21 elements (100-119, ...,
180-200 Hz). Read literally, Eq. 4 would make a sixth segment of the single 200 Hz element, and an
element divided by its own maximum is 1 whenever it is nonzero: that feature would carry nothing but
"is 200 Hz the global minimum". Merging keeps the 200 Hz magnitude as information, and the point of
Eq. 4, removing a source spectrum |S(f)| that is constant within each segment, still holds segment by
segment. Fewer than n_f frequencies make one segment.

What is removed exactly: a positive factor common to all frequencies and an additive offset (Eq. 3);
a positive factor per segment is removed exactly by `piecewise` alone, and by `features` when
min(q) = 0, since Eq. 3 subtracts the global minimum before Eq. 4 divides segment by segment.

Degenerate inputs give 0, never NaN or inf: a constant vector has q - min(q) = 0 and gives all zeros
(Eq. 3 would be 0/0), and so does every segment whose maximum after Eq. 3 is 0 (Eq. 4 would be 0/0).
Elsewhere every segment's maximum is exactly 1. NaN or inf in a sample is never hidden as a 0: NaN
makes the whole sample NaN (in `features`, `minmax` and `piecewise` alike), inf gives NaN where it
stands.

Arithmetic is float32 (in `features`, float64 for float64/complex128 input; `features_frequency_major`
is float32 throughout); the result is cast to `dtype`
(float16 conversions go through `datagen.common.float16`, an order of magnitude faster than numpy's).
"""
from __future__ import annotations

import numpy as np
from numba import njit

from datagen.common.errors import ConfigError
from datagen.common.float16 import to_float16, to_float32

N_F = 20  #: segment length of the paper (Sec. II A)
_CHUNK_ROWS = 8192  # rows per pass: keeps each pass in cache (about 3 MB at 101 float32)
_TILE = 64  # samples per tile of features_frequency_major: a tile's 101 x 64 float32 stay in L1


def segments(n_freqs: int, n_f: int = N_F) -> np.ndarray:
    """Start index of every Eq. 4 segment over n_freqs frequencies (remainder merged into the last)."""
    n_f = _check_n_f(n_f)
    return n_f * np.arange(max(n_freqs // n_f, 1))


def segment_ends(n_freqs: int, n_f: int | None = N_F) -> tuple[np.ndarray, np.ndarray]:
    """(starts, ends) of every Eq. 4 segment, end exclusive; n_f None: the whole band is one."""
    starts = np.zeros(1, int) if n_f is None else segments(n_freqs, n_f)
    return starts, np.append(starts[1:], n_freqs)


def features(x, n_f: int = N_F, dtype=np.float32) -> np.ndarray:
    """Eqs. 2-4: piecewise(minmax(|x|), n_f), computed in one pass.

    Since Eq. 3 is an affine map with a positive slope, Eq. 4 of its output equals
    (q - min q) / (max_segment q - min q): the global maximum cancels, so it is never computed.
    """
    return _normalize(x, n_f, subtract_min=True, dtype=dtype)


def features_frequency_major(x, n_f: int = N_F, dtype=np.float32) -> np.ndarray:
    """Eqs. 2-4 of samples stored frequency first, (F, ...) -> (..., F), in one compiled pass.

    A modal sum makes its field frequency first (datagen.physics.field.modal_sum), which is the
    layout `features` transposes its blocks into; here the magnitude, the minimum, the segment
    maxima and the division are taken tile by tile straight from it, with no transposed copy and
    no pass per operation in between. The arithmetic is float32 whatever comes in (`features`
    works in float64 on float64 and complex128 input): complex input is cast to complex64 and its
    magnitude taken as sqrt(re^2 + im^2) in float32, the engine's own
    (datagen.physics.field.magnitudes_from_modes), where `features` takes numpy's abs (hypot,
    which differs in the last bit); real input is cast to float32 and taken as |x|. So the result
    equals `features` of the same float32 magnitudes bit for bit, NaN and zero segments included."""
    dtype = _check_dtype(dtype)
    x = np.asarray(x)
    if x.ndim == 0 or x.shape[0] == 0:
        raise ConfigError("features input shape", x.shape, "at least one frequency on the first axis")
    n_freqs, tail = x.shape[0], x.shape[1:]
    starts, ends = segment_ends(n_freqs, n_f)
    interleaved = np.iscomplexobj(x)
    flat = np.ascontiguousarray(x, np.complex64 if interleaved else np.float32).reshape(n_freqs, -1)
    out = np.empty((flat.shape[1], n_freqs), np.float32)
    _frequency_major_kernel(flat.view(np.float32) if interleaved else flat, interleaved, starts, ends, out)
    out = out.reshape(*tail, n_freqs)
    return to_float16(out) if dtype == np.float16 else out.astype(dtype, copy=False)


@njit(cache=True, error_model="numpy")  # numpy's: no ZeroDivisionError branch to keep the divisions from vectorizing
def _frequency_major_kernel(x, interleaved, starts, ends, out):
    """x (F, N) float32 magnitudes, or (F, 2N) re/im interleaved -> out (N, F) float32 features.
    Every loop but the last runs across a tile's samples, so it vectorizes; np.minimum and
    np.maximum spread a NaN as numpy's min and max reductions do, so a NaN makes its sample NaN."""
    n_freqs, n, n_seg = x.shape[0], out.shape[0], len(starts)
    q = np.empty((n_freqs, _TILE), np.float32)
    low = np.empty(_TILE, np.float32)
    peak = np.empty((n_seg, _TILE), np.float32)
    for j0 in range(0, n, _TILE):
        m = min(_TILE, n - j0)
        for f in range(n_freqs):
            row, qf = x[f], q[f]
            if interleaved:  # the square roots in a loop of their own: beside the strided loads they stay scalar
                for j in range(m):
                    re, im = row[2 * (j0 + j)], row[2 * (j0 + j) + 1]
                    qf[j] = re * re + im * im
                for j in range(m):
                    qf[j] = np.sqrt(qf[j])
            else:
                for j in range(m):
                    qf[j] = abs(row[j0 + j])
        for s in range(n_seg):
            pk = peak[s]
            pk[:m] = q[starts[s], :m]
            for f in range(starts[s] + 1, ends[s]):
                qf = q[f]
                for j in range(m):
                    pk[j] = np.maximum(qf[j], pk[j])
        low[:m] = peak[0, :m]
        for f in range(n_freqs):
            qf = q[f]
            for j in range(m):
                low[j] = np.minimum(qf[j], low[j])
        for s in range(n_seg):
            pk = peak[s]
            for j in range(m):
                d = pk[j] - low[j]  # rounding is monotonic: exactly max(q - low) over the segment
                pk[j] = np.float32(np.inf) if d <= 0 else d  # x / inf = 0 where a segment is all low
            for f in range(starts[s], ends[s]):
                qf = q[f]
                for j in range(m):
                    qf[j] = (qf[j] - low[j]) / pk[j]
        for j in range(m):
            o = out[j0 + j]
            for f in range(n_freqs):
                o[f] = q[f, j]


def features_tensor(x, n_f: int = N_F):
    """Eqs. 2-4 of a torch tensor (frequency last) where it is, on a GPU say: training's
    `loader.features: device`, for when the loader rather than the step is the bound. The same
    arithmetic as `features` in float32 (Eq. 2, the minimum subtracted, each segment divided by its
    maximum after that, a zero maximum giving 0, NaN spreading over its sample), so its values equal
    `features`' bit for bit (tests/test_features.py)."""
    import torch
    n_freqs = _n_freqs(x)
    starts, ends = (e.tolist() for e in segment_ends(n_freqs, n_f))
    q = x.abs().float()  # Eq. 2; float16 -> float32 is exact
    q = q - q.amin(-1, keepdim=True)  # amin propagates NaN: a NaN anywhere makes the sample NaN
    peak = torch.stack([q[..., a:b].amax(-1) for a, b in zip(starts, ends)], -1)
    peak = torch.where(peak <= 0, torch.inf, peak)  # x / inf = 0 where a segment is all zeros
    lengths = torch.tensor([b - a for a, b in zip(starts, ends)], device=q.device)
    return q / torch.repeat_interleave(peak, lengths, dim=-1)


def minmax(q, dtype=np.float32) -> np.ndarray:
    """Eq. 3: (q - min q) / max(q - min q) over the last axis; a constant vector gives 0."""
    return _normalize(q, None, subtract_min=True, dtype=dtype)


def piecewise(q_tilde, n_f: int = N_F, dtype=np.float32) -> np.ndarray:
    """Eq. 4: each segment divided by its maximum; a segment whose maximum is <= 0 gives 0.

    Meant for the non-negative output of `minmax`.
    """
    return _normalize(q_tilde, n_f, subtract_min=False, dtype=dtype)


def _normalize(x, n_f: int | None, subtract_min: bool, dtype) -> np.ndarray:
    """n_f None: the whole last axis is one segment.

    Each block is worked on transposed, frequency by sample: the minimum and the segment maxima are
    then reductions across samples, which numpy vectorizes, where a reduction along a 20-element
    segment of each sample pays its setup per sample (reduceat and min took 0.9 of a replica's 1.5
    ms). The arithmetic, element by element, is the same float32 (or float64)."""
    dtype = _check_dtype(dtype)
    n_freqs = _n_freqs(x)
    bounds = list(zip(*(e.tolist() for e in segment_ends(n_freqs, n_f))))
    x = np.asarray(x)
    rows = x.reshape(-1, n_freqs)
    work = np.float64 if x.dtype in (np.float64, np.complex128) else np.float32
    out = np.empty(rows.shape, dtype)
    for i in range(0, len(rows), _CHUNK_ROWS):
        # Magnitude and cast per block, not for the whole array: a float16 -> float32 cast or
        # a complex abs of the whole input would be a second full pass through memory.
        block = rows[i:i + _CHUNK_ROWS]
        if block.dtype == np.float16:
            block = to_float32(block)
        q = _transposed(len(block), n_freqs, work)
        np.abs(block.T, out=q, casting="same_kind")  # Eq. 2, for real input too
        peak = np.stack([q[a:b].max(axis=0) for a, b in bounds])  # (segments, samples)
        if subtract_min:
            low = q.min(axis=0)
            q -= low
            peak -= low  # rounding is monotonic, so this is exactly max(q - low)
        # x / inf = 0 turns a zero peak into zeros without a 0/0; a NaN peak stays NaN, so its
        # segment does (without the min, nothing else spreads it: that is done below)
        peak[peak <= 0] = np.inf
        for (a, b), p in zip(bounds, peak):
            q[a:b] /= p
        if not subtract_min:
            q[:, np.isnan(peak).any(axis=0)] = np.nan
        out[i:i + _CHUNK_ROWS] = to_float16(q.T) if dtype == np.float16 else q.T
    return out.reshape(x.shape)


def _transposed(n: int, n_freqs: int, work) -> np.ndarray:
    """An (n_freqs, n) array whose rows are an odd number of cache lines apart: a stride of a power
    of two (2,048 float32 samples: 8 KB) maps every frequency's row to the same cache sets, and the
    reductions across rows ran 1.6x slower than across a padded array."""
    line = 64 // np.dtype(work).itemsize
    lines = -(-n // line)
    return np.empty((n_freqs, (lines + 1 - lines % 2) * line), work)[:, :n]


def _n_freqs(x) -> int:
    shape = np.shape(x)
    if len(shape) == 0 or shape[-1] == 0:
        raise ConfigError("features input shape", shape, "at least one frequency on the last axis")
    return shape[-1]


def _check_n_f(n_f) -> int:
    if isinstance(n_f, bool) or not isinstance(n_f, (int, np.integer)) or n_f < 1:
        raise ConfigError("n_f", n_f, "an integer >= 1 (segment length in frequencies)")
    return int(n_f)


def _check_dtype(dtype) -> np.dtype:
    d = np.dtype(dtype)
    if d not in (np.float16, np.float32, np.float64):
        raise ConfigError("dtype", str(d), "float16, float32 or float64")
    return d


def same_freqs(a, b) -> bool:
    """Whether two frequency grids (Hz) are one: as many frequencies, each equal to float tolerance.
    np.allclose alone broadcasts a grid of one frequency against any other and raises on two lengths,
    where a check of a user's input must answer in one line."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    return a.shape == b.shape and bool(np.allclose(a, b))
