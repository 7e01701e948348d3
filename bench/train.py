"""Training step of the full ResNet50-1D on this CPU: fp32 against bf16 autocast, one run.

The step: forward + cross-entropy + backward + optimizer step (AdamW by default) of
resnet50_1d(K=71) (ResNet50-2-2-R, Table 3) on one fixed synthetic batch of 384 unit-norm
101-frequency features, with torch.set_num_threads(2). Two copies of the same initial model, one
per arm: fp32, and bf16 autocast (torch.autocast("cpu", dtype=torch.bfloat16); weights, grads
and optimizer state stay fp32). After --warmup steps of each, the arms alternate step by step
(A B A B ...) so drift on a shared machine hits both; samples/s = batch / median step time.
Two more arms, fp32 and bf16, with other strides (--alt-strides, default conv1 stride 1) price
the stride choice of train/resnet1d.py. Goal: bf16 >= 1.5x fp32 on a CPU with avx512_bf16/amx_bf16.

The loader (the "loader" section): samples/s of ONE slot of datagen.dataset.stream (one DataLoader worker
of one rank: one process pinned to one core, torch at 1 thread as in a DataLoader worker) streaming
mixed batches of --batch for ResNet50-1 and ResNet50-2-2-R with the default buffer (65536) and
open_shards (16), on a paper-like dataset of 512 environments generated here (28 training shards of
128 environments x one range block, records of 30 depths x 20-40 ranges x 101 frequencies, as at
paper scale; ~20 s on 2 cores, deleted at the end) or reused with --data. Rate = samples of a full
epoch of the slot / its seconds, median of --repeats epochs after one warm-up epoch (page cache,
imports); then workers per H100 = ceil(150,000 / rate) (the training issue's GPU goal) and workers
for the CPU training rates of the "model" section. One more, instrumented epoch splits a batch's
time into features (datagen.problem.features.features on the batch's magnitudes), labels, reading (tar,
decode, value checks, flattening, interleave), the shuffle buffer, and the rest of the loop.

    python bench/train.py            # writes the "model" and "loader" sections of bench/results/train.json
    python bench/train.py --quick    # 2 timed steps per arm, prints only (the loader part is skipped)
    python bench/train.py --skip-model [--data DIR]   # the loader part only (~1 minute on 2 cores)
"""
import argparse
import copy
import datetime
import json
import math
import multiprocessing
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import torch
from torch import nn

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from machine import cpu_model, forward_macs, git  # noqa: E402  (bench/machine.py)

from train.precision import cpu_flags, cpu_precision
from train.resnet1d import STRIDES, resnet50_1d

RESULT = ROOT / "bench" / "results" / "train.json"
F = 101
SEED = 2019


def make_optimizer(name: str, model: nn.Module) -> torch.optim.Optimizer:
    if name == "sgd":
        return torch.optim.SGD(model.parameters(), lr=0.01, momentum=0.9)
    return torch.optim.AdamW(model.parameters(), lr=1e-3)


def train_step(model, opt, x, t, bf16: bool) -> float:
    """Seconds of one step; the loss must stay finite (a NaN would make the timing meaningless)."""
    t0 = time.perf_counter()
    opt.zero_grad(set_to_none=True)
    with torch.autocast("cpu", dtype=torch.bfloat16, enabled=bf16):
        loss = nn.functional.cross_entropy(model(x), t)
    loss.backward()
    opt.step()
    dt = time.perf_counter() - t0
    if not torch.isfinite(loss):
        raise RuntimeError(f"loss is {loss.item()} in the {'bf16' if bf16 else 'fp32'} arm")
    return dt


def parse_strides(text: str) -> tuple[int, ...] | None:
    return None if text == "none" else tuple(int(s) for s in text.split(","))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--steps", type=int, default=8, help="timed steps per arm (default 8)")
    ap.add_argument("--warmup", type=int, default=2, help="untimed steps per arm first (default 2)")
    ap.add_argument("--batch", type=int, default=384, help="batch size (default 384, the paper's)")
    ap.add_argument("--classes", type=int, default=71, help="K (default 71: ResNet50-2-2-R)")
    ap.add_argument("--threads", type=int, default=2, help="torch threads (default 2)")
    ap.add_argument("--optimizer", choices=("adamw", "sgd"), default="adamw")
    ap.add_argument("--alt-strides", default="1,1,2,2,2",
                    help="conv1,stage1..4 strides of two extra arms (fp32, bf16), or 'none' "
                         "(default 1,1,2,2,2)")
    ap.add_argument("--quick", action="store_true",
                    help="model: 1 warm-up + 2 timed steps; no loader part; nothing written")
    ap.add_argument("--skip-model", action="store_true", help="only the loader part")
    ap.add_argument("--skip-loader", action="store_true", help="only the model part")
    ap.add_argument("--data", default=None, metavar="DIR",
                    help="loader: the dataset to stream (generated there and kept if DIR holds none; "
                         "default: a temporary one, deleted at the end)")
    ap.add_argument("--repeats", type=int, default=3, help="loader: timed epochs per model (default 3)")
    args = ap.parse_args(argv)
    steps, warmup = (2, 1) if args.quick else (args.steps, args.warmup)
    if steps < 1 or warmup < 0:
        ap.error(f"--steps {steps} / --warmup {warmup}: allowed: steps >= 1, warmup >= 0")
    alt = parse_strides(args.alt_strides)

    if args.repeats < 1:
        ap.error(f"--repeats {args.repeats}: allowed: >= 1")
    if args.skip_model and args.skip_loader:
        ap.error("--skip-model and --skip-loader: nothing left to run")
    model_result = None
    if not args.skip_model:
        model_result = run_model(args, steps, warmup, alt)
        if not args.quick:
            save_section("model", model_result)
    if not args.skip_loader and not args.quick:
        saved = json.loads(RESULT.read_text()) if RESULT.exists() else {}
        save_section("loader", run_loader(args, model_result or saved.get("model")))
    return 0


def save_section(key: str, result: dict) -> None:
    """One file for the training benchmarks: replace this section, keep the others."""
    out = json.loads(RESULT.read_text()) if RESULT.exists() else {}
    out[key] = result
    RESULT.parent.mkdir(parents=True, exist_ok=True)
    RESULT.write_text(json.dumps(out, indent=1) + "\n")


def run_model(args, steps: int, warmup: int, alt) -> dict:
    """The "model" section: fp32 against bf16 training steps (see the module docstring)."""
    torch.set_num_threads(args.threads)
    torch.manual_seed(SEED)
    base = resnet50_1d(args.classes).train()
    arms = {"fp32": (base, False), "bf16": (copy.deepcopy(base), True)}
    if alt is not None:
        other = resnet50_1d(args.classes, strides=alt).train()
        arms[f"fp32 strides {args.alt_strides}"] = (other, False)
        arms[f"bf16 strides {args.alt_strides}"] = (copy.deepcopy(other), True)
    opts = {name: make_optimizer(args.optimizer, m) for name, (m, _) in arms.items()}
    x = torch.rand(args.batch, F)
    x /= x.norm(dim=1, keepdim=True)  # unit-norm magnitudes, as the features of Eq. (4)
    t = torch.randint(0, args.classes, (args.batch,))

    t_start = time.perf_counter()
    sec = {name: [] for name in arms}
    for i in range(warmup + steps):
        for name, (model, bf16) in arms.items():  # alternate arm by arm, step by step
            dt = train_step(model, opts[name], x, t, bf16)
            if i >= warmup:
                sec[name].append(dt)
    wall = time.perf_counter() - t_start

    def arm_result(name):
        model, bf16 = arms[name]
        s = sec[name]
        return {"samples_per_s": round(args.batch / statistics.median(s), 1),
                "step_ms_median": round(1e3 * statistics.median(s), 1),
                "step_ms_min": round(1e3 * min(s), 1), "step_ms_max": round(1e3 * max(s), 1),
                "strides": list(STRIDES if name in ("fp32", "bf16") else alt),
                "forward_macs_per_sample": forward_macs(model, x.shape[-1]), "autocast_bf16": bf16}

    res = {name: arm_result(name) for name in arms}
    fp32, bf16 = res["fp32"]["samples_per_s"], res["bf16"]["samples_per_s"]
    model_result = {
        "benchmark": "ResNet50-1D training step (forward + backward + optimizer), fp32 vs bf16 autocast, CPU",
        "fp32_samples_per_s": fp32, "bf16_samples_per_s": bf16,
        "bf16_speedup": round(bf16 / fp32, 2), "goal_bf16_speedup": 1.5,
        "statistic": "batch / median step time; arms alternate step by step after warm-up",
        "arms": res,
        # samples/s of the default strides over the alternative's, per precision
        "strides_speedup": None if alt is None else {
            p: round(res[p]["samples_per_s"] / res[f"{p} strides {args.alt_strides}"]["samples_per_s"], 2)
            for p in ("fp32", "bf16")},
        "batch": args.batch, "classes": args.classes, "freqs": F, "optimizer": args.optimizer,
        "parameters": sum(p.numel() for p in base.parameters()),
        "steps": steps, "warmup": warmup, "wall_s": round(wall, 1),
        "default_precision": cpu_precision(),
        "cpu": cpu_model(), "cpu_capability": torch.backends.cpu.get_cpu_capability(),
        "cpu_bf16_flags": sorted(cpu_flags() & {"avx512_bf16", "amx_bf16", "amx_tile"}),
        "threads": torch.get_num_threads(), "cores_allowed": len(os.sched_getaffinity(0)),
        "load_average_1min": round(os.getloadavg()[0], 2),
        "torch": torch.__version__, "python": platform.python_version(),
        "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "commit": git("rev-parse", "HEAD"), "uncommitted_changes": bool(git("status", "--porcelain")),
    }

    print(f"{'arm':<24} {'samples/s':>10} {'ms/step':>9} {'MMAC/sample':>12}")
    for name, r in res.items():
        print(f"{name:<24} {r['samples_per_s']:>10.1f} {r['step_ms_median']:>9.1f} "
              f"{r['forward_macs_per_sample'] / 1e6:>12.1f}")
    print(f"bf16 / fp32 = {model_result['bf16_speedup']:.2f} (goal >= 1.5); "
          f"{model_result['cpu']}, {model_result['threads']} threads, torch {torch.__version__}")
    return model_result


# ----------------------------------------------------------------------------------------------
# The loader: one slot of datagen.dataset.stream

LOADER_MODELS = ("ResNet50-1", "ResNet50-2-2-R")
GPU_GOAL = 150_000  # samples/s per H100, the goal of the training issue
#: a paper-like grid of 512 environments (4 x 4 x 4 x 2 x 2 x 2 values of the Table 2 ranges), in
#: shard groups of 128: 4 groups x 7 range blocks = 28 training shards, records of paper size
LOADER_CONFIG = f"""\
base: {ROOT / "configs" / "paper.yaml"}
n_environments: 512
grid:
  water:
    depth:       [68.0, 73.0, 4]
  sediment:
    thickness:   [2.0, 30.0, 4]
    speed:       [1550.0, 1650.0, 4]
    density:     [1.55, 1.70, 2]
    attenuation: [0.01, 0.10, 2]
  basement:
    speed:       [1650.0, 1890.0, 2]
    density:     [1.8, 1.8, 1]
    attenuation: [0.05, 0.05, 1]
generate: {{envs_per_shard: 128, seed: 0, snr_db: [5, 10, 15, 20], noise_realizations: 1}}
"""


def datagen_cli(*args) -> float:
    """Run `python -m datagen ARGS` (local Ray without token files); seconds taken. Fails loudly."""
    env = {**os.environ, "RAY_AUTH_MODE": "disabled"}
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "datagen", *args], cwd=ROOT, env=env, capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"python -m datagen {' '.join(args)} failed ({r.returncode}):\n{(r.stdout + r.stderr)[-3000:]}")
    return time.perf_counter() - t0


def loader_dataset(data: str | None, tmp: Path) -> tuple[Path, dict]:
    """The dataset to stream: --data if it holds one, else generated (into --data or tmp), verified."""
    root = Path(data) if data else tmp / "data"
    facts = {"reused": (root / "dataset.json").exists(), "generate_s": None}
    if not facts["reused"]:
        cfg = tmp / "loader.yaml"
        cfg.write_text(LOADER_CONFIG)
        print(f"loader: generating 512 environments into {root} ...", flush=True)
        facts["generate_s"] = round(datagen_cli("generate", "--config", str(cfg), "--out", str(root)), 1)
    facts["verify_s"] = round(datagen_cli("verify", str(root)), 1)
    return root, facts


class Regions:
    """Exclusive wall time of nested, named regions (wrapped functions and iterators)."""

    def __init__(self):
        self.incl, self.child, self.calls, self.stack = defaultdict(float), defaultdict(float), defaultdict(int), []

    def _enter(self, name):
        self.stack.append((name, time.perf_counter()))

    def _exit(self):
        name, t0 = self.stack.pop()
        dt = time.perf_counter() - t0
        self.incl[name] += dt
        self.calls[name] += 1
        if self.stack:
            self.child[self.stack[-1][0]] += dt

    def fn(self, name, f):
        def timed(*a, **k):
            self._enter(name)
            try:
                return f(*a, **k)
            finally:
                self._exit()
        return timed

    def iter(self, name, it):
        end = object()
        while True:
            self._enter(name)
            try:
                x = next(it, end)
            finally:
                self._exit()
            if x is end:
                return
            yield x

    def exclusive(self) -> dict:
        return {n: self.incl[n] - self.child[n] for n in self.incl}


def instrumented(regions: Regions):
    """Patch the stages of datagen.dataset.stream / datagen.dataset.records with timers; returns an undo function."""
    from datagen.dataset import records, stream
    patches = [
        (stream, "features", regions.fn("features", stream.features)),
        (stream, "label", regions.fn("labels", stream.label)),
        (stream, "record_samples", regions.fn("flatten", stream.record_samples)),
        (stream, "unit_records", lambda ds, u, f=stream.unit_records: regions.iter("tar", f(ds, u))),
        (records, "decode", regions.fn("decode", records.decode)),
        (records, "_check_values", regions.fn("validate", records._check_values)),
        (stream.ShuffleBuffer, "fill", regions.fn("buffer", stream.ShuffleBuffer.fill)),
        (stream.ShuffleBuffer, "take", regions.fn("buffer", stream.ShuffleBuffer.take)),
        (stream.Stream, "_records",
         lambda self, ds, spec, rng, f=stream.Stream._records: regions.iter("interleave", f(self, ds, spec, rng))),
    ]
    saved = [(obj, name, getattr(obj, name)) for obj, name, _ in patches]
    for obj, name, new in patches:
        setattr(obj, name, new)
    return lambda: [setattr(obj, name, old) for obj, name, old in saved]


#: what each region's exclusive time holds
REGION_NOTES = {
    "features": "datagen.problem.features.features on the batch's float16 magnitudes (Eqs. 2-4, f16->f32 cast)",
    "labels": "datagen.problem.labels.label of the batch",
    "tar": "tar headers and member bytes (tarfile, file reads, seeks over other parts' records)",
    "decode": ".npy and JSON parsing of a record (datagen.dataset.records.decode, without the value checks)",
    "validate": "the strict reader's value checks: finite, magnitudes in [0, 1], norms >= 0",
    "flatten": "record -> samples of the model's interval (datagen.dataset.dataset.interval_samples)",
    "interleave": "choosing the next record among the open units",
    "buffer": "shuffle buffer: random picks, gather of the batch, refills",
    "other": "the rest of Stream.__iter__ (meta casts, Batch tuples)",
}


def epoch_seconds(root: str, plan, batch: int) -> tuple[float, float, int]:
    """(seconds, seconds to the first batch, samples) of one full epoch of slot 0."""
    from datagen.dataset.stream import Stream
    t0 = time.perf_counter()
    n, first = 0, None
    for b in Stream(root, plan, 0):  # default buffer 65536, open_shards 16
        if first is None:
            first = time.perf_counter() - t0
        n += len(b.label)
    if n != plan.quota[0] * batch:
        raise RuntimeError(f"slot yielded {n} samples, its quota is {plan.quota[0]} x {batch}")
    return time.perf_counter() - t0, first, n


def loader_worker(root: str, models, batch: int, repeats: int, core: int) -> dict:
    """In its own process, pinned to one core: warm-up epoch, `repeats` timed epochs and one
    instrumented epoch of one slot (world_size 1, 1 worker: the slot is all of a model's data) per model."""
    os.sched_setaffinity(0, {core})
    torch.set_num_threads(1)  # as torch.utils.data does in every DataLoader worker
    from datagen.dataset.dataset import Dataset, interval_samples
    from datagen.dataset.stream import EpochPlan, Stream
    from datagen.problem.features import features
    ds = Dataset(root)
    out = {}
    for model in models:
        plan = lambda epoch: EpochPlan.of(ds, model, batch, world_size=1, workers=1, seed=0, epoch=epoch)  # noqa: E731
        p0 = plan(0)
        warm_s, _, _ = epoch_seconds(root, p0, batch)
        runs = [epoch_seconds(root, plan(1 + i), batch) for i in range(repeats)]
        secs = [s for s, _, _ in runs]
        samples = runs[0][2]
        # the cost split: one more epoch with every stage timed
        regions = Regions()
        undo = instrumented(regions)
        try:
            t0 = time.perf_counter()
            n_batches = sum(1 for _ in Stream(root, p0, 0))
            inst_s = time.perf_counter() - t0
        finally:
            undo()
        excl = regions.exclusive()
        excl["other"] = inst_s - sum(excl.values())
        # features alone, on a batch of stored magnitudes (a cross-check of the "features" region)
        mag, _, _ = interval_samples(next(ds.read_shard(ds.shards(model)[0])), ds.model(model))
        mag = np.resize(mag, (batch, mag.shape[1]))  # float16, as the buffer holds them
        features(mag)
        t0, k = time.perf_counter(), 500
        for _ in range(k):
            features(mag)
        feat_alone_us = 1e6 * (time.perf_counter() - t0) / k
        med = statistics.median(secs)
        u = p0.assignment[0]
        out[model] = {
            "samples_per_epoch": samples, "batches_per_epoch": p0.quota[0],
            "samples_per_s": round(samples / med), "epoch_s_median": round(med, 3),
            "epoch_s": [round(s, 3) for s in secs], "first_batch_s": [round(f, 3) for _, f, _ in runs],
            "warmup_epoch_s": round(warm_s, 3), "us_per_batch": round(1e6 * med / p0.quota[0], 1),
            "units": len(u), "shards": len({x.path for x in u}), "parts_per_shard": u[0].parts,
            "records": sum(x.records for x in u),
            "split": {
                "instrumented_epoch_s": round(inst_s, 3),
                "instrumentation_overhead": round(inst_s / med - 1, 3),
                "us_per_batch": {n: round(1e6 * v / n_batches, 1) for n, v in excl.items()},
                "share": {n: round(v / inst_s, 3) for n, v in excl.items()},
                "features_alone_us_per_batch": round(feat_alone_us, 1),
            },
        }
    return out


def run_loader(args, model_section: dict | None) -> dict:
    """The "loader" section: one slot's samples/s per model and the workers that makes."""
    tmp = Path(tempfile.mkdtemp(prefix="bench-train-loader-"))
    try:
        root, data_facts = loader_dataset(args.data, tmp)
        from datagen.dataset.dataset import Dataset
        ds = Dataset(root)
        rows = ds.shard_rows()
        core = sorted(os.sched_getaffinity(0))[-1]
        print(f"loader: streaming {', '.join(LOADER_MODELS)} from {root}, one process on core {core} ...", flush=True)
        load_before = os.getloadavg()[0]
        t0 = time.perf_counter()
        with ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn")) as pool:
            per_model = pool.submit(loader_worker, str(root), LOADER_MODELS, args.batch, args.repeats, core).result()
        wall = time.perf_counter() - t0
    finally:
        shutil.rmtree(tmp, ignore_errors=True)  # a --data dataset is kept, it is not under tmp

    cpu_rates = {} if model_section is None else {
        p: model_section.get(f"{p}_samples_per_s") for p in ("fp32", "bf16") if model_section.get(f"{p}_samples_per_s")}
    for r in per_model.values():
        rate = r["samples_per_s"]
        r["workers"] = {"h100_goal": math.ceil(GPU_GOAL / rate),
                        **{f"cpu_training_{p}": math.ceil(v / rate) for p, v in cpu_rates.items()}}
        r["cores_busy"] = {"h100_goal": round(GPU_GOAL / rate, 3),
                           **{f"cpu_training_{p}": round(v / rate, 5) for p, v in cpu_rates.items()}}
    rec = ds.info
    result = {
        "benchmark": "datagen.dataset.stream, one slot (one DataLoader worker of one rank): samples/s of a full epoch "
                     "of mixed batches, one process pinned to one core",
        "statistic": f"samples of the slot's epoch / median epoch seconds of {args.repeats} epochs, after one "
                     "warm-up epoch (page cache, imports); world_size 1, workers 1 (the slot holds all of a "
                     "model's shards, split in parts by datagen.dataset.stream.split_units)",
        "models": per_model,
        "gpu_goal_samples_per_s": GPU_GOAL,
        "cpu_training_samples_per_s": cpu_rates or None,
        "workers_rule": "ceil(training samples/s / one slot's samples/s); cores_busy: the same without ceil",
        "regions": REGION_NOTES,
        "batch": args.batch, "buffer": 65536, "open_shards": 16, "repeats": args.repeats,
        "torch_threads_in_worker": 1, "core": core,
        "dataset": {"environments": rec["n_environments"], "envs_per_shard": rec["settings"]["envs_per_shard"],
                    "train_shards": len(rows), "train_bytes": sum(r["bytes"] for r in rows),
                    "samples": sum(r["samples"] for r in rows),
                    "record": f"{len(rec['source_depths_m'])} depths x "
                              f"{min(b - a for a, b in rec['blocks'])}-{max(b - a for a, b in rec['blocks'])} ranges x "
                              f"{len(rec['freqs_hz'])} freqs (one range block)",
                    "source": "--data " + str(root) if args.data else "generated, deleted at the end", **data_facts},
        "wall_s": round(wall, 1), "cores_allowed": len(os.sched_getaffinity(0)),
        "load_average_1min": {"before": round(load_before, 2), "after": round(os.getloadavg()[0], 2)},
        "cpu": cpu_model(),
        "torch": torch.__version__, "python": platform.python_version(),
        "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "commit": git("rev-parse", "HEAD"), "uncommitted_changes": bool(git("status", "--porcelain")),
    }
    print_loader(result)
    return result


def print_loader(res: dict) -> None:
    models = res["models"]
    names = list(models)
    rows = [("samples/s (one slot)", lambda r: f"{r['samples_per_s']:,}"),
            ("epoch s (median)", lambda r: f"{r['epoch_s_median']:.2f}"),
            ("samples / epoch", lambda r: f"{r['samples_per_epoch']:,}"),
            ("us / batch", lambda r: f"{r['us_per_batch']:.0f}"),
            ("first batch s", lambda r: f"{statistics.median(r['first_batch_s']):.2f}"),
            (f"workers / H100 ({res['gpu_goal_samples_per_s']:,}/s)", lambda r: str(r["workers"]["h100_goal"]))]
    for p, v in (res["cpu_training_samples_per_s"] or {}).items():
        rows.append((f"workers, CPU {p} ({v:g}/s)", lambda r, p=p: str(r["workers"][f"cpu_training_{p}"])))
    w = 34
    print(f"\n{'loader, one slot':<{w}}" + "".join(f"{n:>16}" for n in names))
    for label_, f in rows:
        print(f"{label_:<{w}}" + "".join(f"{f(models[n]):>16}" for n in names))
    print(f"\n{'cost split, us / batch (share)':<{w}}" + "".join(f"{n:>16}" for n in names))
    for region in REGION_NOTES:
        print(f"{region:<{w}}" + "".join(
            f"{models[n]['split']['us_per_batch'][region]:>8.0f} ({100 * models[n]['split']['share'][region]:>3.0f}%)"
            for n in names))
    print(f"{'features alone (500 calls)':<{w}}" + "".join(
        f"{models[n]['split']['features_alone_us_per_batch']:>16.0f}" for n in names))
    print(f"{'instrumentation overhead':<{w}}" + "".join(
        f"{100 * models[n]['split']['instrumentation_overhead']:>15.0f}%" for n in names))
    d = res["dataset"]
    print(f"dataset: {d['environments']} environments, {d['train_shards']} training shards "
          f"({d['train_bytes'] / 1e6:.0f} MB), records {d['record']}; batch {res['batch']}, buffer {res['buffer']}, "
          f"open_shards {res['open_shards']}; one process on core {res['core']}, {res['wall_s']:.0f} s")


if __name__ == "__main__":
    raise SystemExit(main())
