"""Replica job of one environment, this project's engine against pykrak, on one core.

The job: modes at 101 frequencies, the field at 30 source depths x 191 ranges, float16 features
(Eqs. 2-4) of every sample. Both fields are made frequency first, as the engine's modal sum makes
it, and both take |p| and the features from it in one pass (features_frequency_major); the split
reports modes + field apart from |p| + features. Generation stores unit-norm |p| instead of
features (datagen.generation.replica): bench/generate.py times that job, through Ray.

pykrak (the GPL test oracle, KRAKEN translated to numba) runs KRAKEN's automatic mesh of 20 points
per wavelength, as the paper's KRAKEN did. Both run in this process, pinned to one core
with single-threaded BLAS, after a warm-up (numba compile), alternating environment by environment
over a seeded sample of the Table 2 grid.

    python bench/replicas.py            # 24 environments, writes bench/results/replicas.json
    python bench/replicas.py --quick    # 3 environments, prints only

The track arm (datagen.physics.track): the same replica (101 f x 30 depths x 191 ranges) of a
range-dependent track, a grid environment's seabed under a bathymetry from 68 m at the receiver to
73 m at 20 km, refined by the node rule; its time against its node count x one range-independent
solve of the same band, the two timed alternately, track by track.

The profile arm (configs/paper-ssp.yaml, datagen.problem.profiles): the same seabeds as the
sampled grid environments, each under its own drawn thermocline-family profile, against the same
seabed under paper.yaml's isovelocity column, the two alternated environment by environment: what a
refracting column costs the engine (its Magnus sublayers) and how many more modes it traps.

The focalized arm: one evaluation of focalized MFP's objective's replica (infer.mfp.replica: modes
at 101 frequencies, the field at one source position, its features) at each sampled environment's
parameters, what differential evolution pays about 7,500 times a sample.

Jobs alternate in blocks of BLOCK environments, so that each runs warm, as a generation worker runs
environment after environment, while drift still reaches both: alternating every environment, each
job started with the caches and predictors the other had left (pykrak's 80 ms evict them), which
doubled the engine's solve.
"""
import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ[_var] = "1"  # before numpy and numba load: one core means one thread

import argparse  # noqa: E402
import datetime  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
sys.path[:0] = [str(ROOT), str(ROOT / "tests")]  # datagen, and the oracle wrapper in tests/

import pykrak_oracle as po  # noqa: E402
from machine import cpu_model, git  # noqa: E402  (bench/machine.py)

from datagen.physics.field import modal_sum
from datagen.physics.modes import solve
from datagen.problem.features import features_frequency_major
from datagen.problem.grids import FREQS_HZ, RANGES_M, SOURCE_DEPTHS_M, load_config

RESULT = ROOT / "bench" / "results" / "replicas.json"
SEED = 2019
BLOCK = 4  # environments a job runs before the other takes over


def engine_field(env, freqs_hz, depths_m, ranges_m):
    """Modes and the field (F, Z, R), frequency first as the engine's modal sum makes it."""
    return modal_sum(solve(env, freqs_hz), depths_m, ranges_m)


def pykrak_field(env, freqs_hz, depths_m, ranges_m):
    """pykrak's modes and field per frequency, stacked frequency first (F, Z, R) in complex64, the
    engine's field type, so that the two featurize the same input."""
    penv, layers = po.environment_env(env), env.layers()
    return np.stack([po.field_of(po.modes_of(penv, layers, f, po.KRAKEN_DEFAULT_PPW), f, depths_m,
                                 env.receiver_depth_m, ranges_m) for f in freqs_hz]).astype(np.complex64)


def sample_features(p):
    """|p| and Eqs. 2-4 of every sample, (Z, R, F) float16, in one pass over a frequency-first field."""
    return features_frequency_major(p, dtype=np.float16)


#: job -> modes and field; both jobs' fields are featurized alike (sample_features)
JOBS = {"engine": engine_field, "pykrak": pykrak_field}


def timed_job(job, env):
    """(seconds for modes + field, seconds for the float16 features) of one environment."""
    t0 = time.perf_counter()
    a = JOBS[job](env, FREQS_HZ, SOURCE_DEPTHS_M, RANGES_M)
    t1 = time.perf_counter()
    q = sample_features(a)
    t2 = time.perf_counter()
    assert q.shape == (SOURCE_DEPTHS_M.size, RANGES_M.size, FREQS_HZ.size) and np.isfinite(q).all()
    return t1 - t0, t2 - t1


def track_arm(envs) -> dict:
    """Seconds of a refined 68-73 m track's replica against nodes x one range-independent solve."""
    from datagen.physics.track import Track, track_pressure
    ratios, track_s, solve_s, nodes = [], [], [], []
    for env in envs:
        tr = Track((0.0, 20000.0), (env.replace(water_depth_m=68.0), env.replace(water_depth_m=73.0))).refined()
        t0 = time.perf_counter()
        p = track_pressure(tr, FREQS_HZ, SOURCE_DEPTHS_M, RANGES_M)
        t1 = time.perf_counter()
        one = []
        for node in tr.envs[::max(1, len(tr.envs) // 8)]:  # eight of its nodes, one solve each
            s0 = time.perf_counter()
            solve(node, FREQS_HZ)
            one.append(time.perf_counter() - s0)
        assert np.isfinite(p).all()
        track_s.append(t1 - t0)
        solve_s.append(float(np.median(one)))
        nodes.append(len(tr.ranges_m))
        ratios.append((t1 - t0) / (len(tr.ranges_m) * solve_s[-1]))
    return {"tracks": len(envs), "nodes": int(np.median(nodes)), "seconds_per_track": round(float(np.median(track_s)), 3),
            "seconds_per_range_independent_solve": round(float(np.median(solve_s)), 4),
            "track_over_nodes_x_solve": round(float(np.median(ratios)), 2)}


def profile_arm(indices) -> dict:
    """Engine ms per environment and modes at 200 Hz, drawn profiles against isovelocity, same seabeds."""
    grids = {"isovelocity": load_config("paper").grid, "drawn": load_config("paper-ssp").grid}
    ms = {k: [] for k in grids}
    modes = {k: [] for k in grids}
    for i in indices:
        for name, grid in grids.items():
            env = grid.environment(int(i))
            ms[name].append(1e3 * sum(timed_job("engine", env)))
            modes[name].append(int(solve(env, [200.0]).count[0]))
    ratio = np.array(ms["drawn"]) / np.array(ms["isovelocity"])
    return {"envs": len(indices), **{f"{k}_ms_per_env_core": round(float(np.median(v)), 2) for k, v in ms.items()},
            "drawn_over_isovelocity": round(float(np.median(ratio)), 2),
            **{f"{k}_modes_at_200_hz": round(float(np.mean(v)), 1) for k, v in modes.items()}}


def focalized_arm(grid, envs) -> dict:
    """Milliseconds of one focalized-MFP replica (infer.mfp.replica) at each environment's parameters
    and a source at 5 km and half its water depth; median over environments, each the median of 5."""
    from infer.mfp import ENV_FIELDS, replica
    ms = []
    for env in envs:
        theta = [getattr(env, name) for name in ENV_FIELDS] + [5000.0, 0.5 * env.water_depth_m]
        replica(theta, grid.fixed, FREQS_HZ)
        one = []
        for _ in range(5):
            t0 = time.perf_counter()
            q = replica(theta, grid.fixed, FREQS_HZ)
            one.append(time.perf_counter() - t0)
        assert q is not None and np.isfinite(q).all()
        ms.append(1e3 * float(np.median(one)))
    return {"envs": len(envs), "ms_per_replica": round(float(np.median(ms)), 3)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--envs", type=int, default=24, help="grid environments timed (default 24)")
    ap.add_argument("--quick", action="store_true", help="3 environments, nothing written")
    ap.add_argument("--tracks", type=int, default=3, help="tracks timed in the track arm (default 3)")
    ap.add_argument("--core", type=int, default=None, help="CPU to pin to (default: the last allowed)")
    args = ap.parse_args(argv)
    n_envs = 3 if args.quick else args.envs
    if n_envs < 1:
        ap.error(f"--envs: got {n_envs}; allowed: >= 1")

    core = max(os.sched_getaffinity(0)) if args.core is None else args.core
    os.sched_setaffinity(0, {core})

    grid = load_config("paper").grid
    rng = np.random.default_rng(SEED)
    indices = rng.choice(len(grid), n_envs + 1, replace=False)
    envs = [grid.environment(int(i)) for i in indices]
    po.warm_up(envs[0])  # pykrak's numba compile, including paths a first environment may not take
    for job in JOBS:  # warm-up: caches, first-touch allocations
        timed_job(job, envs[0])

    # per environment and job: (modes + field, features) seconds; jobs alternate block by block so
    # drift hits both
    sec = {job: [] for job in JOBS}
    for b in range(1, len(envs), BLOCK):
        for job in JOBS:
            sec[job] += [timed_job(job, env) for env in envs[b:b + BLOCK]]
    track = track_arm(envs[1:1 + max(1, 1 if args.quick else args.tracks)])
    profiles = profile_arm(indices[1:])
    focalized = focalized_arm(grid, envs[1:])
    ms = {name: 1e3 * np.array(s) for name, s in sec.items()}  # (envs, 2)
    total = {name: m.sum(1) for name, m in ms.items()}
    result = {
        "benchmark": "replicas of one environment: modes + field + float16 features, 101 f x 30 depths x 191 ranges",
        "engine_ms_per_env_core": round(float(np.median(total["engine"])), 2),
        "pykrak_ms_per_env_core": round(float(np.median(total["pykrak"])), 2),
        "speedup": round(float(np.median(total["pykrak"]) / np.median(total["engine"])), 2),
        "statistic": "median over environments (mean and the split below; other processes on the machine inflate the mean)",
        "engine_ms_mean": round(float(total["engine"].mean()), 2),
        "pykrak_ms_mean": round(float(total["pykrak"].mean()), 2),
        "engine_field_ms": round(float(np.median(ms["engine"][:, 0])), 2),
        "pykrak_field_ms": round(float(np.median(ms["pykrak"][:, 0])), 2),
        "features_ms": round(float(np.median(np.r_[ms["engine"][:, 1], ms["pykrak"][:, 1]])), 2),
        "track": track,
        "profiles": profiles,
        "focalized": focalized,
        "block": BLOCK,
        "envs": n_envs,
        "freqs": FREQS_HZ.size, "source_depths": SOURCE_DEPTHS_M.size, "ranges": RANGES_M.size,
        "pykrak_points_per_wavelength": po.KRAKEN_DEFAULT_PPW,
        "cpu": cpu_model(), "core": core, "load_average_1min": round(os.getloadavg()[0], 2),
        "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "commit": git("rev-parse", "HEAD"),
        "uncommitted_changes": bool(git("status", "--porcelain")),
        "python": platform.python_version(), "numpy": np.__version__,
    }
    line = json.dumps(result)
    print(line)
    if not args.quick:
        RESULT.parent.mkdir(parents=True, exist_ok=True)
        RESULT.write_text(line + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
