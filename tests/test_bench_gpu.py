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
              "--max-windows", "1", "--no-compile")
    assert r.returncode == 0, r.stdout + r.stderr
    result = json.loads((tmp_path / "r.json").read_text())
    assert result["commit"] is None and result["configs"][0]["samples_per_s"] > 0
