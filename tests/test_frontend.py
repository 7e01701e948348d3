"""The time-series front end (infer.frontend): pulses found and transformed, bad recordings refused."""
import numpy as np
import pytest

from infer import frontend

FS = frontend.SAMPLE_RATE_HZ
FREQS = np.arange(100, 201) * 1.0


def smooth_spectrum(f):
    """Magnitudes flat over 95-205 Hz with cosine tapers to 80 and 220 Hz, times a ripple."""
    edge = np.clip(np.maximum(95 - f, f - 205) / 15, 0, 1)
    return 0.5 * (1 + np.cos(np.pi * edge)) * (1.5 + np.sin(2 * np.pi * f / 37))


def recording(pulse, at_s, total_s=30.0, noise=1e-5, seed=0):
    x = np.zeros(int(total_s * FS))
    i = int(at_s * FS)
    x[i:i + len(pulse)] += pulse
    return x + noise * np.random.default_rng(seed).standard_normal(len(x))


def test_a_synthetic_pulse_gives_back_the_spectrum_it_was_made_from():
    n = int(frontend.PULSE_S * FS)  # synthesized on the window's own grid: 0.5 Hz
    f = np.arange(160, 441) / 2.0
    mag = smooth_spectrum(f)
    a = mag * np.exp(-2j * np.pi * f * 0.3)  # a transient 0.3 s into its window
    got = frontend.pulses(recording(frontend.synthesize(f, a, FS, n), 7.3), FS, FREQS)
    # the onset: where the transient (its peak 0.3 s into the 7.3-s window) rises out of the noise; the
    # zero-phase band-pass smears its rise a little earlier
    assert len(got.onset_s) == 1 and 7.3 - frontend.PRE_S <= got.onset_s[0] <= 7.6
    want = mag[np.isin(f, FREQS)]
    np.testing.assert_allclose(np.abs(got.spectra[0]), want, atol=1e-3 * want.max())


def test_a_transient_longer_synthesized_keeps_its_shape_and_scales_by_the_window_ratio():
    n = int(4.0 * FS)  # a 4-s synthesis grid, analysed over the 2-s window
    f = np.arange(320, 881) / 4.0
    mag = smooth_spectrum(f)
    got = frontend.pulses(recording(frontend.synthesize(f, mag * np.exp(-2j * np.pi * f * 0.5), FS, n), 7.3), FS, FREQS)
    ratio = np.abs(got.spectra[0]) / mag[np.isin(f, FREQS)]
    np.testing.assert_allclose(ratio, 2.0, rtol=1e-3)


def test_every_pulse_is_found_once_with_its_time():
    n = int(frontend.PULSE_S * FS)
    f = np.arange(160, 441) / 2.0
    pulse = frontend.synthesize(f, smooth_spectrum(f) * np.exp(-2j * np.pi * f * 0.3), FS, n)
    x = np.zeros(int(60 * FS))
    for t in (5.0, 21.0, 40.0):
        x[int(t * FS):int(t * FS) + n] += pulse
    x += 0.01 * np.random.default_rng(1).standard_normal(len(x))
    got = frontend.pulses(x, FS, FREQS)
    assert len(got.onset_s) == 3
    assert np.all((got.onset_s >= np.array([5.0, 21.0, 40.0]) - frontend.PRE_S) & (got.onset_s <= [5.3, 21.3, 40.3]))


def test_synthesis_refuses_frequencies_off_its_grid():
    from datagen.common.errors import ConfigError
    with pytest.raises(ConfigError, match="multiples of fs/n"):
        frontend.synthesize([100.25], [1.0], FS, int(2 * FS))


@pytest.mark.parametrize("case", ["silent", "clipped", "full-scale", "low-fs", "short-window", "no-pulse", "fs-for-wav",
                                  "npy-without-fs", "stereo", "wav-header-cut", "wav-data-cut", "empty-spectra",
                                  "npy-cut"])
def test_bad_recordings_exit_2_in_one_line_and_write_nothing(case, tiny_bundle, tmp_path, capsys):
    from scipy.io import wavfile

    from infer.cli import main
    rng = np.random.default_rng(2)
    x = 0.01 * rng.standard_normal(int(20 * FS))
    x[int(5 * FS):int(7 * FS)] += np.sin(2 * np.pi * 150 * np.arange(int(2 * FS)) / FS)
    path, extra = tmp_path / "rec.npy", ["--fs", str(FS)]
    if case == "silent":
        x[:] = 0
    elif case == "clipped":
        x = np.clip(x, -0.5, 0.5)
    elif case == "low-fs":
        extra = ["--fs", "350"]
    elif case == "short-window":
        extra += ["--pulse-s", "0.5"]
    elif case == "no-pulse":
        x = rng.standard_normal(len(x))
    elif case == "npy-without-fs":
        extra = []
    elif case == "stereo":
        x = np.stack([x, x], axis=1)
    if case in ("full-scale", "fs-for-wav", "wav-header-cut", "wav-data-cut"):
        path = tmp_path / "rec.wav"
        pcm = np.round(x / np.abs(x).max() * (32767 if case == "full-scale" else 16000)).astype(np.int16)
        wavfile.write(path, int(FS), pcm)
        extra = ["--fs", str(FS)] if case == "fs-for-wav" else []
        if case.startswith("wav-"):  # a header cut inside its fmt chunk, or the data chunk cut short
            path.write_bytes(path.read_bytes()[:24 if case == "wav-header-cut" else 20_000])
    elif case == "empty-spectra":  # zero samples of the bundle's 101 frequencies
        np.save(path, np.zeros((0, 101), np.float32))
        extra = []
    else:
        np.save(path, x)
        if case == "npy-cut":
            path.write_bytes(path.read_bytes()[:1000])
    out = tmp_path / "res" / "r.json"
    capsys.readouterr()
    code = main(["localize", "--models", str(tiny_bundle), "--input", str(path), "--out", str(out), *extra])
    err = capsys.readouterr().err.strip().splitlines()
    errors = [line for line in err if line.startswith("error: ")]
    assert code == 2 and len(errors) == 1, err
    assert not out.parent.exists()


def test_a_recording_is_localized_pulse_by_pulse(tiny_bundle, tmp_path, capsys):
    import json

    from infer.cli import main
    n = int(frontend.PULSE_S * FS)
    f = np.arange(160, 441) / 2.0
    pulse = frontend.synthesize(f, smooth_spectrum(f) * np.exp(-2j * np.pi * f * 0.3), FS, n)
    x = np.zeros(int(30 * FS))
    for t in (4.0, 17.0):
        x[int(t * FS):int(t * FS) + n] += pulse
    np.save(tmp_path / "rec.npy", x + 1e-3 * np.random.default_rng(3).standard_normal(len(x)))
    out = tmp_path / "r.json"
    assert main(["localize", "--models", str(tiny_bundle), "--input", str(tmp_path / "rec.npy"), "--fs", str(FS),
                 "--out", str(out)]) == 0
    rows = json.loads(out.read_text())["samples"]
    assert len(rows) == 2 and 4.0 - frontend.PRE_S <= rows[0]["onset_s"] <= 4.3 and 17.0 - frontend.PRE_S <= rows[1]["onset_s"] <= 17.3
    assert all(r["window_start_s"] == round(r["onset_s"] - frontend.PRE_S, 3) for r in rows)
    assert rows[0]["range_km"] == rows[1]["range_km"]  # the same pulse twice: the same estimate
