"""Training on GPUs: the real `train fit` path end to end, then the training step alone.

Prepared for a CUDA machine: without CUDA it says so and exits 1, and so does a run that measured
nothing. Needs no git.

**The fit path** (first, half the budget): the mini grid generated through a local Ray into a
temporary dataset (or --data), verified, then `python -m train fit` of ResNet50-1 with the paper's
network and batch (configs/train/paper.yaml: 6 loader workers a rank, precision auto) for
--fit-steps steps, on one GPU (with the features computed in the loader workers, then on the GPU:
`loader.features: device`) and, where there are more, on all of them (DDP). Throughput is what
training itself logs (Lightning's ThroughputMonitor in the run's CSV: samples and seconds), over the
second half of the steps, so start-up, compile and the loader's warm-up are left out: samples/s per
GPU and in all. This is the number that sizes the paper-scale schedule.

**The step alone**: forward +
cross-entropy + backward + fused AdamW step of resnet50_1d(K=71) under
torch.autocast("cuda", dtype=torch.bfloat16), on one fixed synthetic batch of unit-norm
101-frequency features already on the GPU (no loader in the way), at batch 384 (the paper's) and
4096. Each configuration (batch x eager/compiled) warms up (for torch.compile this includes the
compile, reported as warmup_s), then runs timed windows of --window steps between
torch.cuda.synchronize() calls until its share of the budget is used; samples/s = batch x steps /
window seconds, median over windows. One GPU ("per GPU": cuda:0, whatever else is present).
The whole run is capped at --budget-s (default 480 s, 8 minutes): each configuration gets an
equal share of what is left, and a watchdog ends the process at the budget even inside a
compile (in a test SIGALRM did not interrupt one); the JSON is rewritten after every
configuration, so a cut-off run keeps what it measured. Goal on an H100: >= 150,000
samples/s.

    python bench/train_gpu.py                       # writes bench/results/train_gpu.json
    python bench/train_gpu.py --batches 4096 --no-eager --out /tmp/x.json
    python bench/train_gpu.py --device cpu --tiny   # a smoke test of this script on a CPU
"""
import argparse
import datetime
import json
import os
import platform
import statistics
import sys
import threading
import time
from pathlib import Path

import torch
from torch import nn

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from machine import git  # noqa: E402  (bench/machine.py)

from train.resnet1d import STRIDES, resnet1d, resnet50_1d

F = 101
SEED = 2019
GOAL = 150_000  # samples/s on one H100


def sync(device: torch.device) -> None:
    if device.type == "cuda":
        torch.cuda.synchronize(device)


def run_config(batch, compiled, args, device, deadline) -> dict:
    """Warm-up, then timed windows until `deadline` (perf_counter seconds) or --max-windows."""
    torch.manual_seed(SEED)
    if args.tiny:  # smoke test of this script only: a model small enough for a CPU
        model = resnet1d(args.classes, layers=(1, 1, 1, 1), width=8)
    else:
        model = resnet50_1d(args.classes, strides=args.strides)
    model = model.to(device).train()
    opt = torch.optim.AdamW(model.parameters(), lr=1e-3, fused=device.type == "cuda")
    x = torch.rand(batch, F, device=device)
    x /= x.norm(dim=1, keepdim=True)
    t = torch.randint(0, args.classes, (batch,), device=device)
    if compiled:
        torch._dynamo.reset()  # a fresh compile per batch size, none reused from the last config
        fwd = torch.compile(model, mode=args.compile_mode, dynamic=False)
    else:
        fwd = model

    def step():
        opt.zero_grad(set_to_none=True)
        with torch.autocast(device.type, dtype=torch.bfloat16):
            loss = nn.functional.cross_entropy(fwd(x), t)
        loss.backward()
        opt.step()
        return loss

    if device.type == "cuda":
        torch.cuda.reset_peak_memory_stats(device)
    t0 = time.perf_counter()
    for _ in range(args.warmup):
        loss = step()
    sync(device)
    warmup_s = time.perf_counter() - t0
    if not torch.isfinite(loss):
        raise RuntimeError(f"loss is {loss.item()} after warm-up")

    rates = []
    while len(rates) < args.max_windows and (not rates or time.perf_counter() < deadline):
        t0 = time.perf_counter()
        for _ in range(args.window):
            loss = step()
        sync(device)  # every queued kernel of the window has finished
        rates.append(batch * args.window / (time.perf_counter() - t0))
    if not torch.isfinite(loss):
        raise RuntimeError(f"loss is {loss.item()} after the timed steps")
    med = statistics.median(rates)
    return {
        "batch": batch, "compiled": compiled, "samples_per_s": round(med),
        "samples_per_s_best_window": round(max(rates)), "step_ms": round(1e3 * batch / med, 3),
        "windows": len(rates), "steps_per_window": args.window, "warmup_steps": args.warmup,
        "warmup_s": round(warmup_s, 1),
        "peak_memory_gib": (round(torch.cuda.max_memory_allocated(device) / 2**30, 2)
                            if device.type == "cuda" else None),
        "meets_goal": med >= GOAL,
    }


def fit_config(path: Path, steps: int, tiny: bool, features: str = "loader") -> Path:
    """A training config: the paper's (or, for a smoke test, the tiny one) capped at `steps`, validated
    only at its last step and checkpointed only there; features: where Eqs. 2-4 are computed."""
    import yaml
    base = ROOT / "configs" / "train" / ("tiny.yaml" if tiny else "paper.yaml")
    path.write_text(yaml.safe_dump({"base": str(base), "schedule": {"max_steps": steps},
                                    "validation": {"every_n_steps": steps}, "checkpoint": {"every_n_steps": steps},
                                    "loader": {"features": features}}))
    return path


def throughput(run_dir: Path) -> dict:
    """Samples/s of one device over the second half of a run, from its CSV log (ThroughputMonitor's
    cumulative train/samples and train/time of rank 0)."""
    import csv
    rows = [(int(r["step"]), float(r["train/samples"]), float(r["train/time"]))
            for r in csv.DictReader(open(run_dir / "logs" / "metrics.csv")) if r.get("train/samples")]
    if len(rows) < 2:
        raise RuntimeError(f"{run_dir}: fewer than two throughput rows logged")
    half = rows[len(rows) // 2] if len(rows) > 2 else rows[0]
    last = rows[-1]
    return {"per_device_samples_per_s": round((last[1] - half[1]) / (last[2] - half[2])),
            "measured_steps": [half[0], last[0]]}


def fit_path(args, device, runs: list[tuple[int, str]], deadline: float, tmp: Path) -> list[dict]:
    """The `train fit` path for each (device count, where the features are computed) of `runs`,
    within `deadline` (perf_counter s)."""
    import subprocess
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    data = args.data
    if data is None:
        data = tmp / "data"
        grid = "tiny" if args.tiny else "mini"
        t0 = time.perf_counter()
        for cmd in (["generate", "--config", grid, "--out", str(data)], ["verify", str(data)]):
            subprocess.run([sys.executable, "-m", "datagen", *cmd], cwd=ROOT, env=env, check=True,
                           timeout=max(10, deadline - time.perf_counter()))
        print(f"fit path: {grid} dataset generated and verified in {time.perf_counter() - t0:.0f} s", flush=True)
    out = []
    for i, (n, features) in enumerate(runs):
        share = (deadline - time.perf_counter()) / (len(runs) - i)
        cfg = fit_config(tmp / f"fit-{features}.yaml", args.fit_steps, args.tiny, features)
        run = tmp / f"runs-{n}-{features}"
        cmd = [sys.executable, "-m", "train", "fit", "--config", str(cfg), "--model", "ResNet50-1", "--data", str(data),
               "--out", str(run), "--trainer.accelerator", "gpu" if device.type == "cuda" else "cpu",
               "--trainer.devices", str(n)]
        entry = {"devices": n, "features": features, "steps": args.fit_steps}
        t0 = time.perf_counter()
        try:
            r = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, timeout=max(10, share))
            if r.returncode:
                raise RuntimeError(f"train fit exit {r.returncode}: {r.stderr[-1500:]}")
            entry.update(throughput(run / "ResNet50-1"))
            entry["samples_per_s"] = entry["per_device_samples_per_s"] * n
        except (RuntimeError, subprocess.TimeoutExpired) as e:
            entry["error"] = f"{type(e).__name__}: {e}"[:2000]
        entry["wall_s"] = round(time.perf_counter() - t0, 1)
        print(f"fit path on {n} device(s), features in the {features}: " + (f"{entry['samples_per_s']:,} samples/s "
              f"({entry['per_device_samples_per_s']:,} per device)" if "samples_per_s" in entry else entry["error"][:300]),
              flush=True)
        out.append(entry)
    return out


def machine(device: torch.device) -> dict:
    info = {"torch": torch.__version__, "python": platform.python_version(), "device": str(device)}
    if device.type == "cuda":
        p = torch.cuda.get_device_properties(device)
        info.update(gpu=p.name, gpu_memory_gib=round(p.total_memory / 2**30, 1),
                    compute_capability=f"{p.major}.{p.minor}", gpus_present=torch.cuda.device_count(),
                    cuda=torch.version.cuda, cudnn=torch.backends.cudnn.version(),
                    bf16_supported=torch.cuda.is_bf16_supported(including_emulation=False))
    return info


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=ROOT / "bench" / "results" / "train_gpu.json")
    ap.add_argument("--batches", default="384,4096", help="comma-separated (default 384,4096)")
    ap.add_argument("--classes", type=int, default=71, help="K (default 71: ResNet50-2-2-R)")
    ap.add_argument("--strides", default=",".join(map(str, STRIDES)),
                    help=f"conv1,stage1..4 strides (default {','.join(map(str, STRIDES))})")
    ap.add_argument("--budget-s", type=float, default=480, help="whole run, seconds (default 480)")
    ap.add_argument("--warmup", type=int, default=15, help="untimed steps per config (default 15)")
    ap.add_argument("--window", type=int, default=20, help="steps per timed window (default 20)")
    ap.add_argument("--max-windows", type=int, default=30, help="per config (default 30)")
    ap.add_argument("--compile-mode", default="default", help="torch.compile mode (default 'default')")
    ap.add_argument("--no-eager", action="store_true", help="compiled configurations only")
    ap.add_argument("--no-compile", action="store_true", help="eager configurations only")
    ap.add_argument("--device", default="cuda",
                    help="'cpu' runs the same loop as a smoke test of this script (with --tiny)")
    ap.add_argument("--tiny", action="store_true", help="a tiny model and grid instead (smoke test only)")
    ap.add_argument("--fit-steps", type=int, default=600, help="steps of the fit path per device count (default 600)")
    ap.add_argument("--data", type=Path, default=None, help="fit path: a verified dataset (default: generate the mini grid)")
    ap.add_argument("--no-fit", action="store_true", help="skip the fit path")
    args = ap.parse_args(argv)
    batches = [int(b) for b in args.batches.split(",")]
    args.strides = tuple(int(s) for s in args.strides.split(","))
    if min(batches) < 1 or args.warmup < 1 or args.window < 1 or args.max_windows < 1 or args.fit_steps < 2:
        ap.error("--batches, --warmup, --window, --max-windows: allowed: >= 1; --fit-steps >= 2")

    device = torch.device(args.device)
    if device.type == "cuda" and not torch.cuda.is_available():
        print("bench/train_gpu.py: no CUDA device here; nothing measured", file=sys.stderr)
        return 1  # a GPU benchmark that measured nothing has not passed
    torch.backends.cudnn.benchmark = True  # fixed shapes: let cuDNN pick its fastest kernels

    modes = [m for m, off in ((False, args.no_eager), (True, args.no_compile)) if not off]
    configs = [(b, c) for c in modes for b in batches]  # eager first: cheap, and kept if compile fails
    t_start = time.perf_counter()
    end = t_start + args.budget_s  # the fit path takes the first half, the step benchmark what is left

    result = {
        "benchmark": "ResNet50-1D training step (forward + backward + fused AdamW), bf16 autocast, one GPU",
        "goal_samples_per_s": GOAL, "classes": args.classes, "freqs": F,
        "strides": list(args.strides), "tiny_model": args.tiny, "compile_mode": args.compile_mode,
        "budget_s": args.budget_s, "configs": [], **machine(device),
        "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "commit": git("rev-parse", "HEAD"), "uncommitted_changes": bool(git("status", "--porcelain")),
    }
    if not args.no_fit:
        import tempfile
        gpus = torch.cuda.device_count() if device.type == "cuda" else 1
        with tempfile.TemporaryDirectory(prefix="train-gpu-") as tmp:
            result["fit_path"] = fit_path(args, device, list(dict.fromkeys([(1, "loader"), (1, "device"), (gpus, "loader")])), t_start + args.budget_s / 2, Path(tmp))
    lock = threading.Lock()
    running = {}

    def write(entry):
        with lock:
            result["configs"].append(entry)
            result["wall_s"] = round(time.perf_counter() - t_start, 1)
            args.out.parent.mkdir(parents=True, exist_ok=True)
            args.out.write_text(json.dumps(result, indent=1) + "\n")  # after each: a cut-off run keeps it

    def cut_off():
        write({**running, "error": f"cut off: the run's budget of {args.budget_s:.0f} s ran out"})
        print(f"budget of {args.budget_s:.0f} s ran out during {running}; wrote {args.out}", flush=True)
        os._exit(0 if any("samples_per_s" in c for c in result["configs"] + result.get("fit_path", [])) else 1)

    watchdog = threading.Timer(max(1.0, end - time.perf_counter()), cut_off)
    watchdog.daemon = True
    watchdog.start()
    print(f"{'batch':>6} {'compiled':>8} {'samples/s':>11} {'ms/step':>9} {'warm-up s':>9}")
    for i, (batch, compiled) in enumerate(configs):
        now = time.perf_counter()
        deadline = now + (end - now - 5) / (len(configs) - i)  # an equal share of what is left
        running = {"batch": batch, "compiled": compiled}
        try:
            r = run_config(batch, compiled, args, device, deadline)
            print(f"{batch:>6} {str(compiled):>8} {r['samples_per_s']:>11,} {r['step_ms']:>9.2f} "
                  f"{r['warmup_s']:>9.1f}", flush=True)
        except (RuntimeError, torch.cuda.OutOfMemoryError) as e:  # compile failures are RuntimeErrors
            r = {**running, "error": f"{type(e).__name__}: {e}"[:2000]}
            print(f"{batch:>6} {str(compiled):>8} {r['error'][:200]}", flush=True)
        write(r)
        if device.type == "cuda":
            torch.cuda.empty_cache()
    watchdog.cancel()
    result["wall_s"] = round(time.perf_counter() - t_start, 1)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=1) + "\n")
    measured = [c["samples_per_s"] for c in result["configs"] + result.get("fit_path", []) if "samples_per_s" in c]
    best = max((c["samples_per_s"] for c in result["configs"] if "samples_per_s" in c), default=None)
    print(f"best {best:,} samples/s (goal {GOAL:,}); {result.get('gpu', device)}; wrote {args.out}"
          if best else f"nothing measured; wrote {args.out}")
    return 0 if measured else 1


if __name__ == "__main__":
    raise SystemExit(main())
