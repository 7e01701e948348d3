"""The synthetic sea trial (infer.trial): reproducible from its seed, physically what it says, refused
when asked for the impossible."""
import json

import numpy as np
import pytest


def run_trial(bundle, out, *extra):
    from infer.cli import main
    return main(["trial", "--models", str(bundle), "--out", str(out), "--pulses", "5", "--interval-s", "12", *extra])


def test_the_trial_is_reproducible_from_its_seed(tiny_bundle, tmp_path):
    grid = ("--water", "grid")  # the replicas' own column: its mode solves cost a third of the summer one's
    assert run_trial(tiny_bundle, tmp_path / "a", "--seed", "7", *grid) == 0
    assert run_trial(tiny_bundle, tmp_path / "b", "--seed", "7", *grid) == 0
    assert run_trial(tiny_bundle, tmp_path / "c", "--seed", "8", *grid) == 0
    a, b, c = ((tmp_path / d / "trial.wav").read_bytes() for d in "abc")
    assert a == b and a != c
    assert (tmp_path / "a" / "truth.csv").read_text() == (tmp_path / "b" / "truth.csv").read_text()
    ma, mb = (json.loads((tmp_path / d / "metrics.json").read_text()) for d in "ab")
    assert ma["cascade"]["range_km"] == mb["cascade"]["range_km"] and ma["seabed"] == mb["seabed"]


def test_the_trial_is_the_experiment_it_describes(tiny_bundle, tmp_path):
    out = tmp_path / "t"
    # the ship loud enough to move every pulse's SNR; the paper's interval, so that its noise (weakening
    # with range as the pulse does) drifts little over the seconds of noise before each pulse
    assert run_trial(tiny_bundle, out, "--ship-snr", "15", "--interval-s", "64") == 0
    m = json.loads((out / "metrics.json").read_text())
    assert m["pulses"] == 5 and m["detected"] == 5 and m["false_detections"] == 0
    rows = np.genfromtxt(out / "truth.csv", delimiter=",", names=True)
    np.testing.assert_allclose(rows["range_km"][[0, -1]], [3.0, 16.0])
    assert np.all((rows["depth_m"] >= 5) & (rows["depth_m"] <= 8))
    assert np.all((rows["water_depth_m"] >= 68) & (rows["water_depth_m"] <= 73))
    # range-dependent: one bathymetry out to the far end, the hydrophone moored 0.2 m above its own bottom
    b = m["bathymetry"]
    assert b["range_km"][0] == 0 and b["range_km"][-1] >= 16 and np.ptp(b["water_depth_m"]) > 0.5
    assert m["receiver_depth_m"] == pytest.approx(b["water_depth_m"][0] - 0.2, abs=1e-3)  # the profile is kept to 1 mm
    np.testing.assert_allclose(rows["water_depth_m"], np.interp(rows["range_km"], b["range_km"], b["water_depth_m"]), atol=1e-3)
    assert rows["snr_db"][0] > rows["snr_db"][-1]  # noise grows with range
    # the ship's noise on top: 15 dB below the pulse everywhere, so the pulse over all the noise is
    # 13.8 dB near (20 dB over the ambient) and 8.8 dB far (10)
    from datagen.problem.suite_prior import PRIOR
    ship = m["ship"]
    assert ship["snr_db"] == 15 and PRIOR["ship"]["beyond_m"][0] <= ship["beyond_m"] <= PRIOR["ship"]["beyond_m"][1]
    assert PRIOR["ship"]["depth_m"][0] <= ship["depth_m"] <= PRIOR["ship"]["depth_m"][1]
    np.testing.assert_allclose(rows["snr_total_db"], -10 * np.log10(10 ** (-rows["snr_db"] / 10) + 10 ** -1.5), atol=0.01)
    # each pulse's SNR, estimated from the noise before it, is the SNR the pulse was made with, against
    # the ambient and the ship's noise together (without the ship's, the near pulses would read 6 dB high)
    snr = m["snr_measured_db"]
    assert abs(snr["median_error_db"]) < 0.5 and np.all(np.abs(np.array(snr["per_pulse"]) - rows["snr_total_db"]) < 1.0)
    assert m["clipped"] == 0 and snr["below_min_snr"] == int(np.sum(np.array(snr["per_pulse"]) < 15))
    # an ocean no replica has: a summer thermocline over the isovelocity grid's; an airgun; coloured noise
    (z0, top), (ml, top2), (deep, bottom) = m["ssp"]
    assert z0 == 0 and top == top2 and top - bottom >= 20 and 5 <= ml < deep <= 50
    lo, hi = PRIOR["coloured"]["db_per_octave"]
    assert lo <= m["noise_db_per_octave"] <= hi
    assert np.all((rows["bubble_period_s"] >= 0.05) & (rows["bubble_period_s"] <= 0.1))
    assert np.all((rows["bubble_ratio"] >= 0.3) & (rows["bubble_ratio"] <= 0.7)) and np.ptp(rows["bubble_ratio"]) > 0
    # the seabed is off the grid: no training environment has it
    from datagen.problem.grids import load_config
    axes = load_config("paper").grid.axes
    assert all(not np.isclose(axes[k], v).any() for k, v in m["seabed"].items() if len(axes[k]) > 1)
    # the front end measures what was sent, up to the noise: Eq. 14 against the noiseless spectrum
    assert m["frontend_phi"]["median"] < 0.05
    from scipy.io import wavfile
    fs, pcm = wavfile.read(out / "trial.wav")
    assert fs == 6000 and pcm.dtype == np.int16 and np.abs(pcm).max() < 32767
    for f in ("fig12_trial.png", "fig13_trial.png"):
        assert (out / f).stat().st_size > 20_000
    text = (out / "README.md").read_text()
    assert "(0.7)" in text and "(7.7)" in text


def test_the_trial_runs_the_baseline_on_the_same_pulses(tiny_bundle, tiny_dataset, tmp_path):
    out = tmp_path / "t"
    assert run_trial(tiny_bundle, out, "--baseline", "mfp", "--data", str(tiny_dataset[0]), "--focalize", "0",
                     "--water", "grid") == 0
    m = json.loads((out / "metrics.json").read_text())
    assert m["mfp_exhaustive"]["pulses"] == m["cascade"]["pulses"]
    assert m["mfp_exhaustive"]["replicas"] == 16 * 30 * 191
    assert "MFP, exhaustive" in (out / "README.md").read_text()
    # the same ocean with and without the baselines: the seabed is the seed's alone
    from infer.trial import SEED, draw_seabed
    assert m["seabed"] == draw_seabed(SEED) and m["seed"] == SEED
    assert m["water"] == "grid" and m["ssp"] == [[0.0, 1480.0], [73.0, 1480.0]]  # the replicas' own column


def test_fewer_pulses_than_the_default_focalization_focalize_them_all(monkeypatch):
    """--pulses 2 alone was refused: its default --focalize 4 exceeded the pulses."""
    import argparse

    from infer import trial
    from infer.commands import trial as command
    seen = []
    monkeypatch.setattr(trial, "run_trial", lambda *a: seen.append(a[9]))
    for given, expected in (([], [2]), (["--focalize", "1"], [1])):
        p = argparse.ArgumentParser()
        command.add_arguments(p)
        seen.clear()
        command.run(p.parse_args(["--models", "m", "--out", "o", "--pulses", "2", *given]))
        assert seen == expected
    p = argparse.ArgumentParser()
    command.add_arguments(p)
    command.run(p.parse_args(["--models", "m", "--out", "o"]))
    assert seen[-1] == trial.FOCALIZE  # the default where the pulses allow it


def test_the_ambient_noise_falls_with_frequency_at_white_noise_power_in_band():
    from infer import frontend
    from infer.trial import ambient
    fs, n, k = 6000.0, int(frontend.PULSE_S * 6000), 200
    x = ambient(k * n, -6.0, fs, np.arange(100, 201.0), np.random.default_rng(0)).reshape(k, n)
    low, high = (np.mean(np.abs(frontend.dft(x, fs, f)) ** 2) for f in (np.arange(100, 111.0), np.arange(190, 201.0)))
    assert 10 * np.log10(high / low) == pytest.approx(-6 * np.log2(195 / 105), abs=0.6)  # 3 sigma of 2,200 bins
    # over the band, the power per frequency of unit-variance white noise: 4 / n (Eq. 13 keeps its meaning)
    assert np.mean(np.abs(frontend.dft(x, fs, np.arange(100, 201.0))) ** 2) == pytest.approx(4 / n, rel=0.05)


def test_the_ambient_noise_at_a_prime_length_is_the_circular_filters_away_from_the_ends():
    from infer.trial import AMBIENT_FLOOR_HZ, ambient
    fs, n, band = 6000.0, 600_011, np.arange(100, 201.0)  # a prime: no fast FFT of this length exists
    x = ambient(n, -6.0, fs, band, rng := np.random.default_rng(3))
    after = rng.standard_normal()  # the ambient draws n white samples, no more: what follows it is unchanged
    white = np.random.default_rng(3).standard_normal(n + 1)
    f = np.fft.rfftfreq(n, 1 / fs)  # the reference: the same gain, applied circularly at the length itself
    gain = 10 ** (-6.0 / 20 * np.log2(np.maximum(f, AMBIENT_FLOOR_HZ) / 100))
    gain /= np.sqrt(np.mean(gain[(f >= 100) & (f <= 200)] ** 2))
    ref = np.fft.irfft(np.fft.rfft(white[:n]) * gain, n)
    inner = slice(int(fs), n - int(fs))  # a second from either end: the gain's impulse response has died out
    assert after == white[n] and np.sqrt(np.mean((x - ref)[inner] ** 2) / np.mean(ref ** 2)) < 1e-4


def test_the_ship_noise_follows_its_channel_and_level_without_ripple():
    from infer import frontend
    from infer.trial import ship_noise
    fs, hop, k = 6000.0, 6000 * 8, 24
    f, band = np.arange(80, 220.25, 0.25), np.arange(100, 201.0)
    level = np.where(np.arange(k) < k // 2, 1.0, 10.0)  # the ship's level steps up 10 dB halfway
    gain = np.tile(np.where(f < 150, 1.0, 2.0), (k, 1))  # its channel 6 dB louder above 150 Hz
    x = ship_noise(f, gain, level, hop * (k - 1), hop, fs, band, np.random.default_rng(0))
    n = int(frontend.PULSE_S * fs)
    power = np.abs(frontend.dft(x[:len(x) // n * n].reshape(-1, n), fs, band)) ** 2 / (4 / n)  # in white noise's units
    t = (np.arange(len(power)) + 0.5) * frontend.PULSE_S  # block j spans (j - 1) 8 s to (j + 1) 8 s
    quiet, loud = t < (k // 2) * 8 - 8, t > (k // 2) * 8 + 8
    assert power[quiet].mean() == pytest.approx(1.0, rel=0.05) and power[loud].mean() == pytest.approx(10.0, rel=0.05)
    high = band >= 150
    assert power[loud][:, high].mean() / power[loud][:, ~high].mean() == pytest.approx(4.0, rel=0.1)
    # windows at block centres and at block edges hear the same power: the sine windows' squares sum to one
    off = np.abs(t % 8 - 4)  # 4: a block's centre (the neighbours' windows at zero); 0: two blocks half each
    centre, edge = off > 2, off < 2
    ratio = power[centre & loud].mean() / power[edge & loud].mean()
    assert ratio == pytest.approx(1.0, abs=0.12)


@pytest.mark.parametrize("extra, field", [(["--interval-s", "3"], "--interval-s"), (["--baseline", "mfp"], "--data"),
                                          (["--pulses", "0"], "--pulses"), (["--snr-far", "200"], "--snr-far"),
                                          (["--water", "winter"], "--water"), (["--ship-snr", "-30"], "--ship-snr"),
                                          (["--seed", "-1"], "--seed")])
def test_bad_trial_arguments_exit_2_before_any_work(extra, field, tiny_bundle, tmp_path, capsys):
    out = tmp_path / "t"
    assert run_trial(tiny_bundle, out, *extra) == 2
    assert capsys.readouterr().err.strip().startswith(f"error: {field}")
    assert not out.exists()
