"""`python -m infer trial --models runs/ --out DIR`: the synthetic sea trial (infer.trial.run_trial)."""
from __future__ import annotations

from infer.commands.flags import add_backend_flag, add_bundle_flag
from infer.trial import FOCALIZE, INTERVAL_S, PULSES, SEED, SHIP_SNR_DB, SNR_DB, WATER


def add_arguments(p):
    add_bundle_flag(p)
    p.add_argument("--out", required=True, help="trial directory: trial.wav, truth.csv, metrics.json, PNGs")
    p.add_argument("--seed", type=int, default=SEED, help=f"everything random in the trial (default {SEED})")
    p.add_argument("--pulses", type=int, default=PULSES, help=f"pulses (default {PULSES}: the paper's)")
    p.add_argument("--interval-s", type=float, default=INTERVAL_S, help=f"s between pulses (default {INTERVAL_S:g})")
    p.add_argument("--snr-near", type=float, default=SNR_DB[0],
                   help=f"in-band SNR (dB, Eq. 13) over the ambient noise at 3 km (default {SNR_DB[0]:g})")
    p.add_argument("--snr-far", type=float, default=SNR_DB[1], help=f"the same at 16 km (default {SNR_DB[1]:g})")
    p.add_argument("--ship-snr", type=float, default=SHIP_SNR_DB,
                   help=f"in-band SNR (dB) over the towing ship's noise, all along the track (default {SHIP_SNR_DB:g}; 80: next to none)")
    p.add_argument("--water", default=WATER[0],
                   help="summer: a thermocline no training replica has (default); grid: the replicas' isovelocity column")
    add_backend_flag(p)
    p.add_argument("--baseline", choices=("mfp",), default=None, help="also localize with the matched-field baselines")
    p.add_argument("--data", default=None, help="with --baseline mfp: the dataset whose training shards are the replicas")
    p.add_argument("--focalize", type=int, default=None, metavar="N",
                   help=f"with --baseline mfp: focalized MFP on N pulses spread over the track (default {FOCALIZE}, or "
                        "every pulse where there are fewer; about a minute each here)")


def run(args) -> int:
    from infer.trial import run_trial
    # a default is not an error: --pulses 2 alone was refused for the 4 focalized pulses it had not asked for
    focalize = min(FOCALIZE, max(args.pulses, 0)) if args.focalize is None else args.focalize
    run_trial(args.models, args.out, args.seed, args.pulses, args.interval_s, (args.snr_near, args.snr_far),
              args.backend, args.baseline, args.data, focalize, args.water, args.ship_snr)
    return 0
