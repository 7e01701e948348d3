"""A recipe sweep (`python -m oceanloc sweep`): variants of one training config, each model trained
alone and scored on the validation set and on the paper's tests of it, in one table.

A sweep file (configs/sweeps/*.yaml) is data:

    config: mini                       # the training config every variant starts from (a path, or a name in configs/train/)
    models: [ResNet50-2-2-R]           # Table 3 models each variant trains
    common: {schedule: {epochs: {range: 0.1}}}  # overrides every variant shares
    variants:                          # name -> overrides of the training config, key by key
      baseline: {}
      lr-4e-3: {optimizer: {lr: 4.0e-3}}

Each variant's config is written to OUT/configs/<variant>.yaml (`base:` the training config) and
checked, all of them before the first model trains; each model is fitted as `train all` fits it
(train.fit_all.fit_one: here on one rank, else in a process of its own) into OUT/<variant>/, its
wall time measured around that fit (sweeps before 690e8e7 timed a process each, 9 s more a model
on the 2-core EPYC), then scored: best val_loss and its step, the last validation's accuracy and
MAE (the validation environment, what a recipe is chosen on), and infer.evaluate.model_tests on cases 1-4
(what is reported, not chosen on) where the paper tests the model alone. A finished variant's
OUT/<variant>/<model>/sweep.json is kept and not retrained. A sweep of every model of the dataset
makes each variant a whole bundle, and scores its cascade as one more row (model `cascade`, its
passes and time the nine models' together, kept in OUT/<variant>/cascade.json while its nine networks
are the ones it scored): the range MAE over 1-20 km on cases 1-4 (infer.evaluate.cascade_test). Writes OUT/sweep.csv and OUT/sweep.md.

With --mismatch SUITE (`python -m datagen mismatch`) every model is also scored alone on each of the
suite's factors (infer.mismatch.alone_suite: step-1 accuracy, or the range or depth MAE inside its
interval, with intervals; one column per factor; a cascade with infer.mismatch.cascade_suite, the
range over 1-20 km) and the exhaustive search over DATA's replicas on
the same samples, once per sweep, suite and dataset (infer.mismatch.mfp_suite, OUT/mfp-mismatch.json,
which names the dataset by its id): so two sweeps on two datasets (isovelocity and drawn profiles,
say) compare networks and search under the same suite. Scored on a suite, each model of every variant
is also paired against the first variant that trained it on as many samples (equal passes: a change of
recipe, not of budget) on the suite's in-prior samples (the change of its metric, with a 95 % interval
over environments), and each step-2 model's posterior-median read-out against its
own argmax: OUT/paired.json, and a table in OUT/sweep.md.

`validated: [names]` in a sweep file names variants whose best checkpoint is chosen on the in-prior
factor of --validation SUITE (train fit --validation: environments of the prior at continuous
positions) instead of the dataset's validation environment. A variant identical to an earlier one but
for that trains the same network, so the pair at equal passes measures the choice of checkpoint
alone. The suite chosen on is not the one scored on (--mismatch): that would grade a choice on the
samples it was made with.
"""
from __future__ import annotations

import csv
import io
import json
import re
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from datagen.common.config_files import CONFIG_DIR, merge, read_yaml, resolve_config
from datagen.common.errors import ConfigError, check_keys, check_out_dir
from datagen.common.files import write_json, write_text
from datagen.problem.features import same_freqs

SWEEPS = CONFIG_DIR / "sweeps"
NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._-]*$")
RESULT = "sweep.json"
#: a sweep that trains every model of the dataset scores each variant's cascade too: this row, kept in
#: OUT/<variant>/CASCADE_RESULT
CASCADE, CASCADE_RESULT = "cascade", "cascade.json"
#: what a kept row holds beyond the table's columns: per-sample suite scores, the cascade's nine networks
KEPT_ONLY = ("mismatch", "models")


@dataclass(frozen=True)
class Sweep:
    path: Path
    config: Path  # the training config every variant starts from
    models: tuple[str, ...]
    variants: dict  # name -> overrides (common merged in)
    validated: tuple[str, ...] = ()  # variants whose checkpoint is chosen on --validation's suite


def load_sweep(path) -> Sweep:
    """Read and check a sweep file; `path` may be a bare name in configs/sweeps/."""
    from train.config import TRAIN_CONFIGS
    path = resolve_config(path, SWEEPS)
    raw = read_yaml(path)
    check_keys("", raw, ("config", "models", "variants"), ("common", "validated"))
    config = resolve_config(raw["config"], TRAIN_CONFIGS)
    models = raw["models"]
    if not isinstance(models, list) or not models or not all(isinstance(m, str) for m in models):
        raise ConfigError("models", models, "a non-empty list of Table 3 model names")
    common, variants = raw.get("common") or {}, raw["variants"]
    if not isinstance(common, dict):
        raise ConfigError("common", common, "a mapping of training-config overrides")
    if not isinstance(variants, dict) or not variants:
        raise ConfigError("variants", variants, "a non-empty mapping: name -> overrides")
    for name, over in variants.items():
        if not isinstance(name, str) or not NAME.match(name):
            raise ConfigError("variants", name, "names of letters, digits, '.', '_' and '-' (a folder each)")
        if not isinstance(over, dict | None):
            raise ConfigError(f"variants.{name}", over, "a mapping of training-config overrides")
    validated = raw.get("validated") or []
    if not isinstance(validated, list) or not set(validated) <= set(variants):
        raise ConfigError("validated", validated, f"a list of this sweep's variants: {list(variants)}")
    return Sweep(path, config, tuple(models),
                 {name: merge(common, over or {}, deep=True) for name, over in variants.items()}, tuple(validated))


def check_configs(sweep: Sweep, out) -> dict:
    """variant -> (its checked TrainConfig, the text of OUT/configs/<variant>.yaml it names); nothing
    is written (write_configs writes them): each text is checked from a scratch copy, so a bad
    variant leaves no file behind."""
    import dataclasses
    import tempfile

    from train.config import load_train_config
    checked = {}
    with tempfile.TemporaryDirectory() as scratch:
        for name, over in sweep.variants.items():
            text = f"# sweep {sweep.path.name}, variant {name}\n" + yaml.safe_dump(
                {"base": str(sweep.config.resolve()), **over}, sort_keys=False)
            copy = Path(scratch) / f"{name}.yaml"
            copy.write_text(text)
            try:
                cfg = load_train_config(copy)
            except ConfigError as e:
                raise ConfigError(f"variants.{name}.{e.field}" if e.field else f"variants.{name}", e.value, e.allowed) from None
            checked[name] = (dataclasses.replace(cfg, path=Path(out) / "configs" / f"{name}.yaml"), text)
    return checked


def write_configs(checked: dict) -> None:
    """Write each checked variant's config (check_configs) where it is missing or differs."""
    for cfg, text in checked.values():
        if not cfg.path.is_file() or cfg.path.read_text() != text:
            cfg.path.parent.mkdir(parents=True, exist_ok=True)
            write_text(cfg.path, text)


MFP_RESULT = "mfp-mismatch.json"


@dataclass(frozen=True)
class SweepJob:
    """A checked sweep (prepare_sweep): what run_sweep trains and scores."""
    sweep: Sweep
    data: Path
    out: Path
    max_steps: int | None
    mismatch: Path | None
    suite: dict | None  # the suite's header, with mismatch
    dataset: object  # datagen.dataset.dataset.Dataset
    checked: dict  # variant -> (TrainConfig, the text of its config file): check_configs
    runs: dict  # (variant, model) -> train.fit.prepare's run
    validation: Path | None = None  # the suite the sweep's validated variants choose checkpoints on

    def chosen_on(self, variant: str) -> Path | None:
        """The suite a variant chooses its best checkpoint on (None: the dataset's validation environment)."""
        return self.validation if variant in self.sweep.validated else None


def prepare_sweep(sweep: Sweep, data, out, max_steps: int | None = None, only: list[str] | None = None,
                  mismatch=None, validation=None) -> SweepJob:
    """Every check of a sweep, before any work (nothing is written): every variant's models, or
    those of the variants named in `only`, with `mismatch` the suite to score them on, and with
    `validation` the suite its validated variants choose their checkpoints on."""
    from datagen.dataset.dataset import Dataset
    from datagen.dataset.suite import read_suite
    from train.fit import prepare
    check_out_dir("--out", out)
    ds = Dataset(data)
    suite = read_suite(mismatch, "--mismatch")[0] if mismatch else None
    if suite is not None and not same_freqs(suite["freqs_hz"], ds.freqs_hz):
        raise ConfigError("--mismatch", str(mismatch), f"a suite at the dataset's {len(ds.freqs_hz)} frequencies")
    names = [m["name"] for m in ds.info["models"]]
    unknown = [m for m in sweep.models if m not in names]
    if unknown:
        raise ConfigError("models", unknown, f"names of this dataset's models: {names}")
    unknown = sorted(set(only or []) - set(sweep.variants))
    if unknown:
        raise ConfigError("--variants", unknown, f"variants of {sweep.path.name}: {list(sweep.variants)}")
    if sweep.validated and validation is None:
        raise ConfigError("--validation", None, f"a suite (python -m datagen mismatch) for the variants {list(sweep.validated)} "
                          "to choose their checkpoints on")
    if validation is not None and not sweep.validated:
        raise ConfigError("--validation", str(validation), "given only to a sweep with `validated:` variants")
    if validation is not None and suite is not None and suite_id(read_suite(validation, "--validation")[0]) == suite_id(suite):
        raise ConfigError("--validation", str(validation), "a suite other than --mismatch's (checkpoints chosen on the "
                          "samples they are scored on)")
    checked = {v: c for v, c in check_configs(sweep, out).items() if not only or v in only}
    job = SweepJob(sweep, Path(data), Path(out), max_steps, Path(mismatch) if mismatch else None, suite, ds,
                   checked, {}, Path(validation) if validation is not None else None)
    job.runs.update({(v, m): prepare(cfg, m, data, Path(out) / v, None, max_steps, validation=job.chosen_on(v))
                     for v, (cfg, _) in checked.items() for m in sweep.models})
    return job


def run_sweep(job: SweepJob) -> list[dict]:
    """Train and score every model of a prepared sweep (those not finished already), and with a suite
    score them and the search on it; returns the table's rows."""
    from train.fit_all import fit_one, ranks_of, where
    data, out, suite, runs = job.data, job.out, job.suite, job.runs
    write_configs(job.checked)  # every check passed: the first thing written
    rows = []
    for i, ((variant, model), run) in enumerate(runs.items()):
        result = result_path(out, variant, model)
        if result.is_file():
            print(f"sweep: {i + 1}/{len(runs)} {variant} {model}: finished, kept", file=sys.stderr, flush=True)
        else:
            print(f"sweep: {i + 1}/{len(runs)} {variant} {model}: {run['steps']} steps, {where(ranks_of(run))}",
                  file=sys.stderr, flush=True)
            t0 = time.perf_counter()
            code = fit_one(job.checked[variant][0], model, data, out / variant, None, job.max_steps, ranks=ranks_of(run),
                           validation=job.chosen_on(variant))
            if code:
                print(f"sweep: {variant} {model} failed (exit {code}); rerun to resume it", file=sys.stderr)
                raise SystemExit(code)
            write_json(result, score(run, out / variant, model, job.dataset, time.perf_counter() - t0))
        from infer.mismatch import alone_suite
        row = with_suite(result, suite, lambda variant=variant, model=model: alone_suite(out / variant, model, job.mismatch))
        rows.append({"variant": variant, **row})
    if {m["name"] for m in job.dataset.info["models"]} <= set(job.sweep.models):  # each variant a whole bundle
        from infer.mismatch import cascade_suite
        for variant in job.checked:
            result, mine = result_path(out, variant, CASCADE), [r for r in rows if r["variant"] == variant]
            if not cascade_kept(result, mine):
                write_json(result, cascade_row(mine, out / variant, job.dataset))
            row = with_suite(result, suite, lambda variant=variant: cascade_suite(out / variant, job.mismatch))
            rows.append({"variant": variant, **row})
    if suite is not None:
        from datagen.dataset.manifest import dataset_id
        mfp, key = out / MFP_RESULT, {"suite": suite_id(suite), "dataset": dataset_id(data)}
        # kept only for the same suite and the same replicas: a rerun on other data searches again
        if not mfp.is_file() or {k: json.loads(mfp.read_text()).get(k) for k in key} != key:
            from infer.mismatch import mfp_suite
            write_json(mfp, {**key, "data": str(data), **mfp_suite(data, job.mismatch)})
    write_table(rows, out)
    if suite is not None:
        write_paired(paired_rows(rows), out)
    return rows


#: the suite factor runs are paired on: the training prior itself
PAIRED_FACTOR = "in-prior"


def sample_scores(scores: dict, key: str = "error") -> np.ndarray:
    """A suite factor's scores sample by sample (infer.mismatch.alone_suite's): 100 x correct for step 1
    (points of accuracy), else the absolute error (km or m) of `key` (error, or error_argmax)."""
    if "correct" in scores:
        return 100.0 * np.asarray(scores["correct"], float)
    return np.abs(np.asarray(scores[key], float))


def paired_rows(rows: list[dict]) -> list[dict]:
    """Each (variant, model) against the first variant's same model trained on as many samples (a
    comparison at equal passes), on the in-prior samples, and each
    step-2 model's median read-out against its argmax, as infer.evaluate.paired_difference gives them."""
    from infer.evaluate import paired_difference
    scored = [r for r in rows if PAIRED_FACTOR in r.get("mismatch", {}).get("factors", {})
              and "env" in r["mismatch"]["factors"][PAIRED_FACTOR]]
    out = []
    for r in scored:
        f = r["mismatch"]["factors"][PAIRED_FACTOR]
        metric = "step1_accuracy_points" if "correct" in f else next(k for k in f if k.endswith(("_km", "_m")))
        base = next(b for b in scored if b["model"] == r["model"] and b.get("samples") == r.get("samples"))
        if base is not r:
            g = base["mismatch"]["factors"][PAIRED_FACTOR]
            if g["env"] == f["env"]:
                out.append({"model": r["model"], "variant": r["variant"], "against": base["variant"], "metric": metric,
                            "value": float(sample_scores(f).mean()), "before": float(sample_scores(g).mean()),
                            **paired_difference(sample_scores(f), sample_scores(g), f["env"])})
        if "error_argmax" in f:
            out.append({"model": r["model"], "variant": r["variant"], "against": f"{r['variant']}, argmax read-out",
                        "metric": metric, "value": float(sample_scores(f).mean()),
                        "before": float(sample_scores(f, "error_argmax").mean()),
                        **paired_difference(sample_scores(f), sample_scores(f, "error_argmax"), f["env"])})
    return out


def write_paired(paired: list[dict], out) -> None:
    """OUT/paired.json and the paired table below sweep.md's."""
    write_json(Path(out) / "paired.json", {"factor": PAIRED_FACTOR, "rows": paired})
    md = [f"\nPaired on the suite's {PAIRED_FACTOR} samples (difference: this row minus `against`; "
          "95 % interval over environments):\n", "| model | variant | against | metric | value | against's | "
          "difference (95 %) |", "|---|---|---|---|---|---|---|"]
    md += [f"| {p['model']} | {p['variant']} | {p['against']} | {p['metric']} | {p['value']:.4g} | {p['before']:.4g} | "
           f"{p['difference']:+.3g} ({p['ci95'][0]:+.3g} to {p['ci95'][1]:+.3g}) |" for p in paired]
    path = Path(out) / "sweep.md"
    write_text(path, path.read_text() + "\n".join(md) + "\n")


def result_path(out, variant: str, model: str) -> Path:
    """Where a variant's row for a model, or for its cascade (CASCADE), is kept."""
    return Path(out) / variant / (CASCADE_RESULT if model == CASCADE else f"{model}/{RESULT}")


def with_suite(result: Path, suite: dict | None, scores) -> dict:
    """A kept row, scored on the suite (scores(): its factors' scores) where it was not on this one."""
    row = json.loads(result.read_text())
    if suite is not None and row.get("mismatch", {}).get("suite") != suite_id(suite):
        row["mismatch"] = {"suite": suite_id(suite), "factors": scores()}
        write_json(result, row)
    return row


def cascade_of(rows: list[dict]) -> dict:
    """Which nine networks a cascade row scored: each model's steps and best val_loss. A model retrained
    since (its result removed after a fix, say) reads another val_loss even at the same steps; one
    retrained to the same network (the same seed and CPU) reads the same, and its cascade stands."""
    return {r["model"]: [r["steps"], r["best_val_loss"]] for r in rows}


def cascade_kept(result: Path, rows: list[dict]) -> bool:
    """Whether a variant's kept cascade row scored the models of these rows."""
    return result.is_file() and json.loads(result.read_text()).get("models") == cascade_of(rows)


def cascade_row(rows: list[dict], bundle: Path, ds) -> dict:
    """The cascade of a variant that trained every model (its rows): their passes and fit times
    together, and on each of the paper's cases the cascade's range MAE over 1-20 km at 12 m
    (infer.evaluate.cascade_tests: the mini's fourth target)."""
    from infer.evaluate import cascade_tests
    from infer.paper import CASES
    tests = cascade_tests(bundle, ds, CASES)
    return {"model": CASCADE, "steps": sum(r["steps"] for r in rows), "batch_size": rows[0]["batch_size"],
            "samples": sum(r["samples"] for r in rows), "seconds": round(sum(r["seconds"] for r in rows), 1),
            "test": "range_mae_km", **{c: tests[c]["range_mae_km"] for c in CASES}, "models": cascade_of(rows)}


def suite_id(suite: dict) -> dict:
    """What names a suite's samples: its seed and every factor's sha256."""
    return {"seed": suite["seed"], "sha256": {k: v["sha256"] for k, v in suite["factors"].items()}}


def headline(scores: dict, test: str = "") -> float | str:
    """A factor's one number for the table: the row's own test figure (the cascade's range MAE among its
    scores), else the first accuracy (%) or MAE (km, m); '' with no sample."""
    if test in scores:
        return scores[test]
    return next((v for k, v in scores.items() if k.endswith(("_percent", "_km", "_m"))), "")


def score(run: dict, bundle: Path, model: str, ds, seconds: float) -> dict:
    """One trained model's row: its schedule and time, validation metrics, and the paper's tests of it
    (of a model the paper tests alone; the other step-2 models are tested in their variant's cascade)."""
    from infer.evaluate import model_tests, tested_alone
    from infer.paper import CASES
    from train.bundle import finished, spec_of
    from train.plots import read_metrics
    entry, metrics = finished(bundle, model), read_metrics(bundle / model)
    last = {k: float(v[-1]) for k, (_, v) in metrics.items() if k.startswith("val_")}
    tested = {}
    if tested_alone(spec_of(entry)):
        tests = model_tests(bundle, model, ds, CASES)
        key = next(k for k in tests[CASES[0]] if k.endswith(("_percent", "_km", "_m")) and not isinstance(tests[CASES[0]][k], dict))
        tested = {"test": key, **{c: tests[c][key] for c in CASES}}
    return {"model": model, "steps": entry["steps"], "batch_size": entry["batch_size"],
            "samples": entry["steps"] * entry["batch_size"],
            "epochs": entry["steps"] * entry["batch_size"] / run["samples"], "seconds": round(seconds, 1),
            "best_val_loss": entry["best"]["val_loss"], "best_step": entry["best"]["step"],
            # what best_val_loss is over where it is not the validation environment: the suite's sha256, begun
            **({"chosen_on": entry["validation_suite"][:8]} if "validation_suite" in entry else {}),
            **{f"last_{k}": v for k, v in sorted(last.items())}, **tested}


def write_table(rows: list[dict], out) -> None:
    """OUT/sweep.csv (every column) and OUT/sweep.md (the table to read); a model's mismatch scores
    are one column per factor (mm:<factor>), its per-sample results only in its sweep.json."""
    rows = [{**{k: v for k, v in r.items() if k not in KEPT_ONLY},
             **{f"mm:{f}": headline(v, r.get("test", "")) for f, v in r.get("mismatch", {}).get("factors", {}).items()}}
            for r in rows]
    cols = list(dict.fromkeys(k for r in rows for k in r))
    buf = io.StringIO()
    w = csv.DictWriter(buf, cols)
    w.writeheader()
    w.writerows(rows)
    write_text(Path(out) / "sweep.csv", buf.getvalue())
    fmt = lambda v: f"{v:.4g}" if isinstance(v, float) else str(v)  # noqa: E731
    md = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    md += ["| " + " | ".join(fmt(r.get(c, "")) for c in cols) + " |" for r in rows]
    write_text(Path(out) / "sweep.md", "\n".join(md) + "\n")
