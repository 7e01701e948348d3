"""The package works installed (not editable, away from the checkout): it ships its configs (grid
and training), and `plan` prints its figures without running the engine."""
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def test_installed_package_has_its_configs_and_plans_without_the_checkout(tmp_path):
    wheels, target, elsewhere = tmp_path / "wheels", tmp_path / "site", tmp_path / "elsewhere"
    elsewhere.mkdir()
    r = subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "-w", str(wheels), str(ROOT)],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-3000:]
    (wheel,) = wheels.glob("oceanloc-*.whl")
    r = subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--target", str(target), str(wheel)],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-3000:]
    env = {**os.environ, "PYTHONPATH": str(target)}
    code = ("import datagen, datagen.problem.grids as g; c = g.load_config('tiny'); "
            "print(datagen.__file__); print(c.path); print(len(c.grid))")
    r = subprocess.run([sys.executable, "-c", code], cwd=elsewhere, env=env, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr[-3000:]
    module, config, n = r.stdout.split()
    assert module.startswith(str(target)) and config.startswith(str(target)) and n == "16"
    r = subprocess.run([sys.executable, "-m", "datagen", "plan", "--config", "paper"], cwd=elsewhere, env=env,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and "139,392" in r.stdout and "bench/replicas.py" in r.stdout, r.stderr[-3000:]
    r = subprocess.run([sys.executable, "-m", "train", "summary", "--config", "paper"], cwd=elsewhere, env=env,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and str(target) in r.stdout and "15,962,436" in r.stdout, r.stderr[-3000:]
    r = subprocess.run([sys.executable, "-c", "import oceanloc.sweep as s; print(s.load_sweep('mini-scaling').path)"],
                       cwd=elsewhere, env=env, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and r.stdout.startswith(str(target)), r.stderr[-3000:]
