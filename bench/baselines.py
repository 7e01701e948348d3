"""The matched-field baselines' time (infer.mfp) beside the cascade's, like for like: ONE core, warm, the
same samples; one sample's latency and a batch's throughput in separate tables, never one column.

Samples: case 3 of configs/paper.yaml (Table 4, off the grid) at 32 ranges (1.3-19.9 km) x 8 depths
(4-53 m), magnitudes from the normal-mode engine: 256 samples. Latency cycles through them, a
different sample each call; the batch is all 256.

(a) one sample, median of --calls calls after two warm-up calls, arms alternating call by call:
- cascade: Localizer.localize on one sample (torch fp32, 1 thread), as the bundle routes (with random
  weights every step-1 route is above infer.cascade.ROUTE_FLOOR, so nine networks run a sample) and
  with step 1 made confident (`confident`: one route, three networks, as a trained model's confident
  samples take); the routes per sample are recorded;
- exhaustive MFP with the replica features computed once (infer.mfp.ReplicaBank: unit-norm float32
  rows, one matrix-vector product and an argmax per sample), over the tiny grid's replicas
  (configs/tiny.yaml: 16 environments x 30 depths x 191 ranges = 91,680, computed in memory by the
  engine, not timed) and over a bank of at least BIG_REPLICAS (the tiny replicas repeated, a bank
  far larger than the caches, so the cost per replica is the memory-bound one a large database
  pays), and with --replicas DATA over that dataset's training shards (the mini's 16.5 M);
- the paper grid's 798,716,160 replicas by the stated formula: seconds per replica of the largest
  bank measured x 798,716,160 (the bank itself would be 323 GB of float32, read once per sample);
- focalized MFP (infer.mfp.focalize, its defaults: differential evolution, popsize 15, maxiter 60,
  polish, over the paper grid's spans (its fixed parameters held), started from the sample's exhaustive match) on --focalize
  of the samples: seconds, evaluations, Eq. 14 reached and the errors. One sample per run by nature.
(b) batched throughput, samples/s of one call on all 256 samples, median of 3 calls: the cascade;
  exhaustive MFP with the bank; the pass over the replicas that recomputes their features
  (infer.mfp.best_matches, what `exhaustive` does over shards), whose per-pass seconds are also given.

Run alone (`python bench/baselines.py --bundle DIR [--replicas out/mini/data]`, writes
bench/results/baselines.json; DIR: a bundle, or where it holds none, bench/infer.py's synthetic
full-size one (the nine Table 1 ResNet50-1D, random weights: speed does not depend on them) is built
there and kept) or from bench/infer.py, which passes its torch Localizer.
"""
from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):  # one core: numpy's BLAS too
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import datetime  # noqa: E402
import itertools  # noqa: E402
import json  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
RESULT = ROOT / "bench" / "results" / "baselines.json"
SAMPLE_RANGES_KM = np.round(np.linspace(1.3, 19.9, 32), 2)
SAMPLE_DEPTHS_M = (4.0, 11.0, 18.0, 25.0, 32.0, 39.0, 46.0, 53.0)
PAPER_REPLICAS = 139_392 * 30 * 191
BIG_REPLICAS = 2_000_000  # 808 MB of float32 features: beyond any cache
PAPER_S = {"networks_one_i7_core": 0.125, "saga": 600.0}


def samples():
    """(magnitudes (256, F), ranges m, depths m, the paper Config), depth-major."""
    from datagen.physics.field import pressure
    from datagen.problem.grids import load_config
    config = load_config("paper")
    mags = np.abs(pressure(config.test_cases["case3"], config.freqs_hz, list(SAMPLE_DEPTHS_M), SAMPLE_RANGES_KM * 1e3))
    z, r = np.meshgrid(SAMPLE_DEPTHS_M, SAMPLE_RANGES_KM * 1e3, indexing="ij")
    return mags.reshape(-1, mags.shape[-1]).astype(np.float32), r.ravel(), z.ravel(), config


def tiny_replicas(freqs_hz) -> list:
    """The tiny grid's replicas as best_matches blocks: (|p| (Z, R, F), ranges m, depths m, env index)."""
    from datagen.physics.field import magnitudes_from_modes
    from datagen.physics.modes import solve
    from datagen.problem.grids import load_config
    tiny = load_config("tiny")
    return [(magnitudes_from_modes(solve(tiny.grid.environment(i), freqs_hz), tiny.source_depths_m, tiny.ranges_m),
             tiny.ranges_m, tiny.source_depths_m, i) for i in range(len(tiny.grid))]


def one_sample(arms: dict, pool: np.ndarray, calls: int) -> dict:
    """Median seconds of each arm on one sample per call, a different one each call, arms alternating."""
    sec = {name: [] for name in arms}
    for i in range(calls + 2):  # two warm-up calls
        for name, f in arms.items():
            t0 = time.perf_counter()
            f(pool[i % len(pool)])
            if i >= 2:
                sec[name].append(time.perf_counter() - t0)
    return {name: statistics.median(s) for name, s in sec.items()}


def batched(arms: dict, x: np.ndarray, repeats: int = 3) -> dict:
    """Samples/s of each arm on the whole batch x per call (median of `repeats` after one warm-up)."""
    sec = {name: [] for name in arms}
    for i in range(repeats + 1):
        for name, f in arms.items():
            t0 = time.perf_counter()
            f(x)
            if i:
                sec[name].append(time.perf_counter() - t0)
    return {name: {"samples_per_s": round(len(x) / statistics.median(s), 1),
                   "seconds_per_call": round(statistics.median(s), 4)} for name, s in sec.items()}


def confident(localizer):
    """The same Localizer with step 1's temperature at 0.001: every sample takes one route (three
    networks), as a trained model's confident samples do; random weights spread step 1's belief so
    that every route's step-2 pair runs (nine networks a sample)."""
    import copy
    out = copy.copy(localizer)
    out.temperature = {**localizer.temperature, localizer.step1.name: 1e-3}
    return out


def routes(localizer, mags) -> float:
    """Mean number of step-1 routes the cascade runs per sample (infer.cascade.ROUTE_FLOOR)."""
    from datagen.problem.features import features
    from infer.calibration import softmax
    from infer.cascade import ROUTE_FLOOR
    name = localizer.step1.name
    p = softmax(localizer.logits(name, features(mags, localizer.n_f)) / localizer.temperature[name])
    return float(np.mean(np.sum(p > ROUTE_FLOOR, axis=1)))


def baselines(localizer, focalize_n: int, calls: int = 20, replicas=None) -> dict:
    from infer.mfp import ReplicaBank, Space, best_matches, focalize
    mags, r, z, config = samples()
    blocks = tiny_replicas(config.freqs_hz)
    tiny = ReplicaBank(blocks)
    big = ReplicaBank(itertools.chain.from_iterable(itertools.repeat(blocks, -(-BIG_REPLICAS // len(tiny)))))
    banks = {"tiny": tiny, "big": big}
    if replicas is not None:
        from datagen.dataset.dataset import Dataset
        print(f"baselines: the replica bank of {replicas} ...", file=sys.stderr, flush=True)
        banks["data"] = ReplicaBank.of_dataset(Dataset(replicas))
    one_route = confident(localizer)
    arms = {"cascade": localizer.localize, "cascade_one_route": one_route.localize,
            **{f"mfp_bank_{k}": b.best for k, b in banks.items()}}
    lat = one_sample(arms, mags, calls)
    largest = max(banks, key=lambda k: len(banks[k]))
    per_replica = lat[f"mfp_bank_{largest}"] / len(banks[largest])
    found = tiny.best(mags)
    from datagen.problem.grids import load_config
    space, matched = Space.of_config(config), Space.of_config(load_config("tiny"))  # the bounds; the bank's grid
    fo = []
    for i in range(min(focalize_n, len(mags))):
        j = len(mags) // max(focalize_n, 1) * i + 7  # spread over the ranges and depths
        f = focalize(mags[j], space, x0=matched.start(found, j), seed=j, ssp=matched.start_ssp(found, j))
        fo.append({"range_km": r[j] / 1e3, "depth_m": z[j], "seconds": round(f.seconds, 1), "evaluations": f.evaluations,
                   "phi": round(f.phi, 5), "range_error_km": round(abs(f.range_m - r[j]) / 1e3, 3),
                   "depth_error_m": round(abs(f.depth_m - z[j]), 2)})
    thr = batched({"cascade": localizer.localize, "cascade_one_route": one_route.localize, "mfp_bank_tiny": tiny.best, f"mfp_bank_{largest}": banks[largest].best,
                   "mfp_pass_tiny": lambda x: best_matches(x, blocks, progress=False)}, mags)
    thr["mfp_pass_tiny"]["note"] = "features of the 91,680 replicas recomputed in the pass: seconds_per_call is per pass"
    return {
        "samples": {"case": "case3", "ranges_km": SAMPLE_RANGES_KM.tolist(), "depths_m": list(SAMPLE_DEPTHS_M),
                    "count": len(mags)},
        "cascade_routes_per_sample": {"cascade": routes(localizer, mags), "cascade_one_route": routes(one_route, mags)},
        "one_sample_s": {"cascade_torch": round(lat["cascade"], 5),
                         "cascade_torch_one_route": round(lat["cascade_one_route"], 5),
                         **{f"mfp_exhaustive_{k}": {"replicas": len(b), "s": round(lat[f"mfp_bank_{k}"], 5)}
                            for k, b in banks.items()},
                         "mfp_exhaustive_paper_grid_formula": {
                             "replicas": PAPER_REPLICAS, "s": round(per_replica * PAPER_REPLICAS, 1),
                             "formula": f"{per_replica * 1e9:.3f} ns per replica (the {largest} bank, "
                                        f"{len(banks[largest]):,} replicas) x {PAPER_REPLICAS:,}"},
                         "mfp_focalized": round(statistics.mean(f["seconds"] for f in fo), 1) if fo else None},
        "batched": {**thr, "batch": len(mags)},
        "mfp_exhaustive_tiny_errors": {"range_mae_km": round(float(np.mean(np.abs(found.range_m - r))) / 1e3, 3),
                                       "depth_mae_m": round(float(np.mean(np.abs(found.depth_m - z))), 2)},
        "mfp_focalized": {"runs": fo, "settings": "differential_evolution popsize 15, maxiter 60, tol 0.01, polish; "
                                                  "the paper grid's spans, its fixed parameters held (infer.mfp.Space.bounds), "
                                                  "started from the exhaustive match over the tiny replicas"},
        "paper_s_per_sample": PAPER_S,
    }


def print_baselines(b: dict):
    o, t = b["one_sample_s"], b["batched"]
    print("one sample, one core, warm (seconds): cascade (torch) {:.4g} ({:.1f} routes a sample), one route {:.4g}; ".format(
        o["cascade_torch"], b["cascade_routes_per_sample"]["cascade"], o["cascade_torch_one_route"]) + "; ".join(
        f"MFP exhaustive, features precomputed, {v['replicas']:,} replicas {v['s']:.4g}"
        for k, v in o.items() if k.startswith("mfp_exhaustive_") and "formula" not in v)
        + f"; paper grid by formula {o['mfp_exhaustive_paper_grid_formula']['s']:g} "
          f"({o['mfp_exhaustive_paper_grid_formula']['formula']}); focalized {o['mfp_focalized']} "
          f"(paper: networks {PAPER_S['networks_one_i7_core']}, SAGA {PAPER_S['saga']:g})")
    print(f"batched, {t['batch']} samples a call (samples/s): " + "; ".join(
        f"{k} {v['samples_per_s']:g}" for k, v in t.items() if isinstance(v, dict)))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--bundle", required=True, metavar="DIR",
                    help="the cascade's bundle; where DIR holds none, bench/infer.py's synthetic full-size one is built there")
    ap.add_argument("--replicas", default=None, metavar="DATA", help="also a bank of this dataset's training shards")
    ap.add_argument("--calls", type=int, default=20, help="timed one-sample calls per arm (default 20)")
    ap.add_argument("--focalize", type=int, default=2, metavar="N", help="focalized MFP on N samples (default 2)")
    ap.add_argument("--core", type=int, default=None, help="the core to pin to (default: the last allowed one)")
    args = ap.parse_args(argv)
    allowed = sorted(os.sched_getaffinity(0))
    core = allowed[-1] if args.core is None else args.core
    if core not in allowed or args.calls < 1 or args.focalize < 0:
        ap.error(f"allowed: --core in {allowed}, --calls >= 1, --focalize >= 0")
    os.sched_setaffinity(0, {core})
    import torch
    torch.set_num_threads(1)
    sys.path.insert(0, str(ROOT))
    from machine import cpu_model, git  # bench/machine.py

    from infer.cascade import Localizer
    t0, load = time.perf_counter(), os.getloadavg()
    bundle = Path(args.bundle)
    if not (bundle / "models.json").is_file():  # build bench/infer.py's synthetic full-size bundle there
        import importlib.util

        from datagen.problem.grids import load_config
        spec = importlib.util.spec_from_file_location("bench_infer", ROOT / "bench" / "infer.py")
        bench_infer = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(bench_infer)
        cfg = load_config("paper")
        print(f"building the synthetic bundle (9 x ResNet50-1D, random weights) in {bundle} ...", flush=True)
        bench_infer.build_bundle(bundle, cfg.models, True, np.asarray(cfg.freqs_hz))
    res = baselines(Localizer(args.bundle, "torch"), args.focalize, args.calls, args.replicas)
    res.update(bundle=args.bundle, core=core, cpu=cpu_model(), torch=torch.__version__, commit=git("rev-parse", "HEAD"),
               date=datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
               command="python bench/baselines.py " + " ".join(argv if argv is not None else sys.argv[1:]),
               wall_s=round(time.perf_counter() - t0, 1),
               load_average={"before_1min": round(load[0], 2), "after_1min": round(os.getloadavg()[0], 2)})
    print_baselines(res)
    RESULT.write_text(json.dumps(res, indent=1) + "\n")
    print(f"wrote {RESULT.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
