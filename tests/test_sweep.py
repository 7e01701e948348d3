"""The recipe sweep (oceanloc.sweep): real fits of the tiny dataset, its table, its resume, its bad input."""
import csv
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from datagen.common.errors import ConfigError

ROOT = Path(__file__).resolve().parent.parent


def sweep_cli(*args):
    return subprocess.run([sys.executable, "-m", "oceanloc", "sweep", *map(str, args)], cwd=ROOT, capture_output=True,
                          text=True)


def sweep_file(tmp_path, variants, models=("ResNet50-2-2-R",)):
    p = tmp_path / "s.yaml"
    p.write_text(yaml.safe_dump({"config": "tiny", "models": list(models),
                                 "common": {"validation": {"every_n_steps": 2}, "checkpoint": {"every_n_steps": 2}},
                                 "variants": variants}))
    return p


def test_a_sweep_trains_each_variant_and_scores_it(tiny_dataset, tmp_path):
    data = tiny_dataset[0]
    subprocess.run([sys.executable, "-m", "datagen", "verify", str(data)], cwd=ROOT, check=True, capture_output=True)
    s = sweep_file(tmp_path, {"base": {}, "smooth": {"loss": {"label_smoothing": 0.2}, "optimizer": {"lr": 1.0e-2}}})
    out = tmp_path / "sweep"
    r = sweep_cli("--sweep", s, "--data", data, "--out", out, "--max-steps", 4)
    assert r.returncode == 0, r.stderr[-3000:]
    rows = list(csv.DictReader(open(out / "sweep.csv")))
    assert [row["variant"] for row in rows] == ["base", "smooth"]
    for row in rows:
        assert row["model"] == "ResNet50-2-2-R" and row["steps"] == "4" and row["test"] == "range_mae_km"
        assert all(0 <= float(row[c]) <= 20 for c in ("case1", "case2", "case3", "case4", "last_val_mae_km"))
    written = yaml.safe_load((out / "configs" / "smooth.yaml").read_text())
    assert written["loss"] == {"label_smoothing": 0.2} and written["optimizer"] == {"lr": 1.0e-2}
    assert written["validation"] == {"every_n_steps": 2}  # common, merged into each variant
    assert "| smooth | ResNet50-2-2-R | 4 |" in (out / "sweep.md").read_text()
    # the screen holds the sweep's own lines; its log holds the fits' third-party ones too
    from oceanloc.console import is_noise
    assert not [line for line in (r.stdout + r.stderr).splitlines() if is_noise(line)]
    assert f"is in {out / 'sweep.log'}" in r.stderr and "GPU available: False" in (out / "sweep.log").read_text()
    # what is done is kept: the mismatch test below reruns a finished sweep


def test_a_sweep_scores_its_models_and_the_search_on_a_mismatch_suite(tiny_dataset, tiny_suite, tmp_path):
    """--mismatch: each model alone and exhaustive MFP over the sweep's data on every factor, the same
    samples; a kept model is scored without retraining, the search once per suite. Every model of the
    dataset: the variant is a whole bundle, and its cascade one more row (the nine models' passes and
    time; the range over 1-20 km on the cases and on the suite), kept on a rerun, which `oceanloc
    scaling` fits beside the search's range on the same samples; the models the paper does not test
    alone have no case columns."""
    import json

    from datagen.dataset.dataset import Dataset
    from datagen.dataset.suite import read_suite
    from infer.cascade import Localizer
    from infer.evaluate import cascade_test
    from oceanloc.scaling import scaling
    data = tiny_dataset[0]
    subprocess.run([sys.executable, "-m", "datagen", "verify", str(data)], cwd=ROOT, check=True, capture_output=True)
    models = [m["name"] for m in Dataset(data).info["models"]]
    assert len(models) == 9
    s = sweep_file(tmp_path, {"base": {}}, models=models)
    out = tmp_path / "sweep"
    r = sweep_cli("--sweep", s, "--data", data, "--out", out, "--max-steps", 2, "--mismatch", tiny_suite)
    assert r.returncode == 0, r.stderr[-3000:]
    _, factors = read_suite(tiny_suite)
    rows = {row["model"]: row for row in csv.DictReader(open(out / "sweep.csv"))}
    assert list(rows) == [*models, "cascade"]
    assert rows["ResNet50-2-1-R"]["test"] == "" and rows["ResNet50-2-1-R"]["case1"] == ""  # tested in the cascade only
    c = json.loads((out / "base" / "cascade.json").read_text())
    assert c["models"] == {m: [int(rows[m]["steps"]), float(rows[m]["best_val_loss"])] for m in models}  # what it scored
    assert "models" not in rows["cascade"]  # the table's columns, not the kept row's networks
    assert c["samples"] == sum(int(rows[m]["samples"]) for m in models) == int(rows["cascade"]["samples"])
    assert c["seconds"] == pytest.approx(sum(float(rows[m]["seconds"]) for m in models), abs=0.1)
    loc = Localizer(out / "base")  # the whole cascade over 1-20 km on each case, and on the suite sample by sample
    assert [c[case] for case in ("case1", "case2", "case3", "case4")] == [
        cascade_test(loc, Dataset(data), case)["range_mae_km"] for case in ("case1", "case2", "case3", "case4")]
    assert float(rows["ResNet50-2-1-R"]["mm:in-prior"]) == json.loads(  # its own range MAE inside 1-5 km
        (out / "base" / "ResNet50-2-1-R" / "sweep.json").read_text())["mismatch"]["factors"]["in-prior"]["range_mae_km"]
    for name, f in factors.items():
        got = c["mismatch"]["factors"][name]
        assert got["error"] == pytest.approx(loc.localize(f.mag).range_km - f.range_m / 1e3)
        assert got["range_mae_km"] == pytest.approx(np.mean(np.abs(got["error"])))
        assert float(rows["cascade"][f"mm:{name}"]) == pytest.approx(got["range_mae_km"])
        assert got["env"] == f.env.tolist() and got["samples"] == len(f.mag)
    step1 = json.loads((out / "base" / "ResNet50-1" / "sweep.json").read_text())["mismatch"]["factors"]
    ranged = json.loads((out / "base" / "ResNet50-2-2-R" / "sweep.json").read_text())["mismatch"]["factors"]
    mfp = json.loads((out / "mfp-mismatch.json").read_text())["factors"]
    readout = {p["model"]: p for p in json.loads((out / "paired.json").read_text())["rows"]}  # one variant: read-outs
    assert set(readout) == set(models) - {"ResNet50-1"} and readout["ResNet50-2-2-R"]["against"] == "base, argmax read-out"
    p, b = readout["ResNet50-2-2-R"], ranged["in-prior"]
    assert (p["value"], p["before"]) == pytest.approx((b["range_mae_km"], b["range_mae_km_argmax"]))
    assert p["difference"] == pytest.approx(p["value"] - p["before"]) and p["ci95"][0] <= p["difference"] <= p["ci95"][1]
    assert "| ResNet50-2-2-R | base | base, argmax read-out | range_mae_km |" in (out / "sweep.md").read_text()
    for name, f in factors.items():
        a = step1[name]
        assert a["samples"] == len(f.mag) == mfp[name]["samples"] == len(mfp[name]["correct"])
        assert a["step1_accuracy_percent"] == pytest.approx(100 * np.mean(a["correct"]))
        assert a["step1_accuracy_ci95"][0] <= a["step1_accuracy_percent"] <= a["step1_accuracy_ci95"][1]
        assert float(rows["ResNet50-1"][f"mm:{name}"]) == pytest.approx(a["step1_accuracy_percent"])
        inside = (f.range_m >= 4000) & (f.range_m <= 11000)  # ResNet50-2-2-R's interval
        b = ranged[name]
        assert b["samples"] == int(inside.sum()) and b["env"] == f.env[inside].tolist()
        assert b["range_mae_km"] == pytest.approx(np.mean(np.abs(b["error"]))) and max(map(abs, b["error"])) < 7.1
        assert float(rows["ResNet50-2-2-R"][f"mm:{name}"]) == pytest.approx(b["range_mae_km"])
        m = mfp[name]
        assert m["range_mae_km"] == pytest.approx(np.mean(np.abs(m["range_error"])))
    assert mfp["in-prior"]["step1_accuracy_percent"] > 50  # its own engine, the grid's prior: a search that works
    # a kept model not yet scored on this suite is scored without retraining; the search is not rerun
    stamp, cascade_stamp = (out / "mfp-mismatch.json").stat().st_mtime_ns, (out / "base" / "cascade.json").stat().st_mtime_ns
    kept = out / "base" / "ResNet50-1" / "sweep.json"
    kept.write_text(json.dumps({k: v for k, v in json.loads(kept.read_text()).items() if k != "mismatch"}))
    r = sweep_cli("--sweep", s, "--data", data, "--out", out, "--max-steps", 2, "--mismatch", tiny_suite)
    assert r.returncode == 0 and r.stderr.count("finished, kept") == 9 and "fit ResNet50" not in r.stderr, r.stderr[-3000:]
    assert "mfp: exhaustive" not in r.stderr and (out / "mfp-mismatch.json").stat().st_mtime_ns == stamp
    assert json.loads(kept.read_text())["mismatch"]["factors"] == step1
    assert (out / "base" / "cascade.json").stat().st_mtime_ns == cascade_stamp
    result = scaling(out, tmp_path / "curves")
    run = next(x for x in csv.DictReader((tmp_path / "curves" / "scaling.csv").read_text().splitlines()) if x["model"] == "cascade")
    assert int(run["passes"]) == c["samples"]
    assert float(run["in_prior"]) == pytest.approx(c["mismatch"]["factors"]["in-prior"]["range_mae_km"])
    assert result["mfp_in_prior"]["cascade"] == pytest.approx(mfp["in-prior"]["range_mae_km"])  # the same question
    assert "the cascade's range over 1-20 km" in (tmp_path / "curves" / "scaling.md").read_text()
    bad = sweep_cli("--sweep", s, "--data", data, "--out", tmp_path / "other", "--mismatch", tmp_path / "nowhere")
    assert bad.returncode == 2 and "error: --mismatch:" in bad.stderr and not (tmp_path / "other" / "base").exists()

    # side by side (here one sweep under two labels): the table is each sweep's own numbers, the search
    # over the one dataset's replicas listed once, and every sample of the profile factors lands in the
    # bin of its column's strength
    r = subprocess.run([sys.executable, "-m", "oceanloc", "profiles", "--runs", f"iso={out}", f"again={out}",
                        "--mismatch", str(tiny_suite), "--out", str(tmp_path / "p")], cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr[-3000:]
    m = json.loads((tmp_path / "p" / "profiles.json").read_text())
    assert m["table"]["ssp-summer"]["iso networks"]["step1_accuracy_percent"] == step1["ssp-summer"]["step1_accuracy_percent"]
    assert m["table"]["ssp-winter"]["iso mfp"]["step1_accuracy_percent"] == mfp["ssp-winter"]["step1_accuracy_percent"]
    assert list(m["table"]["ssp-winter"]) == ["iso networks", "iso mfp", "again networks"]
    assert m["searches"] == {"iso": "iso", "again": "iso"} and "again's search is iso's" in (tmp_path / "p" / "profiles.md").read_text()
    from infer.evaluate import mean_interval  # its intervals resample the suite's environments, not samples
    summer = step1["ssp-summer"]
    lo, hi = mean_interval(100 * np.asarray(summer["correct"], float), groups=summer["env"])
    assert m["table"]["ssp-summer"]["iso networks"]["step1_accuracy_ci95_env"] == [max(lo, 0), min(hi, 100)]
    lo, hi = m["table"]["ssp-summer"]["iso networks"]["step1_accuracy_ci95_env"]
    assert f"| {summer['step1_accuracy_percent']:.1f} ({lo:.1f}-{hi:.1f}) |" in (tmp_path / "p" / "profiles.md").read_text()
    bins = m["strength"]["iso networks"]
    at = lambda lo, hi: sum(b["samples"] for b in bins if lo <= b["strength_m_s"][0] and b["strength_m_s"][1] <= hi)  # noqa: E731
    assert at(-1, 1) == len(factors["in-prior"].mag)  # isovelocity: strength 0
    assert at(20, 55) == len(factors["ssp-summer"].mag) and at(-25, -1) == len(factors["ssp-winter"].mag)
    assert m["priors"] == {"iso": None, "again": None}  # the tiny dataset draws no profile
    assert m["paired"]["ssp-summer"]["again - iso networks"] == {"points": 0.0, "ci95": [0.0, 0.0]}  # the same answers
    against = m["paired"]["ssp-summer"]["iso networks - mfp"]  # and each run's networks against its own search
    assert against["points"] == pytest.approx(100 * (np.mean(summer["correct"]) - np.mean(mfp["ssp-summer"]["correct"])))
    assert m["paired"]["ssp-summer"]["again networks - mfp"] == against  # the same search, not one of its own
    assert "again - iso mfp" not in m["paired"]["ssp-summer"]  # no search is paired with itself
    assert "| ssp-summer | 64 |" in (tmp_path / "p" / "profiles.md").read_text()
    row = json.loads((out / "base" / "ResNet50-1" / "sweep.json").read_text())  # the paper's cases, beside the suite
    assert m["cases"]["again"] == {c: row[c] for c in ("case1", "case2", "case3", "case4")}
    assert m["case_metric"] == "step1_accuracy_percent" and f"| iso | {row['case1']:.1f} | {row['case2']:.1f} |" in (
        tmp_path / "p" / "profiles.md").read_text()
    assert (tmp_path / "p" / "profiles.png").stat().st_size > 20_000
    bad = subprocess.run([sys.executable, "-m", "oceanloc", "profiles", "--runs", f"iso={tmp_path / 'other'}",
                          "--mismatch", str(tiny_suite), "--out", str(tmp_path / "q")], cwd=ROOT, capture_output=True, text=True)
    assert bad.returncode == 2 and bad.stderr.startswith("error: --runs:") and not (tmp_path / "q").exists()
    import shutil  # a sweep of two variants is two runs: reading either one alone would be a silent choice
    shutil.copytree(out / "base", out / "later")
    bad = subprocess.run([sys.executable, "-m", "oceanloc", "profiles", "--runs", f"iso={out}",
                          "--mismatch", str(tiny_suite), "--out", str(tmp_path / "q")], cwd=ROOT, capture_output=True, text=True)
    assert bad.returncode == 2 and "found base, later" in bad.stderr and not (tmp_path / "q").exists(), bad.stderr


def test_a_kept_cascade_stands_while_its_nine_networks_do(tmp_path):
    """A cascade row is scored again when one of its models was retrained to another network (another
    best val_loss at the same steps), not when a model is retrained to the same one."""
    from oceanloc.sweep import cascade_kept, cascade_of
    rows = [{"model": f"M{i}", "steps": 4, "best_val_loss": 1.0 + i / 3} for i in range(9)]
    result = tmp_path / "cascade.json"
    assert not cascade_kept(result, rows)  # nothing kept yet
    result.write_text(json.dumps({"steps": 36, "models": cascade_of(rows)}))
    assert cascade_kept(result, [dict(r) for r in rows])
    assert not cascade_kept(result, [*rows[:8], {**rows[8], "best_val_loss": 0.9}])  # retrained: another network
    assert not cascade_kept(result, [*rows[:8], {**rows[8], "steps": 6}])
    result.write_text(json.dumps({"steps": 36}))  # written before it named its networks
    assert not cascade_kept(result, rows)


@pytest.mark.parametrize("variants, models, field", [
    ({"bad": {"optimizer": {"lr": -1.0}}}, ("ResNet50-2-2-R",), "variants.bad.optimizer.lr"),
    ({"bad": {"loss": {"label_smoothing": 1.0}}}, ("ResNet50-2-2-R",), "variants.bad.loss.label_smoothing"),
    ({"a/b": {}}, ("ResNet50-2-2-R",), "variants"),
    ({"ok": {}}, ("ResNet50-9",), "models"),
    ({"ok": {}}, ("ResNet50-2-2-R",), "--variants"),
    ({"ok": {}}, ("ResNet50-2-2-R",), "--mismatch"),
])
def test_bad_sweeps_stop_in_one_line_before_any_work(tiny_dataset, tiny_suite, tmp_path, variants, models, field, capsys):
    import shutil

    from oceanloc.cli import main  # in process: the command's one-line errors, without a start-up each
    out = tmp_path / "sweep"
    extra = ["--variants", "nope"] if field == "--variants" else []
    if field == "--mismatch":  # a suite at frequencies 1 Hz above the dataset's: its samples are other features
        shutil.copytree(tiny_suite, tmp_path / "suite")
        header = json.loads((tmp_path / "suite" / "suite.json").read_text())
        header["freqs_hz"] = [f + 1.0 for f in header["freqs_hz"]]
        (tmp_path / "suite" / "suite.json").write_text(json.dumps(header))
        extra = ["--mismatch", str(tmp_path / "suite")]
    code = main(["sweep", "--sweep", str(sweep_file(tmp_path, variants, models)), "--data", str(tiny_dataset[0]),
                 "--out", str(out), *extra])
    lines = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and lines[0].startswith(f"error: {field}:"), lines
    assert not out.exists()  # refused before anything is written, its configs included


def test_scaling_fits_a_power_law_per_width_and_predicts_the_passes(tmp_path):
    """A sweep directory written by hand: runs on an exact power law recover it, and the prediction is
    the passes where it meets the paper's number; train summary turns that into GPU-hours once a rate
    is measured."""
    import matplotlib.pyplot as plt

    from oceanloc.scaling import scaling
    from train.summary import predicted_budget, predicted_line
    runs = tmp_path / "runs"
    (runs / "configs").mkdir(parents=True)
    rows = ["variant,model,steps,samples,seconds,case1,case2,case3,case4"]
    for width in (8, 16):
        (runs / "configs" / f"w{width}.yaml").write_text(f"base: {ROOT / 'configs/train/mini.yaml'}\nmodel: {{width: {width}}}\n")
        a = 40.0 if width == 8 else 20.0
        for passes in (1e5, 1e6, 1e7):
            # width 8's largest range budget lands 1.5x above its law: the check must see it
            mae = a * passes ** -0.5 * (1.5 if (width, passes) == (8, 1e7) else 1.0)
            rows.append(f"w{width},ResNet50-2-2-R,1,{int(passes)},1.0,{mae},{mae},{mae},{mae}")
            acc = 100 - 2 * a * passes ** -0.25
            rows.append(f"w{width},ResNet50-1,1,{int(passes)},1.0,{acc},{acc},{acc},{acc}")
            if width == 16:  # the depth model at one width: its metric in m, its own targets
                rows.append(f"w16,ResNet50-2-2-D,1,{int(passes)},1.0" + f",{10.0 * passes ** -0.4}" * 4)
                # and the cascade (a sweep of all nine): its range MAE over 1-20 km, the nine models' passes
                rows.append(f"w16,cascade,9,{int(9 * passes)},9.0" + f",{5.0 * (9 * passes) ** -0.2}" * 4)
    # a wider width on two budgets only: a law that nothing checks, so train summary keeps width 16's
    (runs / "configs" / "w32.yaml").write_text(f"base: {ROOT / 'configs/train/mini.yaml'}\nmodel: {{width: 32}}\n")
    for passes in (1e5, 1e6):
        rows += [f"w32,ResNet50-2-2-R,1,{int(passes)},1.0" + f",{passes ** -0.5}" * 4,
                 f"w32,ResNet50-1,1,{int(passes)},1.0" + f",{100 - passes ** -0.25}" * 4]
    (runs / "sweep.csv").write_text("\n".join(rows) + "\n")
    # the same variant names twice: each variant's rows belong to its width
    out = tmp_path / "out"
    result = scaling(runs, out)
    fits = result["fits"]["cases"]
    assert result["fits"]["in_prior"] == {} and result["mfp_in_prior"] is None  # not scored on a suite
    f = fits["ResNet50-2-2-R"]["16"]
    assert f["b"] == pytest.approx(0.5) and f["a"] == pytest.approx(20.0)
    assert f["predicted_passes"] == pytest.approx((20.0 / 0.08) ** 2)
    # every target the laws are read at: the paper's best case, its four-case mean (0.12 km), the mini's 0.3 km
    assert list(f["predictions"].values()) == pytest.approx([(20.0 / 0.08) ** 2, (20.0 / 0.12) ** 2, (20.0 / 0.3) ** 2])
    assert fits["ResNet50-1"]["8"]["predictions"]["the mini's target"] == pytest.approx((80.0 / 5.0) ** 4, rel=1e-6)
    assert fits["ResNet50-1"]["8"]["predicted_passes"] == pytest.approx((80.0 / 2.1) ** 4, rel=1e-6)
    d = fits["ResNet50-2-2-D"]["16"]  # read at the paper's 0.2 m (cases 2-3), its mean 0.325 m, the mini's 2 m
    assert d["b"] == pytest.approx(0.4) and list(d["predictions"].values()) == pytest.approx(
        [(10.0 / 0.2) ** 2.5, (10.0 / 0.325) ** 2.5, (10.0 / 2.0) ** 2.5])
    assert set(fits["ResNet50-2-2-D"]) == {"16"} and d["holdout"]["ratio"] == pytest.approx(1.0)
    c = fits["cascade"]["16"]  # the paper reports no cascade figure: read at the mini's 0.5 km alone
    assert c["b"] == pytest.approx(0.2) and c["predictions"] == {"the mini's target": pytest.approx((5.0 / 0.5) ** 5)}
    assert c["target"] is None and c["predicted_passes"] is None and c["holdout"]["ratio"] == pytest.approx(1.0)
    assert f"| mean of cases 1-4 | cascade | 16 | 3 | 5 x passes^-0.20 | - / - / {(5.0 / 0.5) ** 5:.2g} |" in (
        out / "scaling.md").read_text()
    # the paper's schedule for the nine together: 1.4e10 passes (1.5 epochs of ResNet50-1, 10 of each range model, 2 of each depth)
    assert result["paper_passes"]["cascade"] == pytest.approx(1.4e10, rel=0.01)
    assert plt.imread(out / "scaling.png").shape[0] == 570 and (out / "scaling.csv").is_file()  # one row: the cases
    lines = predicted_budget(out / "scaling.json", tmp_path / "none.json")  # the paper's numbers: not the cascade's
    assert len(lines) == 3 and all("(mean of cases 1-4)" in line and "no GPU rate measured yet" in line for line in lines)
    assert all("at width 16 " in line and "3 budgets; its check held: without its largest budget" in line for line in lines)
    gpu = tmp_path / "gpu.json"
    gpu.write_text('{"fit_path": [{"samples_per_s": 100000}, {"error": "x"}]}')
    line = next(s for s in predicted_budget(out / "scaling.json", gpu) if "ResNet50-2-2-R" in s)
    assert f"{(20.0 / 0.08) ** 2 / 1e5 / 3600:.3g} GPU-hours at the measured 100,000 samples/s" in line
    # the main job's one line: the same laws' passes, every model, and the hours once a rate is measured
    brief = predicted_line(out / "scaling.json", tmp_path / "none.json")
    assert "\n" not in brief and "no GPU rate measured yet" in brief
    assert f"ResNet50-2-2-R {(20.0 / 0.08) ** 2:.2g} to 0.08" in brief and f"ResNet50-2-2-D {(10.0 / 0.2) ** 2.5:.2g} to 0.2" in brief
    assert f"ResNet50-2-2-R {(20.0 / 0.08) ** 2:.2g} to 0.08 ({(20.0 / 0.08) ** 2 / 1e5 / 3600:.3g} GPU-hours)" in \
        predicted_line(out / "scaling.json", gpu)
    # three budgets: the fit is checked by extrapolation, the law through the two smaller predicting the largest
    h = f["holdout"]
    assert (h["passes"], h["fitted_up_to"]) == (10_000_000, 1_000_000)
    assert h["predicted"] == pytest.approx(20.0 * 1e7 ** -0.5) and h["ratio"] == pytest.approx(1.0)
    assert f["log_rms"] == pytest.approx(0.0, abs=1e-9)
    h = fits["ResNet50-2-2-R"]["8"]["holdout"]  # fitted on the two exact budgets, so it misses the third by 1.5x
    assert h["predicted"] == pytest.approx(40.0 * 1e7 ** -0.5) and h["ratio"] == pytest.approx(1.5)
    # least squares over three equally spaced log budgets, the last off by ln 1.5: residuals ln 1.5 x (1, -2, 1) / 6
    assert fits["ResNet50-2-2-R"]["8"]["log_rms"] == pytest.approx(np.log(1.5) / np.sqrt(18))


def test_paired_changes_pair_budgets_within_a_width_and_widths_at_equal_passes():
    """steps(): the largest budget of each width against the one before, and each width against the
    next narrower at the same passes, sample by sample; runs not scored on the same samples are not
    paired (a CSV's run has no samples; another suite's are others)."""
    from oceanloc.scaling import steps
    env = [0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 5, 5, 6, 6, 7, 7, 8, 8, 9, 9]
    base = np.linspace(10.0, 20.0, len(env))
    run = lambda width, passes, shift, suite="s7": {"model": "ResNet50-1", "width": width, "passes": passes, "seed": 0,
                                                   "per_sample": {"metric": base + shift, "env": env, "suite": suite}}
    csv_row = lambda width, passes: {"model": "ResNet50-1", "width": width, "passes": passes, "seed": 0, "per_sample": None}
    rows = [run(8, 10, 0.0), run(8, 20, -2.0), run(8, 40, -3.0), run(16, 10, -1.0), run(16, 20, -4.0),
            run(32, 20, -5.0, suite="s8"), csv_row(32, 10),
            run(64, 10, -9.0), run(64, 20, -9.0), csv_row(64, 40)]
    out = steps(rows)
    budget = out["budget"]["ResNet50-1"]
    assert budget["8"]["passes"] == [20, 40] and budget["8"]["difference"] == pytest.approx(-1.0)
    assert budget["16"]["passes"] == [10, 20] and budget["16"]["difference"] == pytest.approx(-3.0)
    assert budget["8"]["ci95"] == pytest.approx([-1.0, -1.0])  # a constant shift: no spread
    # width 32's budgets were scored on two suites; width 64's largest is a CSV's, unscored: no step
    # is moved down to the budgets before it
    assert set(budget) == {"8", "16"}
    width = out["width"]["ResNet50-1"]
    # at 10 passes width 32 is a CSV's: 16 is not paired with 64 across it; at 20 width 32's suite
    # (the same environment labels, another seed) is another, so it pairs with neither neighbour
    assert [c["widths"] for c in width["10"]] == [[8, 16]] and width["10"][0]["difference"] == pytest.approx(-1.0)
    assert [c["widths"] for c in width["20"]] == [[8, 16]] and width["20"][0]["difference"] == pytest.approx(-2.0)


def test_scaling_joins_earlier_runs_and_checks_a_point_given_twice(tmp_path, capsys):
    """Budgets trained in another session join the fit through the scaling.csv they wrote; a point in
    both sources must read the same metric (a rerun reproduces it) and is counted once, the rerun
    adding its suite scores; one that reads another is refused in one line, before anything is
    written. A sweep scored on a suite (--mismatch) is fitted on its in-prior factor too, with the
    intervals (an accuracy's flipped into an error's) and the search's figure on the same samples."""
    import matplotlib.pyplot as plt

    from oceanloc.cli import main
    from oceanloc.scaling import COLUMNS, UNSEEDED, scaling
    from train.summary import predicted_budget
    earlier, runs = tmp_path / "earlier.csv", tmp_path / "runs"
    (runs / "configs").mkdir(parents=True)
    (runs / "configs" / "w16.yaml").write_text(f"base: {ROOT / 'configs/train/mini.yaml'}\nmodel: {{width: 16}}\n")
    law = {p: 20.0 * p ** -0.5 for p in (10**5, 10**6, 10**7)}
    suite = {"seed": 7, "sha256": {"in-prior": "ab" * 32}}
    depth_suite = {"seed": 7, "sha256": {"in-prior": "ef" * 32}}  # one seed's samples, drawn on another CPU
    # written before runs had seeds: its runs are seed 0's
    earlier.write_text(",".join(UNSEEDED) + "\n" + "".join(
        f"w16-{p},ResNet50-2-2-R,16,{p},1.0,{law[p]!r},,,,\n" for p in (10**5, 10**6)))
    sweep = ["variant,model,steps,samples,seconds,case1,case2,case3,case4,mm:in-prior"]
    for p in (10**6, 10**7):
        acc = 100 - 40 * p ** -0.25
        sweep += [f"w{p},ResNet50-2-2-R,1,{p},1.0,{law[p]!r},{law[p]!r},{law[p]!r},{law[p]!r},{2 * law[p]!r}",
                  f"w{p},ResNet50-1,1,{p},1.0,{acc},{acc},{acc},{acc},{acc}",
                  f"w{p},ResNet50-2-2-D,1,{p},1.0" + f",{10 * law[p]!r}" * 5]
        (runs / "configs" / f"w{p}.yaml").write_text((runs / "configs" / "w16.yaml").read_text())
        # sample by sample (what pairs the two budgets): eight samples of four environments
        env, k = [0, 0, 1, 1, 2, 2, 3, 3], p == 10**7
        correct = [1, 1, 1, 0, 1, 1, 1, 1] if k else [1, 0, 1, 0, 0, 1, 0, 0]  # 5 samples wrong, then 1
        error = [0.1, -0.2, 0.3, 0.0, -0.1, 0.1, 0.2, -0.3] if k else [0.4, -0.2, 0.3, 0.5, -0.1, 0.1, 0.6, -0.3]
        for model, scores, on in (("ResNet50-2-2-R", {"range_mae_km": 2 * law[p], "range_mae_km_ci95": [law[p], 3 * law[p]],
                                                      "env": env, "error": error}, suite),
                                  ("ResNet50-1", {"step1_accuracy_percent": acc, "step1_accuracy_ci95": [acc - 1, acc + 0.5],
                                                  "env": env, "correct": correct}, suite),
                                  ("ResNet50-2-2-D", {"depth_mae_m": 10 * law[p], "depth_mae_m_ci95": [law[p], 30 * law[p]],
                                                      "env": env, "error": [10 * e for e in error]}, depth_suite)):
            (runs / f"w{p}" / model).mkdir(parents=True)
            (runs / f"w{p}" / model / "sweep.json").write_text(json.dumps({"mismatch": {"suite": on, "factors": {"in-prior": scores}}}))
    (runs / "sweep.csv").write_text("\n".join(sweep) + "\n")
    (runs / "mfp-mismatch.json").write_text(json.dumps({"suite": suite, "factors": {"in-prior": {"step1_accuracy_percent": 93.0, "step1_accuracy_ci95": [92.0, 94.5]}}}))
    out = tmp_path / "out"
    result = scaling([earlier, runs], out)
    f = result["fits"]["cases"]["ResNet50-2-2-R"]["16"]
    assert f["runs"] == 3 and f["b"] == pytest.approx(0.5) and f["holdout"]["ratio"] == pytest.approx(1.0)
    assert [(r["passes"], r["width"]) for r in result["reproduced"]] == [(10**6, 16)]
    prior = result["fits"]["in_prior"]
    assert prior["ResNet50-2-2-R"]["16"]["runs"] == 2 and prior["ResNet50-2-2-R"]["16"]["a"] == pytest.approx(40.0)
    assert prior["ResNet50-1"]["16"]["b"] == pytest.approx(0.25) and prior["ResNet50-1"]["16"]["a"] == pytest.approx(40.0)
    assert result["mfp_in_prior"] == {"ResNet50-1": pytest.approx(7.0), "ResNet50-1_ci95": pytest.approx([5.5, 8.0]),
                                      "suite": suite}  # an error: the accuracy's interval flipped
    step = result["paired"]["budget"]  # the largest budget against the one before, on the same samples
    assert step["ResNet50-1"]["16"]["passes"] == [10**6, 10**7] and step["ResNet50-1"]["16"]["difference"] == -50.0
    lo, hi = step["ResNet50-1"]["16"]["ci95"]  # over the 4 environments' mean changes: -50, 0, -50, -100
    assert lo < -100.0 and 0.0 < hi  # so few environments cannot tell it from no change
    assert step["ResNet50-2-2-R"]["16"]["difference"] == pytest.approx((1.3 - 2.5) / 8)  # the rerun's samples kept
    # the depth model's own suite: its curve and its step are on its samples, the search's figure on step 1's
    assert step["ResNet50-2-2-D"]["16"]["difference"] == pytest.approx((13.0 - 25.0) / 8)
    assert prior["ResNet50-2-2-D"]["16"]["a"] == pytest.approx(200.0) and prior["ResNet50-2-2-D"]["16"]["b"] == pytest.approx(0.5)
    assert (prior["ResNet50-2-2-D"]["16"]["predictions"]["the mini's target"]
            == pytest.approx((200.0 / 2.0) ** 2))
    assert result["suites"] == {"ResNet50-1": "ab" * 8, "ResNet50-2-2-D": "ef" * 8, "ResNet50-2-2-R": "ab" * 8}
    assert "| ResNet50-1 | 16 | 1,000,000 to 10,000,000 passes | -50 (" in (out / "scaling.md").read_text()
    assert result["paired"]["width"] == {}  # one width scored sample by sample: nothing to pair across widths
    with open(out / "scaling.csv") as f:
        table = {(r["model"], int(r["passes"])): r for r in csv.DictReader(f)}
    assert len(table) == 3 + 2 + 2 and table[("ResNet50-2-2-R", 10**5)]["in_prior"] == ""
    assert float(table[("ResNet50-2-2-R", 10**6)]["in_prior"]) == pytest.approx(0.04)  # the rerun's suite score kept
    r1 = table[("ResNet50-1", 10**7)]
    err = 40 * 1e7 ** -0.25
    assert (float(r1["in_prior_lo"]), float(r1["in_prior"]), float(r1["in_prior_hi"])) == \
        pytest.approx((err - 0.5, err, err + 1.0))
    assert plt.imread(out / "scaling.png").shape[0] == 1140  # two rows of panels: the suite's and the cases'
    # train summary: a line a model, from the first view whose law held its check, else the first view
    r1, rd, r2 = predicted_budget(out / "scaling.json", tmp_path / "none.json")
    assert rd.startswith("predicted passes, ResNet50-2-2-D (in-prior suite): ") and "the paper's 0.2 " in rd and "unchecked" in rd
    assert r1.startswith("predicted passes, ResNet50-1 (in-prior suite): ") and "unchecked" in r1
    assert r2.startswith("predicted passes, ResNet50-2-2-R (mean of cases 1-4): ") and "its check held" in r2
    md = (out / "scaling.md").read_text()
    assert "| w10000000 | ResNet50-1 | 16 | 0 | 10,000,000 | 1 |" in md and "7 % error" in md
    assert "| in-prior suite | ResNet50-1 | 16 | 2 | 40 x passes^-0.25 |" in md
    assert f"ResNet50-1: {'ab' * 8}; ResNet50-2-2-D: {'ef' * 8}; ResNet50-2-2-R: {'ab' * 8}." in md
    assert "| mean of cases 1-4 | ResNet50-2-2-R | 16 | 3 | 20 x passes^-0.50 | 6.2e+04 / 2.8e+04 / 4.4e+03 | 0.00632 predicted, 0.00632 measured (1.00x) |" in md
    # the output's own scaling.csv can be a source of the next fit, and gives the same fits
    again = scaling([out / "scaling.csv"], tmp_path / "again")["fits"]
    assert again["in_prior"]["ResNet50-1"]["16"]["b"] == pytest.approx(0.25)
    assert again["cases"]["ResNet50-2-2-R"]["16"]["runs"] == 3

    (runs / "sweep.csv").write_text("\n".join(sweep).replace(repr(law[10**6]), "0.05", 1) + "\n")
    out = tmp_path / "refused"
    code = main(["scaling", "--runs", str(earlier), str(runs), "--out", str(out)])
    lines = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and lines[0].startswith("error: --runs: ") and "width 16 at 1000000" in lines[0]
    assert not out.exists()
    # runs scored on another suite do not join the fit
    (runs / "sweep.csv").write_text("\n".join(sweep) + "\n")
    other = tmp_path / "other.csv"
    other.write_text(",".join(COLUMNS) + f"\nw32,ResNet50-1,32,0,1000,1.0,10.0,20.0,19.0,21.0,{'cd' * 8}\n")
    assert main(["scaling", "--runs", str(runs), str(other), "--out", str(out)]) == 2
    assert "ResNet50-1's runs scored on 2 suites" in capsys.readouterr().err and not out.exists()
    # nor does a point given twice from two suites, nor one whose suite figures disagree
    other.write_text(",".join(COLUMNS) + f"\nw16,ResNet50-1,16,0,{10**6},1.0,{100 - (100 - 40 * 1e6 ** -0.25)!r},1.0,0.5,1.5,")
    for suite_cell, wanted in ((f"{'cd' * 8}", "scored on suites"), ("ab" * 8, "(in-prior suite)")):
        other.write_text(other.read_text().rsplit(",", 1)[0] + f",{suite_cell}\n")
        assert main(["scaling", "--runs", str(runs), str(other), "--out", str(out)]) == 2
        err = capsys.readouterr().err
        assert wanted in err and "ResNet50-1 width 16 at 1000000 passes" in err and not out.exists(), err
    earlier.write_text("variant,model,passes,metric\nw16,ResNet50-2-2-R,10,1.0\n")
    assert main(["scaling", "--runs", str(earlier), "--out", str(out)]) == 2
    assert "a scaling.csv with the columns" in capsys.readouterr().err and not out.exists()


def test_points_from_several_seeds_enter_the_law_as_their_mean_and_give_their_spread(tmp_path):
    """A budget trained from three seeds (loader.seed in the variant's config) is three runs, not a
    point given twice: the law is fitted on each budget's mean, the seeds' spread is reported beside
    one run's standard error, and a paired change averages the seeds both points share, sample by
    sample, and gives each seed's change; train summary ranks widths by budgets, not runs, and
    takes a model from the first curves' file that has it."""
    from oceanloc.scaling import scaling
    from train.summary import predicted_budget
    runs = tmp_path / "runs"
    (runs / "configs").mkdir(parents=True)
    suite = {"seed": 7, "sha256": {"in-prior": "ab" * 32}}
    env = [0, 0, 1, 1, 2, 2]
    sweep = ["variant,model,steps,samples,seconds,case1,case2,case3,case4,mm:in-prior"]
    offsets = {0: 0.8, 1: 1.0, 2: 1.5}  # each seed's factor on the law 20 x passes^-0.5: their mean is 1.1
    # width 16: three budgets from three seeds each; width 8: four budgets from seed 0 alone, which
    # train summary must prefer (more budgets test a law, more seeds of the same budgets do not)
    grid = [(width, p, seed, k) for width, budgets, seeds in ((16, (10**5, 10**6, 10**7), offsets),
                                                            (8, (10**5, 10**6, 10**7, 10**8), {0: 2.0}))
            for p in budgets for seed, k in seeds.items()]
    for width, p, seed, k in grid:
        name = f"w{width}-b{p}-s{seed}"
        (runs / "configs" / f"{name}.yaml").write_text(
            f"base: {ROOT / 'configs/train/mini.yaml'}\nmodel: {{width: {width}}}\nloader: {{seed: {seed}}}\n")
        mae = k * 20.0 * p ** -0.5  # on the suite; the cases read twice it
        sweep.append(f"{name},ResNet50-2-2-D,1,{p},1.0" + f",{2 * mae!r}" * 4 + f",{mae!r}")
        error = [mae * e for e in (1.0, -1.0, 0.5, -1.5, 1.5, -0.5)]  # |error| averages to mae
        (runs / name / "ResNet50-2-2-D").mkdir(parents=True)
        (runs / name / "ResNet50-2-2-D" / "sweep.json").write_text(json.dumps({"mismatch": {"suite": suite, "factors": {
            "in-prior": {"depth_mae_m": mae, "depth_mae_m_ci95": [0.8 * mae, 1.3 * mae], "env": env, "error": error}}}}))
    (runs / "sweep.csv").write_text("\n".join(sweep) + "\n")
    out = tmp_path / "out"
    result = scaling(runs, out)
    f = result["fits"]["in_prior"]["ResNet50-2-2-D"]["16"]
    assert (f["runs"], f["budgets"]) == (9, 3) and f["a"] == pytest.approx(22.0) and f["b"] == pytest.approx(0.5)
    assert f["holdout"]["ratio"] == pytest.approx(1.0) and result["fits"]["cases"]["ResNet50-2-2-D"]["16"]["a"] == pytest.approx(44.0)
    spread = result["seeds"]["ResNet50-2-2-D"]["16"]["1000000"]
    assert spread["seeds"] == [0, 1, 2] and spread["in_prior"]["values"] == pytest.approx({"0": 0.016, "1": 0.02, "2": 0.03})
    assert spread["cases"]["values"] == pytest.approx({"0": 0.032, "1": 0.04, "2": 0.06})
    assert spread["in_prior"]["sd"] == pytest.approx(np.std([0.016, 0.02, 0.03], ddof=1))
    assert spread["in_prior"]["se"] == pytest.approx(0.25 * 0.022 / 1.96)  # a 95 % half-width of 0.25 x the MAE
    assert set(result["seeds"]["ResNet50-2-2-D"]) == {"16"}  # width 8 has one seed a budget
    assert result["fits"]["in_prior"]["ResNet50-2-2-D"]["8"]["budgets"] == 4
    change = lambda k, p0, p1: k * 20.0 * (p1 ** -0.5 - p0 ** -0.5)
    step = result["paired"]["budget"]["ResNet50-2-2-D"]["16"]
    assert step["passes"] == [10**6, 10**7] and step["seeds"] == [0, 1, 2]
    assert step["difference"] == pytest.approx(change(1.1, 1e6, 1e7))  # the seeds' mean
    assert step["by_seed"] == pytest.approx({str(s): change(k, 1e6, 1e7) for s, k in offsets.items()})
    # width 16 against width 8 at equal passes: over the seed both have, seed 0 (16's others are not on 8's side)
    (wide,) = result["paired"]["width"]["ResNet50-2-2-D"]["1000000"]
    assert wide["widths"] == [8, 16] and wide["seeds"] == [0] and "by_seed" not in wide
    assert wide["difference"] == pytest.approx((0.8 - 2.0) * 20.0 * 1e6 ** -0.5)
    md = (out / "scaling.md").read_text()
    assert "| in-prior suite | ResNet50-2-2-D | 16 | 3 (9 runs) | 22 x passes^-0.50 |" in md
    assert ("| ResNet50-2-2-D | 16 | 1,000,000 | 3 | 0.044 (sd 0.014; seed 0: 0.032, seed 1: 0.04, seed 2: 0.06) | "
            "0.022 (sd 0.0072; seed 0: 0.016, seed 1: 0.02, seed 2: 0.03) | 0.00281 |") in md
    assert "; seed by seed " + ", ".join(f"{change(k, 1e6, 1e7):+.3g}" for k in offsets.values()) + " |" in md
    (line,) = predicted_budget(out / "scaling.json", tmp_path / "none.json")
    assert "(in-prior suite)" in line and "at width 8 " in line and "from 4 budgets; its check held" in line
    # several curves' files: a model from the first that has it, a missing file passed over
    written = json.loads((out / "scaling.json").read_text())
    for by_model in written["fits"].values():
        del by_model["ResNet50-2-2-D"]["8"]
    narrower = tmp_path / "width16.json"
    narrower.write_text(json.dumps(written))
    (other,) = predicted_budget([tmp_path / "none.json", narrower, out / "scaling.json"], tmp_path / "none.json")
    assert "at width 16 " in other and "from 3 budgets (9 runs)" in other and str(narrower) in other
    assert predicted_budget([out / "scaling.json", narrower], tmp_path / "none.json") == [line]
    (none,) = predicted_budget([tmp_path / "a.json", tmp_path / "b.json"], tmp_path / "none.json")
    assert none.startswith("predicted passes: no scaling curves yet (") and "b.json" in none


@pytest.mark.parametrize("name", sorted(p.stem for p in (ROOT / "configs" / "sweeps").glob("*.yaml")))
def test_every_shipped_sweep_loads_and_its_variants_check(name, tmp_path):
    from oceanloc.sweep import check_configs, load_sweep
    sweep = load_sweep(name)
    assert set(check_configs(sweep, tmp_path)) == set(sweep.variants)  # each variant's config, checked
    assert not any(tmp_path.iterdir())  # checking writes nothing


def test_paired_rows_pair_each_variant_with_the_first_on_the_same_samples():
    """oceanloc.sweep.paired_rows: a variant's step-1 accuracy and range MAE minus the first variant's
    trained on as many samples, on the same in-prior samples (points of accuracy, km), and a step-2
    model's median read-out minus its argmax; a variant scored on other samples, or trained on another
    budget, is not paired with it."""
    from oceanloc.sweep import paired_rows
    env = [0, 0, 1, 1, 2, 2]

    def row(variant, model, samples=384, **f):
        return {"variant": variant, "model": model, "samples": samples,
                "mismatch": {"factors": {"in-prior": {"env": env, **f}}}}
    rows = [row("a", "ResNet50-1", correct=[1, 0, 1, 0, 1, 0]),
            row("a", "ResNet50-2-2-R", range_mae_km=0.0, error=[1, -1, 2, 2, 0, 0], error_argmax=[1, 1, 3, 3, 1, 1]),
            row("b", "ResNet50-1", correct=[1, 1, 1, 1, 1, 0]),
            row("b", "ResNet50-2-2-R", range_mae_km=0.0, error=[0, 0, 1, -1, 0, 0], error_argmax=[0, 0, 1, 1, 0, 0])]
    got = {(p["variant"], p["model"], p["against"]): p for p in paired_rows(rows)}
    assert got[("b", "ResNet50-1", "a")]["difference"] == pytest.approx(100 * 2 / 6)
    assert got[("b", "ResNet50-2-2-R", "a")]["difference"] == pytest.approx(2 / 6 - 1)
    assert got[("a", "ResNet50-2-2-R", "a, argmax read-out")]["difference"] == pytest.approx(1 - 10 / 6)
    assert got[("b", "ResNet50-2-2-R", "a")]["metric"] == "range_mae_km" and len(got) == 4
    # a longer budget is paired with the first at its own budget (c with d), not with a
    rows += [row("c", "ResNet50-1", samples=768, correct=[0] * 6), row("d", "ResNet50-1", samples=768, correct=[1] * 6)]
    against = {(p["variant"], p["model"]): p["against"] for p in paired_rows(rows) if "argmax" not in p["against"]}
    assert against == {("b", "ResNet50-1"): "a", ("b", "ResNet50-2-2-R"): "a", ("d", "ResNet50-1"): "c"}
    assert next(p for p in paired_rows(rows) if p["variant"] == "d")["difference"] == pytest.approx(100)
    rows[3]["mismatch"]["factors"]["in-prior"]["env"] = [9] * 6
    assert ("b", "ResNet50-2-2-R", "a") not in {(p["variant"], p["model"], p["against"]) for p in paired_rows(rows)}


def test_scaling_fits_one_recipe_of_a_sweep_that_pairs_two(tmp_path):
    """A sweep of two recipes at one width (configs/sweeps/mini-scaling-recipe.yaml) gives two points
    per budget: together they are refused (one width's point reads two metrics), and --variants fits
    either recipe's own law."""
    from oceanloc.scaling import scaling
    runs = tmp_path / "runs"
    (runs / "configs").mkdir(parents=True)
    rows = ["variant,model,steps,samples,seconds,case1,case2,case3,case4"]
    for recipe, a in (("new", 10.0), ("old", 20.0)):
        for b, passes in enumerate((1e5, 1e6, 1e7)):
            (runs / "configs" / f"{recipe}-b{b}.yaml").write_text(f"base: {ROOT / 'configs/train/mini.yaml'}\n")
            rows.append(f"{recipe}-b{b},ResNet50-2-2-R,1,{int(passes)},1.0" + f",{a * passes ** -0.5}" * 4)
    (runs / "sweep.csv").write_text("\n".join(rows) + "\n")
    with pytest.raises(ConfigError, match="reads"):
        scaling(runs, tmp_path / "both")
    for recipe, a in (("new", 10.0), ("old", 20.0)):
        f = scaling(runs, tmp_path / recipe, variants=[f"{recipe}-b{b}" for b in range(3)])["fits"]["cases"]
        assert f["ResNet50-2-2-R"]["16"]["a"] == pytest.approx(a) and f["ResNet50-2-2-R"]["16"]["runs"] == 3


def test_a_validated_variant_chooses_its_checkpoint_on_the_suite_beside_its_twin(tiny_dataset, tmp_path, capsys):
    """`validated:` variants choose their best checkpoint on --validation's in-prior factor. Their twin,
    the same config otherwise, trains the same network step for step (validation draws nothing from
    training's stream), so the pair at equal passes on the scored suite is the choice of checkpoint
    alone. Refused in one line before any work: a validated sweep without --validation, --validation
    on a sweep without validated variants, and the scored suite given as the one to choose on."""
    import hashlib

    import torch

    from datagen.generation.mismatch import write_suite
    from oceanloc.cli import main
    data = tiny_dataset[0]
    subprocess.run([sys.executable, "-m", "datagen", "verify", str(data)], cwd=ROOT, check=True, capture_output=True)
    val, scored = tmp_path / "val", tmp_path / "scored"  # the prior alone: all the pair reads
    write_suite("tiny", val, samples=32, seed=11, factors=("in-prior",), progress=False)
    write_suite("tiny", scored, samples=32, seed=7, factors=("in-prior",), progress=False)
    s = sweep_file(tmp_path, {"env": {}, "suite": {}})
    s.write_text(s.read_text() + "validated: [suite]\n")
    out = tmp_path / "sweep"
    for extra, allowed in (([], "a suite (python -m datagen mismatch) for the variants ['suite']"),
                           (["--validation", str(scored)], "a suite other than --mismatch's")):
        code = main(["sweep", "--sweep", str(s), "--data", str(data), "--out", str(out), "--mismatch", str(scored), *extra])
        lines = capsys.readouterr().err.strip().splitlines()
        assert code == 2 and len(lines) == 1 and lines[0].startswith("error: --validation:") and allowed in lines[0]
        assert not out.exists()
    (tmp_path / "plain").mkdir()
    plain = sweep_file(tmp_path / "plain", {"env": {}})
    assert main(["sweep", "--sweep", str(plain), "--data", str(data), "--out", str(out), "--validation", str(val)]) == 2
    assert "given only to a sweep with `validated:` variants" in capsys.readouterr().err and not out.exists()
    r = sweep_cli("--sweep", s, "--data", data, "--out", out, "--max-steps", 6, "--mismatch", scored, "--validation", val)
    assert r.returncode == 0, r.stderr[-3000:]
    rows = {row["variant"]: row for row in csv.DictReader(open(out / "sweep.csv"))}
    sha = hashlib.sha256((val / "suite.json").read_bytes()).hexdigest()
    assert rows["suite"]["chosen_on"] == sha[:8] and rows["env"]["chosen_on"] == ""
    assert rows["suite"]["best_val_loss"] != rows["env"]["best_val_loss"]  # another set's Eq. 12
    last = [torch.load(out / v / "ResNet50-2-2-R" / "last.ckpt", map_location="cpu", weights_only=False)["state_dict"]
            for v in ("env", "suite")]
    assert last[0].keys() == last[1].keys() and all(torch.equal(last[0][k], last[1][k]) for k in last[0])
    pair = next(p for p in json.loads((out / "paired.json").read_text())["rows"] if p["against"] == "env")
    assert pair["variant"] == "suite" and pair["metric"] == "range_mae_km"
    assert pair["difference"] == pytest.approx(pair["value"] - pair["before"])
