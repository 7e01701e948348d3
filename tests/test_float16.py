import numpy as np

from datagen.common.float16 import to_float16, to_float32


def test_conversions_are_bit_exact_with_numpy_over_every_half_and_hard_cases():
    every_half = np.arange(2**16, dtype=np.uint32).astype(np.uint16).view(np.float16)
    got, want = to_float32(every_half), every_half.astype(np.float32)
    nan = np.isnan(want)
    assert np.array_equal(np.isnan(got), nan) and nan.sum() == 2046  # NaN payloads may differ
    np.testing.assert_array_equal(got[~nan].view(np.uint32), want[~nan].view(np.uint32))
    rng = np.random.default_rng(0)
    x = np.concatenate([rng.random(100_000, dtype=np.float32), rng.normal(0, 1e4, 10_000).astype(np.float32),
                        np.float32([0.0, -0.0, 65504.0, 65520.0, 1e-8, 6.1e-5, 2.0**-24, 2.0**-25, np.inf, -np.inf]),
                        # ties between two halves: round to nearest even
                        (np.arange(1, 2049, dtype=np.float32) + 0.5) * np.float32(2.0**-11)])
    np.testing.assert_array_equal(to_float16(x).view(np.uint16), x.astype(np.float16).view(np.uint16))
    assert to_float16(x.reshape(-1, 1)).shape == (len(x), 1)


def test_read_only_input_is_converted_without_a_warning(recwarn):
    h = np.linspace(0, 1, 101, dtype=np.float32).astype(np.float16)
    h.setflags(write=False)
    np.testing.assert_array_equal(to_float32(h), h.astype(np.float32))
    assert not [w for w in recwarn if "writable" in str(w.message)]
