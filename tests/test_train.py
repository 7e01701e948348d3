"""Training end to end with the real parts: Lightning DDP on 2 CPU processes (gloo) in a subprocess,
real shards, kill and resume, the bundle, and every refusal before work."""
import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import ray_env

ROOT = Path(__file__).resolve().parent.parent


def train(*args, timeout=600, **kw):
    return subprocess.run([sys.executable, "-m", "train", *map(str, args)], cwd=ROOT, capture_output=True, text=True,
                          timeout=timeout, **kw)


def config(tmp_path, name="cfg.yaml", **sections) -> Path:
    """A training config: configs/train/tiny.yaml with these sections overridden."""
    import yaml
    path = tmp_path / name
    path.write_text(yaml.safe_dump({"base": str(ROOT / "configs" / "train" / "tiny.yaml"), **sections}))
    return path


@pytest.fixture(scope="module")
def one_group(tmp_path_factory, ray_local):
    """The tiny grid in one shard group: 7 shards, so a 2-block model has 2, fewer than 2 ranks x 2 workers."""
    import dataclasses

    from datagen.dataset.verify import verify
    from datagen.generation.generate import generate
    from datagen.problem.grids import load_config
    tiny = load_config(ROOT / "configs" / "tiny.yaml")
    root = tmp_path_factory.mktemp("onegroup") / "data"
    generate(dataclasses.replace(tiny, generate={**tiny.generate, "envs_per_shard": 16}), root)
    assert verify(root) == []
    return root


def test_ddp_two_ranks_equal_steps_disjoint_samples_best_checkpoint(one_group, tmp_path):
    cfg = config(tmp_path, loader={"workers": 2}, validation={"every_n_steps": 4},
                 checkpoint={"every_n_steps": 4})
    out, audit = tmp_path / "runs", tmp_path / "audit"
    r = train("fit", "--config", cfg, "--model", "ResNet50-2-1-R", "--data", one_group, "--out", out,
              "--max-steps", 16, "--trainer.devices", 2, "--trainer.accelerator", "cpu", "--audit", audit)
    assert r.returncode == 0, r.stderr[-4000:]
    assert "Starting with 2 processes" in r.stderr + r.stdout
    a, b = (np.load(audit / f"rank{k}-from0.npz") for k in (0, 1))
    assert a["step"].tolist() == b["step"].tolist() == list(range(1, 17))  # both ranks, every step
    assert a["ids"].shape == b["ids"].shape == (16, 192)
    ids = np.concatenate([a["ids"].ravel(), b["ids"].ravel()])
    assert len(np.unique(ids)) == len(ids)  # no sample on both ranks, nor twice on one
    # the global batch mixes the model's two blocks ([1, 4) and [4, 6] km) in proportion
    ranges = ids // 1000 % 100_000
    near = (ranges < 4000).reshape(2, 16, 192).transpose(1, 0, 2).reshape(16, -1).mean(1)
    assert np.all(np.abs(near - 30 / 51) < 0.12), near

    # best.ckpt is the validation of minimum val_loss
    import csv
    rows = [r for r in csv.DictReader(open(out / "ResNet50-2-1-R" / "logs" / "metrics.csv")) if r["val_loss"]]
    val = {int(r["step"]) + 1: float(r["val_loss"]) for r in rows}  # logged at the step's index
    assert sorted(val) == [4, 8, 12, 16]
    entry = json.loads((out / "models.json").read_text())["models"]["ResNet50-2-1-R"]
    assert entry["best"]["step"] == min(val, key=val.get) and abs(entry["best"]["val_loss"] - min(val.values())) < 1e-6
    assert entry["steps"] == 16 and entry["n_classes"] == 51 and entry["features"]["n_f"] == 20
    assert (out / "ResNet50-2-1-R" / "loss.png").stat().st_size > 10_000


def test_killed_run_resumes_with_the_rest_of_its_epoch(tiny_dataset, tmp_path):
    """SIGKILL after the first checkpoint; the same command resumes at its step, with its optimizer
    and schedule, and trains on exactly the batches an uninterrupted run trained on after it."""
    data = tiny_dataset[0]
    subprocess.run([sys.executable, "-m", "datagen", "verify", str(data)], cwd=ROOT, check=True, capture_output=True)
    cfg = config(tmp_path, checkpoint={"every_n_steps": 8}, validation={"every_n_steps": 12})
    model, steps = "ResNet50-2-2-R", 36  # one epoch of this model is 88 steps: the kill lands mid-epoch
    whole = train("fit", "--config", cfg, "--model", model, "--data", data, "--out", tmp_path / "whole",
                  "--max-steps", steps, "--audit", tmp_path / "audit-whole")
    assert whole.returncode == 0, whole.stderr[-3000:]

    out, audit = tmp_path / "killed", tmp_path / "audit-killed"
    cmd = [sys.executable, "-m", "train", "fit", "--config", str(cfg), "--model", model, "--data", str(data),
           "--out", str(out), "--max-steps", str(steps), "--audit", str(audit)]
    victim = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    last = out / model / "last.ckpt"
    deadline = time.monotonic() + 300
    while not last.exists():
        assert victim.poll() is None and time.monotonic() < deadline, "finished before any checkpoint"
        time.sleep(0.05)
    victim.send_signal(signal.SIGKILL)
    victim.wait()
    again = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert again.returncode == 0, again.stderr[-3000:]
    (resumed,) = audit.glob("rank0-from*.npz")
    start = int(resumed.stem.split("from")[1])
    assert 0 < start < steps
    got, ref = np.load(resumed), np.load(tmp_path / "audit-whole" / "rank0-from0.npz")
    assert got["step"].tolist() == list(range(start + 1, steps + 1))
    np.testing.assert_array_equal(got["ids"], ref["ids"][start:])

    import torch
    ckpt = torch.load(out / model / "last.ckpt", map_location="cpu", weights_only=False)
    assert ckpt["global_step"] == steps and ckpt["lr_schedulers"][0]["last_epoch"] == steps
    assert ckpt["optimizer_states"][0]["state"][0]["step"].item() == steps

    # the bundle loads and predicts: its accuracy on the validation set is the logged one
    from datagen.dataset.dataset import Dataset, validation_arrays
    from train.bundle import load_network, read_bundle, spec_of
    net = load_network(out, model)
    x, y, _ = map(torch.from_numpy, validation_arrays(Dataset(data), spec_of(read_bundle(out)[model])))
    with torch.no_grad():
        p = torch.softmax(net(x), dim=1)
    assert p.shape == (len(y), 71) and torch.allclose(p.sum(1), torch.ones(len(y)), atol=1e-5)
    best = read_bundle(out)[model]["best"]
    import csv
    logged = {int(r["step"]) + 1: float(r["val_acc"]) for r in csv.DictReader(open(out / model / "logs" / "metrics.csv"))
              if r["val_acc"]}
    assert abs((p.argmax(1) == y).float().mean().item() - logged[best["step"]]) < 0.03  # bf16 validation vs fp32


def test_all_trains_what_is_missing_and_skips_what_is_finished(tiny_dataset, tmp_path):
    data = tiny_dataset[0]
    subprocess.run([sys.executable, "-m", "datagen", "verify", str(data)], cwd=ROOT, check=True, capture_output=True)
    cfg = config(tmp_path, validation={"every_n_steps": 5})
    args = ["all", "--config", cfg, "--data", data, "--out", tmp_path / "runs", "--max-steps", 5,
            "--models", "ResNet50-2-4-R", "ResNet50-2-4-D"]
    r = train(*args)
    assert r.returncode == 0, r.stderr[-3000:]
    assert set(json.loads((tmp_path / "runs" / "models.json").read_text())["models"]) == {"ResNet50-2-4-R",
                                                                                            "ResNet50-2-4-D"}
    r = train(*args)
    assert r.returncode == 0 and r.stderr.count("finished, skipped") == 2 and "model 1/" not in r.stderr


def test_summary_lists_the_nine_models_and_the_papers_schedule():
    r = train("summary", "--config", "paper")
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert len([line for line in lines if line.startswith("ResNet50-")]) == 9
    row = next(line for line in lines if line.startswith("ResNet50-1 "))
    assert "15,962,436" in row and "798,716,160" in row and "3,119,985" in row
    assert "1.394e+10" in lines[-1]


@pytest.mark.parametrize("case", ["model", "missing", "unverified", "no-validation", "blocks", "batch", "devices",
                                  "other-run", "config"])
def test_bad_input_stops_before_any_work(case, tiny_dataset, tmp_path):
    import shutil

    import pyarrow as pa
    import pyarrow.parquet as pq

    from datagen.dataset.manifest import (
        SHARD_SCHEMA,
        SHARDS,
        VERIFIED,
        mark_verified,
        read_shards,
    )
    data = tmp_path / "data"
    shutil.copytree(tiny_dataset[0], data)
    mark_verified(data)
    out = tmp_path / "runs"
    args = {"--config": "tiny", "--model": "ResNet50-2-2-R", "--data": data, "--out": out}
    extra, field = [], None
    if case == "model":
        args["--model"], field = "ResNet50-9", "--model"
    elif case == "missing":
        args["--data"], field = tmp_path / "nowhere", "--data"
    elif case == "unverified":
        (data / VERIFIED).unlink()
        field = "--data"
    elif case in ("no-validation", "blocks"):
        drop = (lambda r: r["path"] == "eval/validation.tar") if case == "no-validation" else (lambda r: r["block"] == 3)
        rows = [r for r in read_shards(data).to_pylist() if not drop(r)]
        pq.write_table(pa.Table.from_pylist(rows, schema=SHARD_SCHEMA), data / SHARDS)
        mark_verified(data)  # a manifest that verifies, but lacks what the model needs
        field = "--data"
    elif case == "batch":
        args["--config"], field = config(tmp_path, schedule={"batch_size": 385}), "schedule.batch_size"
        extra = ["--trainer.devices", "2", "--trainer.accelerator", "cpu"]
    elif case == "devices":
        extra, field = ["--trainer.devices", "64", "--trainer.accelerator", "cpu"], "--trainer.devices"
    elif case == "other-run":
        (out / "ResNet50-2-2-R").mkdir(parents=True)
        (out / "ResNet50-2-2-R" / "run.json").write_text(json.dumps({"model": "ResNet50-2-2-R", "config_hash": "x"}))
        field = "--out"
    elif case == "config":
        args["--config"], field = config(tmp_path, optimizer={"lr": -1}), "optimizer.lr"
    before = sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*"))
    r = train("fit", *[str(x) for kv in args.items() for x in kv], *extra, timeout=120)
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1 and lines[0].startswith(f"error: {field}:"), r.stderr[-2000:]
    assert sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*")) == before  # nothing written


def test_ray_train_fits_on_two_workers_of_a_local_ray(tiny_dataset, tmp_path):
    """`train ray-fit`: Ray Train's TorchTrainer runs the same fit as 2 DDP workers (CPU, token auth
    on as in every run of the package), each rank on its own samples, and writes the bundle."""
    data = tiny_dataset[0]
    subprocess.run([sys.executable, "-m", "datagen", "verify", str(data)], cwd=ROOT, check=True, capture_output=True)
    (tmp_path / "home").mkdir()
    out, audit = tmp_path / "runs", tmp_path / "audit"
    r = train("ray-fit", "--config", "tiny", "--model", "ResNet50-2-1-R", "--data", data, "--out", out,
              "--workers", 2, "--max-steps", 6, "--audit", audit, env=ray_env(tmp_path / "home"))
    assert r.returncode == 0, (r.stdout + r.stderr)[-4000:]
    a, b = (np.load(audit / f"rank{k}-from0.npz") for k in (0, 1))
    assert a["step"].tolist() == b["step"].tolist() == list(range(1, 7)) and a["ids"].shape == (6, 192)
    assert not set(a["ids"].ravel()) & set(b["ids"].ravel())
    assert json.loads((out / "models.json").read_text())["models"]["ResNet50-2-1-R"]["steps"] == 6
    assert (tmp_path / "home" / ".ray" / "auth_token").is_file()
