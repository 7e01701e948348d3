"""The matched-field baselines (infer.mfp): Eq. 14, the exhaustive search over the replica shards,
focalization with differential evolution, and `infer evaluate --baseline mfp`."""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from datagen.problem.features import features
from infer.mfp import PARAMETERS, Space, bartlett, exhaustive, focalize

ROOT = Path(__file__).resolve().parent.parent


def test_bartlett_is_eq_14():
    rng = np.random.default_rng(0)
    p, q = rng.uniform(0, 1, 101), rng.uniform(0, 1, 101)
    direct = 1 - np.sum(p * q) ** 2 / (np.sum(p ** 2) * np.sum(q ** 2))
    assert bartlett(p, q) == pytest.approx(direct, rel=1e-5)
    assert bartlett(p, 3 * p) == pytest.approx(0, abs=1e-6)
    e = np.eye(4)
    assert bartlett(e[0], e[1]) == pytest.approx(1)
    assert bartlett(np.stack([p, q]), p).shape == (2,)


def test_exhaustive_finds_the_exact_replica(tiny_dataset):
    from datagen.dataset.dataset import Dataset
    ds = Dataset(tiny_dataset[0])
    picks = []  # (magnitudes, env, range m, depth m) of stored replicas from three shards
    for rel in ds.shards()[::5][:3]:
        rec = next(iter(ds.read_shard(rel)))
        zi, ri = len(rec.depths_m) // 3, len(rec.ranges_m) - 2
        picks.append((rec.mag[zi, ri].astype(np.float32), rec.env, rec.ranges_m[ri], rec.depths_m[zi]))
    found = exhaustive(ds, np.stack([p[0] for p in picks]), progress=False)
    assert found.replicas == sum(r["samples"] for r in ds.shard_rows())
    assert found.env.tolist() == [p[1] for p in picks]
    np.testing.assert_array_equal(found.range_m, [p[2] for p in picks])
    np.testing.assert_array_equal(found.depth_m, [p[3] for p in picks])
    assert np.all(found.phi < 1e-5)


def test_the_replica_bank_answers_what_the_pass_over_the_shards_answers(tiny_dataset, monkeypatch):
    """Features computed once (ReplicaBank) or on every pass (exhaustive): the same best replica, for one
    sample and for a batch, with the bank cut into products that split records."""
    from datagen.dataset.dataset import Dataset
    from infer.mfp import ReplicaBank
    ds = Dataset(tiny_dataset[0])
    bank = ReplicaBank.of_dataset(ds)
    assert len(bank) == sum(r["samples"] for r in ds.shard_rows()) and bank.q.dtype == np.float32
    np.testing.assert_allclose(np.linalg.norm(bank.q, axis=1), 1, rtol=1e-5)
    rng = np.random.default_rng(4)
    rec = next(iter(ds.read_shard(ds.shards()[7])))
    mags = rec.mag.reshape(-1, rec.mag.shape[-1])[rng.choice(rec.mag.shape[0] * rec.mag.shape[1], 6)].astype(np.float32)
    mags = mags * rng.uniform(0.8, 1.2, mags.shape)  # off the replicas: the best is a real search
    want = exhaustive(ds, mags, progress=False)
    monkeypatch.setattr(ReplicaBank, "CHUNK", 1000)  # 5,730 replicas a record: products split records
    got = bank.best(mags)
    np.testing.assert_allclose(got.phi, want.phi, atol=1e-6)
    assert got.env.tolist() == want.env.tolist() and got.replicas == want.replicas
    np.testing.assert_array_equal(got.range_m, want.range_m)
    np.testing.assert_array_equal(got.depth_m, want.depth_m)
    one = [bank.best(m) for m in mags]  # one sample at a time, as the latency is measured
    assert [o.env[0] for o in one] == want.env.tolist() and [o.range_m[0] for o in one] == want.range_m.tolist()


def test_focalization_recovers_a_known_environment_and_position():
    from datagen.physics.field import pressure
    from datagen.problem.grids import load_config
    config = load_config("tiny")
    space = Space.of_config(config)
    env = config.test_cases["case3"]  # off the grid
    truth = np.array([getattr(env, n) for n in PARAMETERS[:8]] + [8000.0, 12.0])
    mag = np.abs(pressure(env, config.freqs_hz, [12.0], [8000.0])[0, 0])
    # the search box: 5 % of each parameter's full span around the truth, the truth not at its centre
    full = np.array(space.bounds())
    half = 0.05 * (full[:, 1] - full[:, 0])
    box = np.stack([truth - 0.7 * half, truth + 1.3 * half], axis=1)
    f = focalize(mag, space, bounds=box, seed=3, popsize=10, maxiter=30)
    assert f.phi < 0.01
    assert abs(f.range_m - 8000.0) <= 200 and abs(f.depth_m - 12.0) <= 2.0
    assert abs(f.params["water_depth_m"] - env.water_depth_m) <= 0.5
    assert f.evaluations > 10 * 10  # the engine really ran: more than one population
    # the objective it reports is Eq. 14 of the field at the parameters it returns
    from infer.mfp import replica
    q = replica(np.array([f.params[n] for n in PARAMETERS]), space.grid.fixed, config.freqs_hz)
    assert float(bartlett(features(mag), q)) == pytest.approx(f.phi, abs=1e-6)


def test_evaluate_puts_the_baseline_beside_the_networks(tiny_bundle, tiny_dataset, tmp_path):
    out = tmp_path / "report"
    r = subprocess.run([sys.executable, "-m", "infer", "evaluate", "--models", str(tiny_bundle), "--data",
                        str(tiny_dataset[0]), "--out", str(out), "--baseline", "mfp", "--focalize", "0"], cwd=ROOT,
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    m = json.loads((out / "metrics.json").read_text())
    b = m["baseline"]["exhaustive"]
    assert set(b) >= {"case1", "case2", "case3", "case4", "case3-spectrum", "case3-snr5", "case3-snr20"}
    assert b["replicas"] == 16 * 30 * 191 and b["seconds_per_sample"] > 0
    for name, n in (("case1", 96), ("case3-snr20", 4 * 96)):  # the tiny config's four noise realizations
        t = b[name]
        assert 0 <= t["step1_accuracy_percent"] <= 100 and len(t["step1"]["pred"]) == n
        assert t["range_mae_km"] >= 0 and t["depth_mae_m"] >= 0
        for key in ("step1_accuracy", "range_mae_km", "depth_mae_m"):  # intervals, as the networks' have
            lo, hi = t[f"{key}_ci95"]
            assert lo <= t[key.replace("accuracy", "accuracy_percent")] <= hi
    text = (out / "README.md").read_text()
    assert "Matched-field baselines" in text
    row = next(line for line in text.splitlines() if line.startswith("| case3-snr5 |"))
    lo, hi = b["case3-snr5"]["step1_accuracy_ci95"]
    assert f"{b['case3-snr5']['step1_accuracy_percent']:.1f} [{lo:.1f}, {hi:.1f}]" in row and row.count("[") == 3
    assert (out / "fig10_snr.png").stat().st_size > 20_000


def test_baseline_options_need_the_baseline(tiny_bundle, tiny_dataset, tmp_path):
    r = subprocess.run([sys.executable, "-m", "infer", "evaluate", "--models", str(tiny_bundle), "--data",
                        str(tiny_dataset[0]), "--out", str(tmp_path / "r"), "--focalize", "3"], cwd=ROOT,
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 2 and r.stderr.strip().startswith("error: --replicas/--focalize")
    assert not (tmp_path / "r").exists()


def test_focalization_bounds_are_the_training_prior_alone():
    """The grid's span of each parameter; one the grid fixes is held at its value; the validation and
    test environments (moved far here) change nothing."""
    import dataclasses

    from datagen.problem.grids import load_config
    from infer.mfp import ENV_FIELDS
    config = load_config("paper")
    box = dict(zip(PARAMETERS, Space.of_config(config).bounds()))
    assert box["sediment_thickness_m"] == (2.0, 30.0) and box["range_m"] == (1000.0, 20000.0)  # Table 2
    fixed = [n for n in ENV_FIELDS if len(config.grid.axes[n]) == 1]
    assert fixed == ["basement_density_g_cm3", "basement_attenuation_db_wl"]
    assert all(box[n][0] == box[n][1] == config.grid.axes[n][0] for n in fixed)
    far = {k: v.replace(basement_density_g_cm3=2.6, basement_attenuation_db_wl=0.9) for k, v in config.test_cases.items()}
    moved = dataclasses.replace(config, test_cases=far, validation=config.validation.replace(basement_density_g_cm3=1.2))
    assert Space.of_config(moved).bounds() == Space.of_config(config).bounds()


def test_focalization_starts_from_a_match_on_the_bounds():
    """An exhaustive match on the grid's lower corner is a valid start (scipy rescales x0 to [0, 1], where
    a value on a bound can round outside)."""
    from datagen.problem.grids import load_config
    config = load_config("tiny")
    space = Space.of_config(config)
    box = np.array(space.bounds())
    x0 = box[:, 0]
    mag = np.abs(np.random.default_rng(1).standard_normal(101)) + 0.1
    f = focalize(mag, space, x0=x0, seed=0, popsize=2, maxiter=1)
    assert f.evaluations > 0 and 0 <= f.phi <= 1


def test_replicas_at_other_frequencies_are_refused_before_any_work(tiny_bundle, copy_dataset, tiny_dataset, tmp_path):
    import pytest

    from datagen.common.errors import ConfigError
    from infer.evaluate import evaluate
    other = copy_dataset()
    info = json.loads((other / "dataset.json").read_text())
    info["freqs_hz"] = [f + 0.5 for f in info["freqs_hz"]]
    (other / "dataset.json").write_text(json.dumps(info))
    with pytest.raises(ConfigError, match="--replicas"):
        evaluate(tiny_bundle, tiny_dataset[0], tmp_path / "report", baseline="mfp", replicas=other, focalize_n=0)
    assert not (tmp_path / "report").exists()
