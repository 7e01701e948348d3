"""bench/train_gpu.py refuses to pass where it measured nothing, and needs no git."""
import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def bench(tmp_path, *args):
    env = {**os.environ, "CUDA_VISIBLE_DEVICES": "", "PATH": str(tmp_path / "no-git-here")}  # no git on the PATH
    return subprocess.run([sys.executable, "bench/train_gpu.py", "--out", str(tmp_path / "r.json"), *args], cwd=ROOT,
                          env=env, capture_output=True, text=True, timeout=300)


def test_without_a_gpu_it_fails_and_says_so(tmp_path):
    r = bench(tmp_path)
    assert r.returncode == 1 and "no CUDA device here; nothing measured" in r.stderr


def test_its_loop_runs_on_cpu_without_git(tmp_path):
    r = bench(tmp_path, "--device", "cpu", "--tiny", "--batches", "8", "--warmup", "1", "--window", "1",
              "--max-windows", "1", "--no-compile", "--no-fit")
    assert r.returncode == 0, r.stdout + r.stderr
    result = json.loads((tmp_path / "r.json").read_text())
    assert result["commit"] is None and result["configs"][0]["samples_per_s"] > 0


def test_the_fit_path_runs_train_fit_on_real_shards(tmp_path):
    """The part that sizes the GPU budget: a dataset generated through Ray, then `train fit` itself,
    throughput from what training logged (a CPU smoke run of the tiny grid and network)."""
    from conftest import ray_env
    (tmp_path / "home").mkdir()
    r = subprocess.run([sys.executable, "bench/train_gpu.py", "--out", str(tmp_path / "r.json"), "--device", "cpu",
                        "--tiny", "--fit-steps", "30", "--batches", "8", "--warmup", "1", "--window", "1",
                        "--max-windows", "1", "--no-compile"], cwd=ROOT, capture_output=True, text=True, timeout=300,
                       env=ray_env(tmp_path / "home", RAY_AUTH_MODE="disabled"))
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    fits = json.loads((tmp_path / "r.json").read_text())["fit_path"]
    assert [(f["devices"], f["features"]) for f in fits] == [(1, "loader"), (1, "device")]  # the features on the device too
    assert all(f["samples_per_s"] > 0 and f["measured_steps"][1] == 29 for f in fits)
