import numpy as np
import pytest

from datagen.common.errors import ConfigError
from datagen.problem import features as feat
from datagen.problem.features import features, features_frequency_major, minmax, piecewise, same_freqs, segments


def reference(x, n_f=20):
    """Eqs. 2-4 sample by sample, as written in the paper, with the trailing remainder merged into
    the last segment and 0 for 0/0."""
    q = np.abs(np.asarray(x)).astype(np.float64).reshape(-1, np.shape(x)[-1])
    out = np.zeros_like(q)
    n = q.shape[1]
    bounds = [(s, s + n_f) for s in range(0, n - n_f + 1, n_f)] or [(0, n)]
    bounds[-1] = (bounds[-1][0], n)
    for i, row in enumerate(q):
        span = row.max() - row.min()
        tilde = (row - row.min()) / span if span > 0 else np.zeros(n)
        for lo, hi in bounds:
            peak = tilde[lo:hi].max()
            out[i, lo:hi] = tilde[lo:hi] / peak if peak > 0 else 0.0
    return out.reshape(np.shape(x))


@pytest.fixture
def q():
    return np.random.default_rng(1).lognormal(size=(40, 101)).astype(np.float32)


def test_segments_merge_the_remainder():
    assert segments(101, 20).tolist() == [0, 20, 40, 60, 80]  # lengths 20, 20, 20, 20, 21
    assert segments(100, 20).tolist() == [0, 20, 40, 60, 80]
    assert segments(119, 20).tolist() == [0, 20, 40, 60, 80]
    assert segments(10, 20).tolist() == [0]


@pytest.mark.parametrize("n_f", [1, 7, 10, 20, 25, 101, 150])
def test_matches_per_sample_reference(q, n_f):
    np.testing.assert_allclose(features(q, n_f), reference(q, n_f), rtol=2e-6, atol=1e-7)


def test_two_steps_equal_the_fused_features(q):
    np.testing.assert_allclose(piecewise(minmax(q)), features(q), rtol=2e-6, atol=1e-7)
    np.testing.assert_allclose(minmax(q), reference(q, n_f=101), rtol=2e-6, atol=1e-7)


def test_complex_input_uses_the_magnitude(q):
    phase = np.exp(2j * np.pi * np.random.default_rng(2).random(q.shape))
    p = (q * phase).astype(np.complex64)
    np.testing.assert_allclose(features(p), features(q), rtol=1e-5, atol=1e-6)


def test_every_segment_peaks_at_exactly_one(q):
    f = features(q)
    assert f.min() == 0.0 and f.max() == 1.0
    for lo, hi in [(0, 20), (20, 40), (40, 60), (60, 80), (80, 101)]:
        assert np.all(f[:, lo:hi].max(axis=1) == 1.0)


def test_200_hz_carries_information(q):
    # Eq. 4 read literally would give a one-element segment, constant 1.
    assert np.unique(features(q)[:, 100]).size > 10


def test_common_scale_and_offset_are_removed(q):
    np.testing.assert_allclose(features(3.7 * q + 5.0), features(q), rtol=1e-4, atol=1e-5)


def test_per_segment_scale_is_removed_by_piecewise_and_when_min_is_zero(q):
    s = np.repeat([0.5, 2.0, 7.0, 1.3, 0.2], [20, 20, 20, 20, 21]).astype(np.float32)
    t = minmax(q)
    np.testing.assert_allclose(piecewise(t * s), piecewise(t), rtol=1e-6, atol=1e-7)
    q0 = q.copy()
    q0[:, 33] = 0.0
    np.testing.assert_allclose(features(q0 * s), features(q0), rtol=1e-5, atol=1e-6)
    # with min(q) > 0 the global minimum of Eq. 3 couples the segments: not invariant
    assert np.abs(features(q * s) - features(q)).max() > 1e-3


def test_degenerate_inputs_give_zeros_without_warnings():
    x = np.ones((3, 101), np.float32)
    x[1] = 0.0
    x[2, :40] = 2.0  # segments 3-5 at the global minimum: 0/0 in Eq. 4
    x[2, 5] = 3.0
    with np.errstate(all="raise"):
        f = features(x)
        assert np.array_equal(f[:2], np.zeros((2, 101)))
        assert np.all(f[2, 40:] == 0) and f[2, 5] == 1 and f[2, 0] == 0.5 and np.all(f[2, 20:40] == 1)
        assert np.array_equal(piecewise(np.zeros(101)), np.zeros(101))
        assert np.array_equal(minmax(np.full(101, 4.0)), np.zeros(101))


def test_non_finite_input_is_not_hidden(q):
    x = q[:2].copy()
    x[0, 3] = np.nan
    x[1, 50] = np.inf
    with np.errstate(invalid="ignore"):  # inf / inf
        f = features(x)
    assert np.isnan(f[0]).all() and np.isnan(f[1, 50])
    # inf at the first frequency, where a row's scan starts: NaN there, the rest of its segment 0,
    # the other segments untouched (piecewise takes no minimum that could spread it)
    y = np.abs(q[:1]).copy()
    y[0, 0] = np.inf
    with np.errstate(invalid="ignore"):
        p = piecewise(y)
    assert np.isnan(p[0, 0]) and (p[0, 1:20] == 0).all() and np.array_equal(p[0, 20:], piecewise(np.abs(q[:1]))[0, 20:])


def specials(x):
    """NaN, inf, a constant sample and segments at the minimum, spread over samples of every tile
    (features_frequency_major works 64 samples at a time) of a (F, N) array."""
    n = x.shape[1]
    for j in range(0, n, 37):
        x[5, j], x[50, (j + 1) % n], x[:, (j + 2) % n] = np.nan, np.inf, 2.0
        x[20:40, (j + 3) % n], x[100 % len(x), (j + 4) % n] = 0.0, np.nan
        x[:20, (j + 5) % n] = x[:20, (j + 5) % n].min()
    return x


@pytest.mark.parametrize("n_f", [1, 7, 20, 101, 150])
@pytest.mark.parametrize("shape", [(101, 40), (101, 3, 70), (17, 5), (101, 0), (101,)])
def test_frequency_first_features_equal_features_bit_for_bit(n_f, shape):
    """The compiled frequency-first pass against `features` of the same samples frequency last: the
    same float32 bits, over tiles and a remainder (210 samples), with NaN, inf, constant samples and
    segments at the minimum in every tile, which numpy's min and max decide."""
    x = np.random.default_rng(5).lognormal(size=shape).astype(np.float32)
    if len(shape) > 1 and shape[0] == 101 and x.size:
        x = specials(x.reshape(101, -1)).reshape(shape)
    with np.errstate(invalid="ignore"):  # inf / inf, as in `features`
        got, ref = features_frequency_major(x, n_f), features(np.moveaxis(x, 0, -1), n_f)
    assert got.shape == ref.shape == shape[1:] + shape[:1] and np.array_equal(got, ref, equal_nan=True)


def test_frequency_first_features_of_complex_strided_input_are_those_of_its_float32_magnitudes():
    """Complex input: |x| = sqrt(re^2 + im^2) in float32 (the engine's magnitudes), from any
    strides; every output dtype is the float32 result cast."""
    rng = np.random.default_rng(6)
    z = (rng.normal(size=(101, 400)) + 1j * rng.normal(size=(101, 400))).astype(np.complex64)
    z.real[:] = specials(z.real.copy())
    view = z[:, ::2]  # not contiguous
    mag = np.sqrt(view.real * view.real + view.imag * view.imag)  # float32 throughout
    with np.errstate(invalid="ignore"):
        ref = features(np.ascontiguousarray(mag.T))
        for dtype in (np.float16, np.float32, np.float64):
            got = features_frequency_major(view, dtype=dtype)
            assert got.dtype == dtype and np.array_equal(got, ref.astype(dtype), equal_nan=True)


@pytest.mark.parametrize("dtype", [np.float16, np.float32, np.float64])
def test_output_dtype(q, dtype):
    f = features(q, dtype=dtype)
    assert f.dtype == dtype
    np.testing.assert_allclose(f, reference(q), atol=1e-3 if dtype == np.float16 else 1e-6)


@pytest.mark.parametrize("in_dtype", [np.float16, np.float64, np.complex128])
def test_input_dtypes(q, in_dtype):
    x = q.astype(in_dtype)
    np.testing.assert_allclose(features(x), reference(x), rtol=2e-6, atol=1e-7)


@pytest.mark.parametrize("shape", [(101,), (2, 3, 101), (0, 101), (5, 17)])
def test_shapes(shape):
    x = np.random.default_rng(3).random(shape).astype(np.float32)
    f = features(x)
    assert f.shape == shape
    np.testing.assert_allclose(f, reference(x), rtol=2e-6, atol=1e-7)


def test_non_contiguous_input_and_chunk_boundaries(q, monkeypatch):
    monkeypatch.setattr(feat, "_CHUNK_ROWS", 7)
    x = np.repeat(q, 2, axis=1)[:, ::2]  # q as a strided view
    assert not x.flags.c_contiguous
    np.testing.assert_allclose(features(x), reference(q), rtol=2e-6, atol=1e-7)


@pytest.mark.parametrize("kwargs, field", [({"n_f": 0}, "n_f"), ({"n_f": 2.5}, "n_f"),
                                           ({"dtype": np.int16}, "dtype")])
def test_bad_arguments(q, kwargs, field):
    with pytest.raises(ConfigError) as e:
        features(q, **kwargs)
    assert e.value.field == field


@pytest.mark.parametrize("x", [np.float32(1.0), np.zeros((3, 0))])
def test_no_frequency_axis(x):
    with pytest.raises(ConfigError):
        features(x)


def test_real_input_is_taken_as_its_magnitude(q):
    """Eq. 2 is |p|: a signed real spectrum gives the features of its magnitude, not other ones."""
    signs = np.random.default_rng(2).choice([-1.0, 1.0], q.shape).astype(np.float32)
    for f in (features, minmax, piecewise):
        np.testing.assert_array_equal(f(q * signs), f(q))


def test_piecewise_alone_spreads_nan_to_the_whole_sample(q):
    x = q[:3].copy()
    x[1, 45] = np.nan
    out = piecewise(x)
    assert np.isnan(out[1]).all() and np.isfinite(out[[0, 2]]).all()


@pytest.mark.parametrize("n_freqs, n_f", [(101, 20), (101, 7), (12, 20)])
def test_features_on_a_tensor_equal_the_loaders_bit_for_bit(q, n_freqs, n_f):
    """training's loader.features: device computes these on the GPU: the same numbers as the loader's,
    degenerate and non-finite rows included, from the float16 magnitudes the loader ships."""
    import torch

    from datagen.problem.features import features_tensor
    x = q[:, :n_freqs].copy()
    x[1] = 3.0  # constant: zeros
    x[2, : n_freqs // 2] = x[2].min()  # segments at the global minimum: 0/0 in Eq. 4 gives 0
    x[3, 4] = np.nan
    x = x.astype(np.float16)
    with np.errstate(invalid="ignore"):
        ref = features(x, n_f)
    got = features_tensor(torch.from_numpy(x), n_f)
    assert got.dtype == torch.float32
    np.testing.assert_array_equal(got.numpy(), ref)  # NaN where NaN, equal elsewhere
    assert np.isnan(ref[3]).all() and not np.isnan(ref[:3]).any()


def test_same_freqs_needs_one_grid_not_one_that_broadcasts():
    grid = np.arange(100.0, 201.0)
    assert same_freqs(grid, list(grid)) and same_freqs(grid, grid + 1e-9)
    assert not same_freqs(grid, grid + 1.0)
    assert not same_freqs(grid, grid[:50])  # np.allclose raises here
    assert not same_freqs(np.full(101, 150.0), [150.0])  # and np.allclose broadcasts this to True
