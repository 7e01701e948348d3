"""`python -m infer localize --models runs/ --input X.npy --out result.json`: locate every spectrum of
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

from datagen.atomic import atomic_path
from datagen.errors import ConfigError


def add_arguments(p):
    p.add_argument("--models", required=True, help="the bundle (a runs directory with models.json)")
    p.add_argument("--input", required=True,
                   help=".npy of spectra, frequency last (complex or magnitudes); or a time series: .wav, or .npy with --fs")
    p.add_argument("--fs", type=float, default=None, metavar="HZ", help="the input .npy is a time series sampled at HZ")
    p.add_argument("--pulse-s", type=float, default=None,
                   help="time series: seconds per pulse window (default 2, the paper's 12,000 samples at 6 kHz)")
    p.add_argument("--threshold-db", type=float, default=None,
                   help="time series: pulse onset this far above the noise floor (default 10 dB)")
    p.add_argument("--out", required=True, help="result .json (a .csv is written beside it)")
    p.add_argument("--freqs", default=None, metavar="LO:HI:STEP", help="the input's frequencies in Hz, checked against the bundle's")
    p.add_argument("--backend", choices=("torch", "onnx", "onnx-int8"), default="torch")


def run(args) -> int:
    from datagen.cmd_field import grid_spec
    from .localizer import Localizer
    out = Path(args.out)
    if out.suffix != ".json":
        raise ConfigError("--out", str(out), "a path ending in .json")
    series = args.fs is not None or Path(args.input).suffix.lower() == ".wav"
    if not series and (args.pulse_s is not None or args.threshold_db is not None):
        raise ConfigError("--pulse-s/--threshold-db", args.input, "a time series input (.wav, or .npy with --fs)")
    if series and args.freqs:
        raise ConfigError("--freqs", args.freqs, "not given for a time series (its pulses are taken at the bundle's)")
    if series:
        from . import frontend
        x, fs, full = frontend.read_recording(args.input, args.fs)
        freqs = None
        pulse_s = frontend.PULSE_S if args.pulse_s is None else args.pulse_s
        threshold = frontend.THRESHOLD_DB if args.threshold_db is None else args.threshold_db
    else:
        if not Path(args.input).is_file():
            raise ConfigError("--input", args.input, "an existing .npy file")
        try:
            x = np.load(args.input, allow_pickle=False)
        except (ValueError, OSError) as e:
            raise ConfigError("--input", args.input, f"a readable .npy of numbers ({e})") from None
        freqs = grid_spec("--freqs", args.freqs) if args.freqs else None
    loc = Localizer(args.models, args.backend)
    if series:
        found = frontend.pulses(x, fs, loc.freqs_hz, pulse_s, threshold, full)
        x = found.spectra
    loc.check(x, freqs)
    rows = loc.localize(x, freqs).rows()
    if series:
        for row, t, w in zip(rows, found.onset_s, found.start_s):
            row["onset_s"], row["window_start_s"] = round(float(t), 3), round(float(w), 3)
    out.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(out) as tmp:
        tmp.write_text(json.dumps({"models": str(args.models), "input": str(args.input), "shape": list(x.shape),
                                   "samples": rows}, indent=1) + "\n")
    with atomic_path(out.with_suffix(".csv")) as tmp, open(tmp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    print(f"localize: {len(rows)} samples -> {out}, {out.with_suffix('.csv')}")
    return 0
