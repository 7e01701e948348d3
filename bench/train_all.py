"""What `train all` costs beyond training: its models fitted in its own process (train.fit_all: every
model of one rank) against each model in a `python -m train fit` process of its own (what it did
before, and still does for a model of more than one rank), side by side.

    python bench/train_all.py [--data DIR] [--steps 3] [--repeats 2]   # writes bench/results/train_all.json

Both arms train the nine models of configs/train/tiny.yaml for --steps steps on the tiny grid's
dataset (--data, or generated into a temporary folder through a local Ray, verified), each into a
fresh runs folder; the arms alternate, --repeats times each; wall seconds of the whole arm, start of
its first Python included (the old `train all` also started a parent process beside the nine, so
the second arm is, if anything, faster than what it replaces). The weights each arm ends with are compared tensor for tensor: the fit
is the same either way, only where it runs differs.
"""
from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from machine import cpu_model, git  # noqa: E402  (bench/machine.py)

RESULT = ROOT / "bench" / "results" / "train_all.json"
CONFIG = "tiny"


def python(*args) -> None:
    r = subprocess.run([sys.executable, *map(str, args)], cwd=ROOT, capture_output=True, text=True)
    if r.returncode:
        raise SystemExit(f"python {' '.join(map(str, args[:4]))} ... failed ({r.returncode}):\n{r.stderr[-3000:]}")


def arm_here(data: Path, out: Path, steps: int) -> float:
    t0 = time.perf_counter()
    python("-m", "train", "all", "--config", CONFIG, "--data", data, "--out", out, "--max-steps", steps)
    return time.perf_counter() - t0


def arm_processes(data: Path, out: Path, steps: int) -> float:
    from datagen.dataset.dataset import Dataset
    from train.config import load_train_config
    from train.fit_all import fit_argv
    cfg = load_train_config(CONFIG)
    t0 = time.perf_counter()
    for m in Dataset(data).info["models"]:
        python(*fit_argv(cfg, m["name"], data, out, max_steps=steps)[1:])
    return time.perf_counter() - t0


def same_weights(a: Path, b: Path) -> bool:
    import torch
    for ckpt in sorted(a.glob("*/best.ckpt")):
        x, y = (torch.load(p, map_location="cpu", weights_only=False)["state_dict"] for p in (ckpt, b / ckpt.parent.name / ckpt.name))
        if x.keys() != y.keys() or not all(torch.equal(x[k], y[k]) for k in x):
            return False
    return len(list(a.glob("*/best.ckpt"))) == 9


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--data", type=Path, default=None, help="a verified tiny dataset (default: generated, then deleted)")
    ap.add_argument("--steps", type=int, default=3, help="steps per model (default 3)")
    ap.add_argument("--repeats", type=int, default=2, help="runs per arm (default 2)")
    args = ap.parse_args(argv)
    if args.steps < 1 or args.repeats < 1:
        ap.error(f"--steps {args.steps} / --repeats {args.repeats}: allowed: >= 1 each")
    with tempfile.TemporaryDirectory(prefix="bench-train-all-") as tmp:
        tmp = Path(tmp)
        data = args.data
        if data is None:
            data = tmp / "data"
            print(f"train_all: generating the {CONFIG} grid into {data} ...", flush=True)
            python("-m", "datagen", "generate", "--config", CONFIG, "--out", data)
        python("-m", "datagen", "verify", data)
        seconds = {"in_one_process": [], "a_process_per_model": []}
        for i in range(args.repeats):
            for arm, run in (("in_one_process", arm_here), ("a_process_per_model", arm_processes)):
                s = run(data, tmp / f"{arm}-{i}", args.steps)
                seconds[arm].append(round(s, 2))
                print(f"train_all: {arm} {i + 1}/{args.repeats}: {s:.1f} s", flush=True)
        same = all(same_weights(tmp / f"in_one_process-{i}", tmp / f"a_process_per_model-{i}") for i in range(args.repeats))
    median = {arm: statistics.median(s) for arm, s in seconds.items()}
    result = {"benchmark": "python -m train all of the nine tiny models: fitted in its process vs a train fit process each",
              "cpu": cpu_model(), "git": git("rev-parse", "--short", "HEAD"), "steps_per_model": args.steps,
              "seconds": seconds, "median_s": median, "weights_equal": same,
              "saved_per_model_s": round((median["a_process_per_model"] - median["in_one_process"]) / 9, 2)}
    RESULT.write_text(json.dumps(result, indent=1) + "\n")
    print(json.dumps(result, indent=1))
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
