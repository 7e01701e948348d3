"""`python -m infer localize --models runs/ --input X.npy --out result.json`: range and depth of every
spectrum (or pulse of a recording, or pre-cut clip) with 90 % credible intervals,
per-pulse SNR and flags, JSON + CSV (infer.inputs.localize_file)."""
from __future__ import annotations

from pathlib import Path

from infer.commands.flags import add_backend_flag, add_bundle_flag


def add_arguments(p):
    add_bundle_flag(p)
    p.add_argument("--input", required=True,
                   help=".npy of spectra, frequency last (complex or magnitudes); or a time series: .wav, or .npy with --fs")
    p.add_argument("--fs", type=float, default=None, metavar="HZ", help="the input .npy is a time series sampled at HZ")
    p.add_argument("--pulse-s", type=float, default=None,
                   help="time series: seconds per pulse window (default 2, the paper's 12,000 samples at 6 kHz)")
    p.add_argument("--threshold-db", type=float, default=None,
                   help="time series: pulse onset this far above the noise floor (default 10 dB)")
    p.add_argument("--clips", action="store_true",
                   help="time series: pre-cut, one pulse per --pulse-s window (or per row of a (clips, N) .npy)")
    p.add_argument("--min-snr-db", type=float, default=None,
                   help="time series: flag pulses whose estimated SNR is below this (default 15 dB)")
    p.add_argument("--out", required=True, help="result .json (a .csv is written beside it)")
    p.add_argument("--freqs", default=None, metavar="LO:HI:STEP", help="the input's frequencies in Hz, checked against the bundle's")
    add_backend_flag(p)


def run(args) -> int:
    from infer.inputs import localize_file
    rows = localize_file(args.models, args.input, args.out, args.fs, args.pulse_s, args.threshold_db, args.freqs,
                         args.backend, args.clips, args.min_snr_db)
    print(f"localize: {len(rows)} samples -> {args.out}, {Path(args.out).with_suffix('.csv')}")
    return 0
