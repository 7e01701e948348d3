"""Localizing a file (`python -m infer localize --models runs/ --input X.npy --out result.json`): every spectrum of
X (complex pressure or magnitudes, frequency last, any leading axes, at the bundle's frequencies;
--freqs names X's frequencies when they must be checked). Writes result.json and result.csv: per
sample the range (km), depth (m), step-1 interval and 90 % credible intervals. A wrong shape, NaN,
all-zero spectra, another frequency grid, a missing or incomplete bundle: one line, exit 2, nothing
written.

A time series instead (Sec. IV): `--input rec.wav`, or `--input rec.npy --fs 6000` (one channel):
the front end (infer.frontend) finds its pulses and takes each one's spectrum at the bundle's
frequencies; every pulse is localized, with its onset time (s). A silent or clipped recording, a
sampling rate too low for the bundle's highest frequency, a --pulse-s shorter than 1 / (frequency
step): one line, exit 2, nothing written."""
from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np

from datagen.common.errors import ConfigError
from datagen.common.files import atomic_path


def localize_file(models, input_path, out, fs_hz: float | None = None, pulse_s: float | None = None,
                  threshold_db: float | None = None, freqs: str | None = None, backend: str = "torch") -> list[dict]:
    """Localize every spectrum (or, for a time series, every pulse) of input_path with the bundle in
    `models`; writes OUT (.json) and the .csv beside it and returns the rows. fs_hz: the input .npy is a
    time series at this rate; freqs: the spectra's frequencies as LO:HI:STEP, checked against the
    bundle's."""
    from datagen.problem.grids import grid_spec
    from infer.cascade import Localizer
    out = Path(out)
    if out.suffix != ".json":
        raise ConfigError("--out", str(out), "a path ending in .json")
    series = fs_hz is not None or Path(input_path).suffix.lower() == ".wav"
    if not series and (pulse_s is not None or threshold_db is not None):
        raise ConfigError("--pulse-s/--threshold-db", input_path, "a time series input (.wav, or .npy with --fs)")
    if series and freqs:
        raise ConfigError("--freqs", freqs, "not given for a time series (its pulses are taken at the bundle's)")
    if series:
        from infer import frontend
        x, fs, full = frontend.read_recording(input_path, fs_hz)
        freqs = None
        pulse_s = frontend.PULSE_S if pulse_s is None else pulse_s
        threshold_db = frontend.THRESHOLD_DB if threshold_db is None else threshold_db
    else:
        if not Path(input_path).is_file():
            raise ConfigError("--input", input_path, "an existing .npy file")
        try:
            x = np.load(input_path, allow_pickle=False)
        except (ValueError, OSError, EOFError) as e:
            raise ConfigError("--input", input_path, f"a readable .npy of numbers ({e})") from None
        freqs = grid_spec("--freqs", freqs) if freqs else None
    loc = Localizer(models, backend)
    if series:
        found = frontend.pulses(x, fs, loc.freqs_hz, pulse_s, threshold_db, full)
        x = found.spectra
    loc.check(x, freqs)
    rows = loc.localize(x, freqs).rows()
    if series:
        for row, t, w in zip(rows, found.onset_s, found.start_s):
            row["onset_s"], row["window_start_s"] = round(float(t), 3), round(float(w), 3)
    out.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(out) as tmp:
        tmp.write_text(json.dumps({"models": str(models), "input": str(input_path), "shape": list(x.shape),
                                   "samples": rows}, indent=1) + "\n")
    with atomic_path(out.with_suffix(".csv")) as tmp, open(tmp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    return rows
