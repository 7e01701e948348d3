"""The matched-field baselines' seconds per sample (infer.mfp), beside the cascade's on the same samples;
called by bench/infer.py in the same run.

Samples: case 3 of configs/paper.yaml (Table 4, off the grid) at SAMPLE_RANGES_KM, source depth 12 m,
magnitudes from the normal-mode engine.

- cascade: Localizer.localize on one sample at a time (the torch arm of bench/infer.py), median.
- exhaustive: infer.mfp.best_matches over the tiny grid's replicas (configs/tiny.yaml: 16
  environments x 30 depths x 191 ranges, computed once in memory by the engine, not timed), all
  samples in one pass; seconds per sample = pass / samples. Its cost is linear in the replicas, so
  the paper grid's 798,716,160 replicas take (that) x 798,716,160 / 91,680: an extrapolation,
  labelled as one.
- focalized: infer.mfp.focalize with its defaults (differential evolution, popsize 15, maxiter 60,
  polish) over the paper config's bounds, started from the sample's exhaustive match, on the first
  --focalize samples: seconds, evaluations, Eq. 14 reached and the errors.
"""
from __future__ import annotations

import statistics
import time

import numpy as np

SAMPLE_RANGES_KM = (2.5, 6.0, 8.0, 12.0, 17.5)
SAMPLE_DEPTH_M = 12.0
PAPER_REPLICAS = 139_392 * 30 * 191


def samples():
    """(magnitudes (S, F), ranges m, depth m, the paper Config)."""
    from datagen.physics.field import pressure
    from datagen.problem.grids import load_config
    config = load_config("paper")
    r = np.array(SAMPLE_RANGES_KM) * 1e3
    mags = np.abs(pressure(config.test_cases["case3"], config.freqs_hz, [SAMPLE_DEPTH_M], r)[0])
    return mags, r, config


def tiny_replicas(freqs_hz) -> list:
    """The tiny grid's replicas as best_matches blocks: (|p| (Z, R, F), ranges m, depths m, env index)."""
    from datagen.physics.field import magnitudes_from_modes
    from datagen.physics.modes import solve
    from datagen.problem.grids import load_config
    tiny = load_config("tiny")
    return [(magnitudes_from_modes(solve(tiny.grid.environment(i), freqs_hz), tiny.source_depths_m, tiny.ranges_m),
             tiny.ranges_m, tiny.source_depths_m, i) for i in range(len(tiny.grid))]


def baselines(localizer, focalize_n: int, calls: int = 20) -> dict:
    from infer.mfp import Space, best_matches, focalize
    mags, r, config = samples()
    sec = []
    for i in range(calls + 2):  # two warm-up calls
        t0 = time.perf_counter()
        localizer.localize(mags[i % len(mags)])
        if i >= 2:
            sec.append(time.perf_counter() - t0)
    blocks = tiny_replicas(config.freqs_hz)
    best_matches(mags[:1], blocks[:1], progress=False)  # warm-up
    found = best_matches(mags, blocks, progress=False)
    per = found.seconds / len(mags)
    space = Space.of_config(config)
    fo = []
    for i in range(min(focalize_n, len(mags))):
        f = focalize(mags[i], space, x0=space.start(found, i), seed=i, ssp=space.start_ssp(found, i))
        fo.append({"range_km": r[i] / 1e3, "seconds": round(f.seconds, 1), "evaluations": f.evaluations,
                   "phi": round(f.phi, 5), "range_error_km": round(abs(f.range_m - r[i]) / 1e3, 3),
                   "depth_error_m": round(abs(f.depth_m - SAMPLE_DEPTH_M), 2)})
    return {
        "samples": {"case": "case3", "ranges_km": list(SAMPLE_RANGES_KM), "depth_m": SAMPLE_DEPTH_M},
        "cascade_torch_s_per_sample": round(statistics.median(sec), 4),
        "mfp_exhaustive": {"replicas": found.replicas, "s_per_sample": round(per, 4),
                           "pairs_per_s": round(found.replicas * len(mags) / found.seconds),
                           "paper_grid_s_per_sample_extrapolated": round(per * PAPER_REPLICAS / found.replicas, 1),
                           "range_errors_km": (np.abs(found.range_m - r) / 1e3).round(3).tolist(),
                           "depth_errors_m": np.abs(found.depth_m - SAMPLE_DEPTH_M).round(2).tolist()},
        "mfp_focalized": {"s_per_sample": round(statistics.mean(f["seconds"] for f in fo), 1) if fo else None,
                          "runs": fo, "settings": "differential_evolution popsize 15, maxiter 60, tol 0.01, polish; "
                                                  "paper config bounds (infer.mfp.Space.bounds), started from the exhaustive match"},
        "paper_s_per_sample": {"networks_one_i7_core": 0.125, "saga": 600.0},
    }
