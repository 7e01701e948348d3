"""`python -m oceanloc run` (what `make run` runs): generate and verify the tiny grid on its own
local Ray, train the nine models, calibrate and evaluate them, print them and the paper plan; a
rerun resumes every stage."""
import json
import subprocess
import sys
import time
from pathlib import Path

from conftest import ray_env

from datagen.common.progress import Throttle
from datagen.dataset.verify import verify
from oceanloc.console import is_noise

ROOT = Path(__file__).resolve().parent.parent


def test_main_job_chains_generation_and_training_and_resumes(tmp_path):
    (tmp_path / "home").mkdir()
    env = ray_env(tmp_path / "home", RAY_AUTH_MODE="disabled")
    out = tmp_path / "tiny"
    cmd = [sys.executable, "-m", "oceanloc", "run", "--out", str(out), "--max-steps", "3", "--focalize", "0"]
    t0 = time.monotonic()
    r = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, env=env, timeout=900)
    wall = time.monotonic() - t0
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-3000:]
    assert "generate: done, 38 shards (0 reused)" in r.stderr
    assert f"verify: every shard of {out / 'data'} matches its manifest" in r.stderr
    models = json.loads((out / "runs" / "models.json").read_text())["models"]
    assert len(models) == 9 and all(m["steps"] == 3 for m in models.values())
    assert "139,392" in r.stdout and "798,716,160" in r.stdout and "core-hours" in r.stdout
    assert all(m["calibration"]["set"] == f"{out / 'calibration'} (in-prior)" for m in models.values())
    suite = json.loads((out / "mismatch" / "suite.json").read_text())
    assert len(suite["factors"]) == 11 and suite["seed"] != json.loads((out / "calibration" / "suite.json").read_text())["seed"]
    assert "| all | 64 |" in (out / "report" / "mismatch.md").read_text()
    report = json.loads((out / "report" / "metrics.json").read_text())
    assert set(report["cases"]) == {"case1", "case2", "case3", "case4"} and (out / "report" / "fig7_step1.png").is_file()
    assert "exhaustive" in report["baseline"] and (out / "trial" / "fig12_trial.png").is_file()
    trial = json.loads((out / "trial" / "metrics.json").read_text())
    assert trial["pulses"] == 80 and trial["detected"] >= 78 and "mfp_exhaustive" in trial
    assert verify(out / "data") == []
    # the screen holds the project's lines; the log beside the outputs holds everything
    log = out / "oceanloc.log"
    assert not [line for line in (r.stdout + r.stderr).splitlines() if is_noise(line)]
    # progress lines (count, rate, ETA) come at most one per Throttle period per loop, so their number
    # grows with the machine's slowness: bounded by the run's time; every other line is counted
    screen = (r.stdout + r.stderr).splitlines()
    progress = [line for line in screen if "ETA" in line]
    assert f"is in {log}" in r.stderr and len(screen) - len(progress) <= 90, len(screen) - len(progress)
    assert len(progress) <= wall / Throttle().seconds + 60, (len(progress), wall)
    text = log.read_text()
    assert "fit ResNet50-1: step 3/3" in text and "GPU available: False" in text and "139,392" in text
    again = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, env=env, timeout=900)
    assert again.returncode == 0 and "generate: done, 38 shards (38 reused)" in again.stderr
    assert again.stderr.count("finished, skipped") == 9
    assert "report: up to date" in again.stderr and "trial: up to date" in again.stderr
