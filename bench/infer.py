"""Inference speed of the two-step cascade (infer.cascade.Localizer) on ONE core: torch, onnxruntime, bf16, int8.

The cascade at full size: the nine models of configs/paper.yaml (Table 3), each the Table 1
ResNet50-1D (train/resnet1d.py: layers 3, 4, 6, 3, width 64, strides 2, 1, 2, 2, 2). Speed does not
depend on trained weights, so the bundle is synthetic: every model a randomly initialised
train.classifier.Classifier, saved as a checkpoint that train.bundle.load_network reads (checked:
the loaded weights equal the saved ones), models.json entries as train.fit.bundle_entry writes
them, ONNX files from infer.export.export (which checks onnxruntime against torch) and their int8
versions from infer.export.quantize, calibrated on features of random spectra. One change
to the random weights, on by default (--no-balance turns it off): the fc bias of ResNet50-1 is
shifted so random spectra spread over the four step-1 intervals as ranges uniform on 1-20 km do
(4:5:5:5); a random network sends every sample to one interval, which would leave three of the
four step-2 pairs idle and the batches unrealistically large.

Input: random magnitude spectra, |complex Gaussian| at the bundle's 101 frequencies (100..200 Hz).
The process is pinned to one core (os.sched_setaffinity) with torch.set_num_threads(1); the
Localizer's onnxruntime sessions run intra_op_num_threads=1.

    (a) latency: seconds of Localizer.localize on one sample (shape (101,)), a different sample each
        call, median of --calls calls after --warmup calls; the arms alternate call by call.
    (b) throughput: samples/s = batch / median seconds of localize on one fixed batch of random
        spectra (--batches, default 256 and 1024), --repeats calls per arm, after one warm-up call
        per arm at the first size only; the arms alternate call by call.
    (c) bf16: the torch arm under torch.autocast("cpu", dtype=torch.bfloat16) (weights stay fp32).
        Speed only: with random weights nothing here says how accurate bf16 is. Measured only on a CPU
        with native bf16 (train.precision: avx512_bf16 or amx_bf16), the precision the project would
        choose there; elsewhere oneDNN emulates it in fp32, which times the emulation (and took most of
        this bench's 20 minutes on an AVX2 EPYC), so the JSON says why the arm is absent.
    (d) int8: Localizer(backend="onnx-int8"), static int8 QDQ models on onnxruntime. Speed only here
        too; its accuracy against fp32, measured on the trained mini bundle (out/mini: infer export
        --quantize int8, infer evaluate --backend onnx-int8 beside the torch report), is copied into
        the JSON as int8_accuracy_mini where those files exist.
    Per model: milliseconds of the features (Eqs. 2-4), ResNet50-1 and one step-2 range and depth
    model (ResNet50-2-2-R, -D) on a batch of 1 and of the first --batches size, per arm.

Goals: <= 10 ms per sample (the paper: 125 ms on one i7 core) and >= 1,000 samples/s per core.

Baselines (bench/baselines.py), in the same run: the cascade (torch arm) and the matched-field
baselines (infer.mfp) on the same case-3 samples, one sample's latency (exhaustive MFP with the
replica features precomputed; the paper grid by a stated formula; focalized) and a batch's throughput
in separate tables.

    python bench/infer.py                  # ~8-10 minutes on 2 cores; writes bench/results/infer.json
    python bench/infer.py --quick          # few calls, batch 256 only, prints only
    python bench/infer.py --bundle DIR     # build the synthetic bundle in DIR (kept) or reuse it
"""
import argparse
import copy
import datetime
import json
import os
import platform
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import torch
from torch import nn

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from baselines import baselines, print_baselines  # noqa: E402  (bench/baselines.py)
from machine import cpu_model, forward_macs, git  # noqa: E402  (bench/machine.py)

from datagen.problem.features import N_F, features
from datagen.problem.grids import load_config
from train.precision import cpu_flags, cpu_has_native_bf16
from train.resnet1d import STRIDES, TABLE1_LAYERS

RESULT = ROOT / "bench" / "results" / "infer.json"
SEED = 2019
ARCHITECTURE = {"layers": list(TABLE1_LAYERS), "width": 64, "strides": list(STRIDES)}
PAPER_MS = 125.0  # per sample, one i7 core (the paper)
GOAL_MS, GOAL_RATE = 10.0, 1000.0
STEP2 = ("ResNet50-2-2-R", "ResNet50-2-2-D")  # the per-model breakdown's step-2 pair
BF16_NOTE = ("speed only: the weights are random, so this benchmark says nothing about the accuracy of bf16 "
             "autocast; measure that on a trained bundle (infer evaluate) before using it")
INT8_NOTE = ("speed only: the weights are random and the int8 activation ranges are calibrated on features of random "
             "spectra, so the onnx_int8 arm says nothing of int8 accuracy; that is int8_accuracy_mini, measured on the "
             "trained mini bundle")
CALIBRATION_SAMPLES = 512  # random spectra whose features calibrate the synthetic bundle's int8 models
MINI = ROOT / "out" / "mini"
MINI_INT8 = {"fp32_metrics": MINI / "report" / "metrics.json", "int8_metrics": MINI / "report-int8" / "metrics.json",
             "int8_check": MINI / "runs" / "onnx-int8" / "check.json"}
MINI_INT8_MAKE = ["python -m infer export --models out/mini/runs --format onnx --quantize int8 --data out/mini/data",
                  "python -m infer evaluate --models out/mini/runs --data out/mini/data --out out/mini/report-int8 "
                  "--backend onnx-int8"]


# ----------------------------------------------------------------------------------------------
# The synthetic bundle


def spectra(rng, n: int, f: int) -> np.ndarray:
    """(n, f) random magnitude spectra: |complex Gaussian| (Rayleigh), float32."""
    return np.abs(rng.standard_normal((n, f)) + 1j * rng.standard_normal((n, f))).astype(np.float32)


def balance_bias(z: np.ndarray, target: np.ndarray, iters: int = 1000) -> np.ndarray:
    """A bias b such that argmax(z + b) over the rows of z hits each class with about `target`'s shares."""
    b = -z.mean(0)
    s = float(z.std(0).mean())
    for i in range(iters):
        frac = np.bincount((z + b).argmax(1), minlength=z.shape[1]) / len(z)
        b = b + 0.5 * s * (target - frac) * (1 - i / iters)
    return b


def build_bundle(out: Path, models, balance: bool, freqs_hz: np.ndarray) -> dict:
    """The nine models of configs/paper.yaml, random weights, as a bundle in `out` with its ONNX files
    (fp32 and int8)."""
    import lightning

    from infer.export import export, quantize
    from train.bundle import load_network, read_bundle, write_entry
    from train.classifier import Classifier
    t0 = time.perf_counter()
    facts = {"balanced_step1": balance}
    for i, spec in enumerate(models):
        torch.manual_seed(SEED + i)
        model = Classifier(spec.to_dict(), ARCHITECTURE, lr=1e-3, weight_decay=0, total_steps=1, warmup_fraction=0.01,
                           min_lr_fraction=0.01).eval()
        if spec.task == "interval" and balance:
            edges = np.asarray(spec.edges_m)
            target = np.diff(edges) / (edges[-1] - edges[0])  # ranges uniform over the step-1 span
            x = features(spectra(np.random.default_rng(SEED), 512, len(freqs_hz)), N_F)
            with torch.no_grad():
                z = model(torch.from_numpy(x)).numpy()
                b = balance_bias(z, target)
                model.net.fc.bias += torch.from_numpy(b.astype(np.float32))
                frac = np.bincount(model(torch.from_numpy(x)).numpy().argmax(1), minlength=len(target)) / len(x)
            facts["step1_target_shares"] = [round(float(v), 4) for v in target]
            facts["step1_shares_on_balancing_batch"] = [round(float(v), 4) for v in frac]
        path = out / spec.name / "best.ckpt"
        path.parent.mkdir(parents=True, exist_ok=True)
        torch.save({"state_dict": model.state_dict(), "hyper_parameters": dict(model.hparams),
                    "pytorch-lightning_version": lightning.__version__}, path)
        write_entry(out, {
            **spec.to_dict(), "features": {"n_f": N_F, "freqs_hz": freqs_hz.tolist()},
            "architecture": ARCHITECTURE, "parameters": sum(p.numel() for p in model.net.parameters()),
            "checkpoint": f"{spec.name}/best.ckpt", "synthetic": "random weights (bench/infer.py)"})
        loaded = load_network(out, spec.name)  # what the cascade loads
        if loaded.state_dict().keys() != model.net.state_dict().keys() or not all(
                torch.equal(a, loaded.state_dict()[k]) for k, a in model.net.state_dict().items()):
            raise RuntimeError(f"{path}: train.bundle.load_network does not give back the saved weights")
    facts["checkpoints_s"] = round(time.perf_counter() - t0, 1)
    t0 = time.perf_counter()
    export(out)
    facts["export_s"] = round(time.perf_counter() - t0, 1)
    t0 = time.perf_counter()
    x = features(spectra(np.random.default_rng(SEED + 2), CALIBRATION_SAMPLES, len(freqs_hz)), N_F)
    quantize(out, {spec.name: (x, None) for spec in models},
             f"features of {CALIBRATION_SAMPLES} random spectra (bench/infer.py; random weights)")
    facts["quantize_s"] = round(time.perf_counter() - t0, 1)
    check = json.loads((out / "onnx-int8" / "check.json").read_text())["models"]
    facts["int8_same_argmax_as_fp32_on_calibration"] = {n: c["same_argmax"] for n, c in check.items()}
    facts["models"] = {n: {"n_classes": e["n_classes"], "parameters": e["parameters"]}
                       for n, e in read_bundle(out).items()}
    return facts


# ----------------------------------------------------------------------------------------------
# The arms


class Autocast(nn.Module):
    """A network run under bf16 autocast, its logits back in fp32 (Localizer.logits calls .numpy())."""

    def __init__(self, net: nn.Module):
        super().__init__()
        self.net = net

    def forward(self, x):
        with torch.autocast("cpu", dtype=torch.bfloat16):
            return self.net(x).float()


def bf16_localizer(loc):
    """The torch Localizer with every network under bf16 autocast (the same weights, shared)."""
    out = copy.copy(loc)
    out._nets = {name: Autocast(net) for name, net in loc._nets.items()}
    return out


def autocast_around_localize(loc, x) -> str:
    """What `with torch.autocast(...): loc.localize(x)` does: 'works', or the error it raises."""
    try:
        with torch.autocast("cpu", dtype=torch.bfloat16):
            loc.localize(x)
        return "works"
    except Exception as e:  # noqa: BLE001 (recorded, the bench goes on with the Autocast wrapper)
        return f"{type(e).__name__}: {e}"


def seconds(f, *a) -> float:
    t0 = time.perf_counter()
    f(*a)
    return time.perf_counter() - t0


def stats_ms(s: list[float]) -> dict:
    q = np.percentile(s, [10, 90])
    return {"median_ms": round(1e3 * statistics.median(s), 2), "min_ms": round(1e3 * min(s), 2),
            "p10_ms": round(1e3 * q[0], 2), "p90_ms": round(1e3 * q[1], 2), "calls": len(s)}


def latency(arms: dict, pool: np.ndarray, calls: int, warmup: int) -> dict:
    """(a): one sample per call, a different one each call, arms alternating call by call."""
    sec = {name: [] for name in arms}
    for i in range(warmup + calls):
        x = pool[i % len(pool)]
        for name, loc in arms.items():
            dt = seconds(loc.localize, x)
            if i >= warmup:
                sec[name].append(dt)
    return {name: stats_ms(s) for name, s in sec.items()}


def throughput(arms: dict, x: np.ndarray, repeats: int, warmup: bool) -> dict:
    """(b), (c): one fixed batch; one warm-up call per arm if `warmup`, then `repeats` calls per arm, alternating."""
    sec = {name: [] for name in arms}
    routes = {}
    for i in range(int(warmup) + repeats):
        for name, loc in arms.items():
            t0 = time.perf_counter()
            est = loc.localize(x)
            dt = time.perf_counter() - t0
            if i >= int(warmup):
                sec[name].append(dt)
            routes[name] = est
    out = {name: {"samples_per_s": round(len(x) / statistics.median(s), 1),
                  "ms_per_sample": round(1e3 * statistics.median(s) / len(x), 3),
                  "call_s_median": round(statistics.median(s), 3), "call_s": [round(v, 3) for v in s]}
           for name, s in sec.items()}
    ref = routes["torch"]
    out["_routing"] = np.bincount(ref.interval.ravel(), minlength=4).tolist()
    if "onnx" in routes:  # sanity: the two fp32 backends give the same estimates
        out["_torch_onnx_same"] = same_estimates(routes["onnx"], ref)
    if "onnx_int8" in routes:  # random weights and spectra: a sanity check of int8, not its accuracy
        out["_torch_onnx_int8_same"] = same_estimates(routes["onnx_int8"], ref)
    return out


def same_estimates(a, b) -> dict:
    """Fractions of samples on which two Estimates give the same interval, range and depth."""
    return {"interval": round(float((a.interval == b.interval).mean()), 4),
            "range": round(float(np.isclose(a.range_km, b.range_km).mean()), 4),
            "depth": round(float(np.isclose(a.depth_m, b.depth_m).mean()), 4)}


def per_model(arms: dict, x: np.ndarray, repeats: int) -> dict:
    """Milliseconds of the features and of ResNet50-1 / one step-2 pair on the batch x, per arm (median)."""
    loc0 = next(iter(arms.values()))
    q = features(x, loc0.n_f)
    parts = {"features": None, loc0.step1.name: loc0.step1.name, **{m: m for m in STEP2}}
    sec = {arm: {p: [] for p in parts} for arm in arms}
    for i in range(1 + repeats):
        for arm, loc in arms.items():
            for p, model in parts.items():
                dt = seconds(features, x, loc.n_f) if model is None else seconds(loc.logits, model, q)
                if i:
                    sec[arm][p].append(dt)
    return {arm: {p: round(1e3 * statistics.median(s), 2) for p, s in d.items()} for arm, d in sec.items()}


def int8_accuracy_mini() -> dict:
    """int8 against fp32 on the trained mini bundle, [fp32, int8] per metric: the two evaluation
    reports (torch and onnx-int8 backends) per case, and the export's validation check per model;
    the files it needs and how to make them where one is missing."""
    paths = {k: str(p.relative_to(ROOT)) for k, p in MINI_INT8.items()}
    missing = [paths[k] for k, p in MINI_INT8.items() if not p.is_file()]
    if missing:
        return {"paths": paths, "missing": missing, "make": MINI_INT8_MAKE}
    fp32, int8, check = (json.loads(p.read_text()) for p in MINI_INT8.values())
    pair = lambda f: [round(f(fp32), 4), round(f(int8), 4)]  # noqa: E731
    cases = {c: {"step1_accuracy_percent": pair(lambda m: m["cases"][c]["step1_accuracy_percent"]),
                 "ResNet50-2-2-R_mae_km": pair(lambda m: m["cases"][c]["range_mae_km"]),
                 "ResNet50-2-2-D_mae_m": pair(lambda m: m["cases"][c]["depth_mae_m"]),
                 "cascade_range_mae_km": pair(lambda m: m["cascade"][c]["range_mae_km"]),
                 "cascade_depth_mae_m": pair(lambda m: m["cascade"][c]["depth_mae_m"])} for c in fp32["cases"]}
    return {"paths": paths, "backends": [fp32["backend"], int8["backend"]], "cases": cases,
            "validation": {n: {k: c[k] for k in ("same_argmax", "accuracy_fp32", "accuracy_int8")}
                           for n, c in check["models"].items()},
            "validation_note": check["check"]}


# ----------------------------------------------------------------------------------------------


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--calls", type=int, default=50, help="(a) timed one-sample calls per arm (default 50)")
    ap.add_argument("--warmup", type=int, default=5, help="(a) untimed one-sample calls per arm first (default 5)")
    ap.add_argument("--batches", default="256,1024", help="(b) batch sizes, comma-separated (default 256,1024)")
    ap.add_argument("--repeats", type=int, default=3, help="(b) timed calls per arm and batch (default 3)")
    ap.add_argument("--model-repeats", type=int, default=3,
                    help="per-model breakdown: timed calls per model and arm (default 3)")
    ap.add_argument("--core", type=int, default=None, help="the core to pin to (default: the last allowed one)")
    ap.add_argument("--bundle", default=None, metavar="DIR",
                    help="the synthetic bundle: built in DIR and kept, or reused if DIR has models.json, onnx/ and "
                         "onnx-int8/ (default: a temporary one, deleted at the end)")
    ap.add_argument("--no-balance", action="store_true",
                    help="keep ResNet50-1's random fc bias (most random spectra then go to one interval)")
    ap.add_argument("--focalize", type=int, default=2, metavar="N",
                    help="baselines: focalized MFP on N of the case-3 samples (default 2; about a minute each)")
    ap.add_argument("--quick", action="store_true", help="10 calls, batch 256, 1 repeat; nothing written")
    args = ap.parse_args(argv)
    if args.quick:
        args.calls, args.warmup, args.batches, args.repeats, args.model_repeats = 10, 2, "256", 1, 1
    batches = [int(b) for b in args.batches.split(",")]
    if args.calls < 1 or args.warmup < 0 or args.repeats < 1 or args.model_repeats < 1 or min(batches) < 1:
        ap.error("allowed: --calls >= 1, --warmup >= 0, --repeats >= 1, --model-repeats >= 1, batches >= 1")
    allowed = sorted(os.sched_getaffinity(0))
    core = allowed[-1] if args.core is None else args.core
    if core not in allowed:
        ap.error(f"--core {core}: allowed cores are {allowed}")

    t_start = time.perf_counter()
    load_before = os.getloadavg()
    cfg = load_config("paper")
    freqs_hz = np.asarray(cfg.freqs_hz)  # 100..200 Hz, 101
    tmp = None
    if args.bundle:
        bundle = Path(args.bundle)
    else:
        tmp = Path(tempfile.mkdtemp(prefix="bench-infer-"))
        bundle = tmp / "bundle"
    try:
        reused = (bundle / "models.json").is_file() and all((bundle / d).is_dir() for d in ("onnx", "onnx-int8"))
        if reused:
            bundle_facts = {"reused": str(bundle)}
        else:
            print(f"building the synthetic bundle (9 x ResNet50-1D, random weights) in {bundle} ...", flush=True)
            bundle_facts = build_bundle(bundle, cfg.models, not args.no_balance, freqs_hz)
        bundle_facts["source"] = f"--bundle {bundle}" if args.bundle else "temporary, deleted at the end"
        result = measure(args, bundle, batches, core, bundle_facts)
    finally:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)
    result["wall_s"] = round(time.perf_counter() - t_start, 1)
    result["load_average"] = {"before_1_5_15min": [round(v, 2) for v in load_before],
                              "after_1_5_15min": [round(v, 2) for v in os.getloadavg()]}
    print_result(result)
    if not args.quick:
        RESULT.parent.mkdir(parents=True, exist_ok=True)
        RESULT.write_text(json.dumps(result, indent=1) + "\n")
        print(f"wrote {RESULT.relative_to(ROOT)}")
    return 0


def measure(args, bundle: Path, batches: list[int], core: int, bundle_facts: dict) -> dict:
    import onnxruntime as ort

    from infer.cascade import Localizer
    os.sched_setaffinity(0, {core})
    torch.set_num_threads(1)
    t0 = time.perf_counter()
    loc_torch = Localizer(bundle, backend="torch")
    loc_onnx = Localizer(bundle, backend="onnx")
    loc_int8 = Localizer(bundle, backend="onnx-int8")
    load_s = round(time.perf_counter() - t0, 1)
    f = len(loc_torch.freqs_hz)
    rng = np.random.default_rng(SEED + 1)
    wrap = autocast_around_localize(loc_torch, spectra(rng, 4, f))
    bf16 = cpu_has_native_bf16()
    arms = {"torch": loc_torch, "onnx": loc_onnx, **({"torch_bf16": bf16_localizer(loc_torch)} if bf16 else {}),
            "onnx_int8": loc_int8}
    macs = {n: forward_macs(net, f) for n, net in loc_torch._nets.items()}
    cascade_macs = macs[loc_torch.step1.name] + statistics.mean(
        macs[r.name] + macs[d.name] for r, d in loc_torch.routes)

    print(f"(a) latency, one sample, {args.calls} calls per arm on core {core} ...", flush=True)
    lat = latency(arms, spectra(rng, max(64, args.calls), f), args.calls, args.warmup)
    thr = {}
    for j, b in enumerate(batches):  # the first size warms up every arm's batched path
        print(f"(b) throughput, batch {b}, {args.repeats} calls per arm ...", flush=True)
        thr[str(b)] = throughput(arms, spectra(rng, b, f), args.repeats, warmup=j == 0)
    print("per-model breakdown ...", flush=True)
    models = {"1": per_model(arms, spectra(rng, 1, f), max(10, args.model_repeats)),
              str(batches[0]): per_model(arms, spectra(rng, batches[0], f), args.model_repeats)}

    print(f"baselines (bench/baselines.py): the cascade and MFP on case-3 replicas, {args.focalize} focalized ...",
          flush=True)
    base = baselines(loc_torch, 0 if args.quick else args.focalize)

    best_rate = max((r[a]["samples_per_s"], a, b) for b, r in thr.items() for a in arms)
    best_lat = min((lat[a]["median_ms"], a) for a in arms)
    return {
        "benchmark": "Localizer.localize (infer/localizer.py): the full-size two-step cascade (9 x ResNet50-1D, "
                     f"Table 1/3), one core, torch fp32 vs onnxruntime fp32{' vs torch bf16 autocast' * bf16} vs "
                     "onnxruntime int8",
        "latency_ms": lat,
        "throughput": thr,
        "per_model_ms": models,
        "best": {"latency_ms": best_lat[0], "latency_arm": best_lat[1],
                 "samples_per_s": best_rate[0], "samples_per_s_arm": best_rate[1],
                 "samples_per_s_batch": int(best_rate[2])},
        "goals": {"latency_ms": GOAL_MS, "samples_per_s_per_core": GOAL_RATE, "paper_ms_per_sample": PAPER_MS},
        "statistic": "(a) median seconds of localize on one (101,) sample, a different random sample per call, "
                     f"after {args.warmup} warm-up calls per arm, arms alternating call by call; (b) batch / median "
                     f"seconds of {args.repeats} calls on one fixed batch, arms alternating, after one warm-up call per "
                     "arm at the first batch size only (it warms the batched path); per_model_ms: median ms of the "
                     "features and of Localizer.logits of one model on the full batch (not its routed part), "
                     "after one warm-up call",
        "arms": {name: text for name, text in {"torch": "Localizer(backend='torch'), fp32, torch.no_grad",
                 "onnx": "Localizer(backend='onnx'): onnxruntime CPUExecutionProvider, intra_op_num_threads=1",
                 "torch_bf16": "the torch arm with every network under torch.autocast('cpu', dtype=torch.bfloat16), "
                               "logits cast back to fp32; weights stay fp32",
                 "onnx_int8": "Localizer(backend='onnx-int8'): infer.export.quantize's static int8 QDQ models "
                              "(int8 weights per channel, uint8 activations; first Conv and Gemm fp32) on "
                              "onnxruntime CPUExecutionProvider, intra_op_num_threads=1"}.items() if name in arms},
        "bf16_note": BF16_NOTE if bf16 else ("not measured: this CPU has neither avx512_bf16 nor amx_bf16, so "
                                             "autocast would time oneDNN's fp32 emulation of bf16"),
        "int8_note": INT8_NOTE,
        "int8_accuracy_mini": int8_accuracy_mini(),
        "baselines": base,
        "autocast_around_localize": wrap,
        "routing_note": "_routing: samples per step-1 interval of each batch (torch arm); each interval's samples "
                        "go to its step-2 range and depth model as one batch; _torch_onnx_same, _torch_onnx_int8_same: "
                        "fractions of the batch on which that arm's interval, range and depth equal the torch arm's",
        "forward_macs_per_sample": macs,
        "cascade_macs_per_sample": int(cascade_macs),
        "input": "random magnitude spectra |complex Gaussian| at the bundle's frequencies",
        "freqs": f, "architecture": ARCHITECTURE,
        "bundle": {**bundle_facts, "load_s": load_s,
                   "weights": "random (speed does not depend on them)"},
        "core": core, "torch_threads": torch.get_num_threads(), "ort_intra_op_threads": 1,
        "cores_on_machine": os.cpu_count(),
        "cpu": cpu_model(), "cpu_capability": torch.backends.cpu.get_cpu_capability(),
        "cpu_bf16_flags": sorted(cpu_flags() & {"avx512_bf16", "amx_bf16", "amx_tile"}),
        "torch": torch.__version__, "onnxruntime": ort.__version__, "python": platform.python_version(),
        "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "commit": git("rev-parse", "HEAD"), "uncommitted_changes": bool(git("status", "--porcelain")),
        "command": "python bench/infer.py " + " ".join(sys.argv[1:]),
    }


def print_result(res: dict) -> None:
    arms = list(res["latency_ms"])
    w = 30
    print(f"\n{'one core':<{w}}" + "".join(f"{a:>14}" for a in arms))
    print(f"{'latency ms (1 sample, median)':<{w}}" + "".join(f"{res['latency_ms'][a]['median_ms']:>14.1f}" for a in arms))
    print(f"{'latency ms (p10-p90)':<{w}}" + "".join(
        f"{res['latency_ms'][a]['p10_ms']:>7.1f}-{res['latency_ms'][a]['p90_ms']:<6.1f}" for a in arms))
    for b, r in res["throughput"].items():
        print(f"{f'samples/s, batch {b}':<{w}}" + "".join(f"{r[a]['samples_per_s']:>14.1f}" for a in arms))
    for b, d in res["per_model_ms"].items():
        for p in d[arms[0]]:
            print(f"{f'  ms, batch {b}: {p}':<{w}}" + "".join(f"{d[a][p]:>14.2f}" for a in arms))
    for b, r in res["throughput"].items():
        extra = "".join(f", {k[1:]} {r[k]}" for k in ("_torch_onnx_same", "_torch_onnx_int8_same") if k in r)
        print(f"batch {b}: samples per step-1 interval {r['_routing']}{extra}")
    g, best = res["goals"], res["best"]
    print(f"goals: <= {g['latency_ms']:g} ms per sample (best {best['latency_ms']:.1f} ms, {best['latency_arm']}; "
          f"paper {g['paper_ms_per_sample']:g} ms), >= {g['samples_per_s_per_core']:,.0f} samples/s per core "
          f"(best {best['samples_per_s']:.0f}, {best['samples_per_s_arm']}, batch {best['samples_per_s_batch']})")
    print(f"cascade {res['cascade_macs_per_sample'] / 1e6:.0f} MMAC/sample; autocast around localize: "
          f"{res['autocast_around_localize']}; bf16: {res['bf16_note']}; int8: {res['int8_note']}")
    mini = res["int8_accuracy_mini"]
    for c, d in mini.get("cases", {}).items():
        print(f"int8 accuracy, mini bundle, {c} [fp32, int8]: " + ", ".join(f"{k} {v}" for k, v in d.items()))
    if "missing" in mini:
        print(f"int8 accuracy, mini bundle: missing {mini['missing']} (make: {'; '.join(mini['make'])})")
    print_baselines(res["baselines"])
    la = res["load_average"]
    print(f"{res['cpu']}, core {res['core']}, torch {res['torch']}, onnxruntime {res['onnxruntime']}; "
          f"load average {la['before_1_5_15min'][0]} -> {la['after_1_5_15min'][0]}; {res['wall_s']:.0f} s")


if __name__ == "__main__":
    raise SystemExit(main())
