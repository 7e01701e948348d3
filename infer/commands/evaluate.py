"""`python -m infer evaluate --models runs/ --data DIR --out report/`: the paper's tests (infer.evaluate), or
with `--suite mismatch --mismatch SUITE` the mismatch suite (infer.mismatch)."""
from __future__ import annotations

from datagen.common.errors import ConfigError
from infer.commands.flags import add_backend_flag, add_bundle_flag


def add_arguments(p):
    add_bundle_flag(p)
    p.add_argument("--data", required=True, help="the dataset with its evaluation sets (python -m datagen generate); "
                   "its training shards are MFP's default replica database")
    p.add_argument("--suite", choices=("paper", "mismatch"), default="paper",
                   help="paper: the paper's tests (default); mismatch: the networks and exhaustive MFP on --mismatch")
    p.add_argument("--mismatch", default=None, metavar="SUITE",
                   help="--suite mismatch: a directory written by `python -m datagen mismatch`")
    p.add_argument("--out", required=True, help="report directory: metrics.json, README.md, PNGs")
    add_backend_flag(p)
    p.add_argument("--compare", default=None, metavar="BUNDLE",
                   help="a second bundle (e.g. noise-augmented models) whose SNR curves Fig. 10 shows beside; "
                        "it needs only ResNet50-1 and the ResNet50-2-2 pair")
    p.add_argument("--baseline", choices=("mfp",), default=None, help="also run the matched-field baselines (infer.mfp)")
    p.add_argument("--replicas", default=None, help="--baseline mfp or --suite mismatch: the replica database "
                   "(default: --data's training shards)")
    p.add_argument("--focalize", type=int, default=None, metavar="N",
                   help="focalized MFP on N samples per case with --baseline mfp (default 1), or per factor with "
                        "--suite mismatch (default 0); about 30 s each")


def run(args) -> int:
    if args.suite == "mismatch":
        if not args.mismatch:
            raise ConfigError("--mismatch", None, "a suite directory (python -m datagen mismatch) with --suite mismatch")
        if args.compare or args.baseline:
            raise ConfigError("--compare/--baseline", args.compare or args.baseline,
                              "none with --suite mismatch (it always runs the exhaustive search beside the networks)")
        from datagen.common.errors import check_range
        n = int(check_range("--focalize", 0 if args.focalize is None else args.focalize, 0, 1000, unit="samples"))
        from infer.mismatch import evaluate_suite
        evaluate_suite(args.models, args.data, args.mismatch, args.out, args.backend, args.replicas, n)
        return 0
    if args.mismatch:
        raise ConfigError("--mismatch", args.mismatch, "given with --suite mismatch")
    from infer.evaluate import evaluate
    if args.baseline is None and (args.replicas or args.focalize is not None):
        raise ConfigError("--replicas/--focalize", args.replicas or args.focalize, "given with --baseline mfp")
    evaluate(args.models, args.data, args.out, args.backend, args.compare, args.baseline, args.replicas,
             1 if args.focalize is None else args.focalize)
    return 0
