"""Field: the modal sum, its fast paths, reciprocity and the float64 phase."""
import numpy as np
import pytest

from datagen.common.errors import ConfigError
from datagen.physics import field, modes
from datagen.physics.environment import BASELINE
from datagen.problem.grids import FREQS_HZ, RANGES_M, SOURCE_DEPTHS_M

THERMO = BASELINE.replace(ssp=((0, 1520.0), (15, 1520.0), (35, 1480.0), (70, 1478.0)))


def direct_sum(m, zs, zr, r):
    """KRAKEN FIELD, one point at a time in complex128."""
    phi = m.shapes([zs, zr])  # (F, M, 2)
    k = m.k
    with np.errstate(divide="ignore", invalid="ignore"):
        terms = np.where(m.valid, phi[..., 0] * phi[..., 1] * np.exp(-1j * k * r) / np.sqrt(k * r), 0)
    return field.KRAKEN_FIELD_FACTOR * terms.sum(-1)


@pytest.mark.parametrize("env", [BASELINE, THERMO])
def test_field_is_the_modal_sum(env):
    freqs = FREQS_HZ[::10]
    p = field.pressure(env, freqs, SOURCE_DEPTHS_M, RANGES_M)
    assert p.dtype == np.complex64 and p.shape == (30, 191, len(freqs)) and p.flags.c_contiguous
    m = modes.solve(env, freqs)
    rng = np.random.default_rng(0)
    for iz, ir in zip(rng.integers(0, 30, 20), rng.integers(0, 191, 20)):
        ref = direct_sum(m, SOURCE_DEPTHS_M[iz], env.receiver_depth_m, RANGES_M[ir])
        np.testing.assert_allclose(p[iz, ir], ref, rtol=2e-5, atol=1e-6 * np.abs(ref).max())


def exact_phasors(k, r):
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(k[..., None] != 0, field.KRAKEN_FIELD_FACTOR * np.exp(-1j * k[..., None] * r)
                        / np.sqrt(k[..., None] * r), 0)


@pytest.mark.parametrize("ranges", [RANGES_M, np.concatenate([RANGES_M[:50], RANGES_M[50::3] + 7.0]),
                                    np.concatenate([RANGES_M[:1], RANGES_M])],
                         ids=["uniform", "irregular", "first-range-twice"])
def test_phasors_carry_the_phase_in_float64(ranges):
    """At 20 km, k r ~ 1.7e4 rad: a float32 phase would be off by ~1e-3 rad; the running
    product in float64 leaves only the complex64 rounding of the result. A step of 0 m keeps the
    phasor, and a zero k anywhere in a row (not only the padding) gives a mode of zeros."""
    k = modes.solve(BASELINE, FREQS_HZ).k.copy()
    k[7, 2] = 0
    ph = field.range_phasors(k, ranges)
    assert ph.dtype == np.complex64
    ref = exact_phasors(k, ranges)
    assert np.max(np.abs(ph - ref)) <= 1e-6 * np.max(np.abs(ref))


def test_frequencies_without_a_trapped_mode_have_no_field():
    """5 m of water over 2 m of 1650 m/s sediment and a 1700 m/s basement traps no mode below about
    150 Hz: the sum over each run of frequencies with as many modes gives zeros where there are
    none, and the direct sum elsewhere."""
    env = BASELINE.replace(water_depth_m=5.0, sediment_thickness_m=2.0, sediment_speed_m_s=1650.0,
                           basement_speed_m_s=1700.0, receiver_height_m=1.0)
    freqs = FREQS_HZ[::5]
    m = modes.solve(env, freqs)
    assert m.count[0] == 0 and m.count[-1] > 0
    p = field.pressure_from_modes(m, [2.0, 3.5], RANGES_M[::10])
    for i, r in enumerate(RANGES_M[::10]):
        for j, zs in enumerate((2.0, 3.5)):
            np.testing.assert_allclose(p[j, i], direct_sum(m, zs, env.receiver_depth_m, r), rtol=1e-5, atol=1e-12)
    assert np.all(p[..., m.count == 0] == 0)


def test_reciprocity_source_and_receiver_swap():
    zs, zr = 23.0, BASELINE.receiver_depth_m
    a = field.pressure(BASELINE, FREQS_HZ[::25], [zs], RANGES_M[::20])
    swapped = BASELINE.replace(receiver_height_m=BASELINE.water_depth_m - zs)
    b = field.pressure(swapped, FREQS_HZ[::25], [zr], RANGES_M[::20])
    np.testing.assert_allclose(a, b, rtol=1e-5)


def test_spreading_and_attenuation_make_far_ranges_quieter():
    p = field.pressure(BASELINE, FREQS_HZ, SOURCE_DEPTHS_M, RANGES_M)
    tl = field.transmission_loss_db(p)
    near, far = np.median(tl[:, :20]), np.median(tl[:, -20:])
    # cylindrical spreading alone gives 10 log10(19.5 / 2) ~ 10 dB between these bands
    assert far - near > 10.0
    assert np.all(np.isfinite(tl))


@pytest.mark.parametrize("depths, ranges, field_name", [
    ([2.0, 70.0], [1000.0], "source_depths[1]"),
    ([-1.0], [1000.0], "source_depths[0]"),
    ([10.0], [0.0], "ranges[0]"),
])
def test_bad_positions_are_refused_before_any_work(depths, ranges, field_name):
    with pytest.raises(ConfigError) as e:
        field.pressure(BASELINE, FREQS_HZ, depths, ranges)
    assert e.value.field == field_name


def test_magnitudes_are_the_field_modulus_sample_major():
    m = modes.solve(THERMO, FREQS_HZ)
    q = field.magnitudes_from_modes(m, SOURCE_DEPTHS_M, RANGES_M)
    p = field.pressure_from_modes(m, SOURCE_DEPTHS_M, RANGES_M)
    assert q.shape == (30, 191, 101) and q.dtype == np.float32 and q.flags.c_contiguous
    np.testing.assert_allclose(q, np.abs(p), rtol=1e-6)


@pytest.mark.parametrize("env", [BASELINE, THERMO])
def test_features_of_the_frequency_first_field_are_those_of_its_magnitudes(env):
    """features_frequency_major takes |p| and Eqs. 2-4 straight from the modal sum's layout: the
    same float16 and float32 features as `features` of the engine's magnitudes, bit for bit."""
    from datagen.problem.features import features, features_frequency_major
    m = modes.solve(env, FREQS_HZ)
    p = field.modal_sum(m, SOURCE_DEPTHS_M, RANGES_M)
    assert p.shape == (101, 30, 191) and p.dtype == np.complex64
    assert np.array_equal(p.transpose(1, 2, 0), field.pressure_from_modes(m, SOURCE_DEPTHS_M, RANGES_M))
    q = field.magnitudes_from_modes(m, SOURCE_DEPTHS_M, RANGES_M)
    for dtype in (np.float16, np.float32):
        got, ref = features_frequency_major(p, dtype=dtype), features(q, dtype=dtype)
        assert got.dtype == ref.dtype and got.shape == ref.shape and np.array_equal(got, ref)
