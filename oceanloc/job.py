"""The main job (`python -m oceanloc run`, `make run`): the system in miniature, as typed calls to the
library (embedded defaults: the tiny grid, local Ray, CPU).

    OUT/data/    the dataset: the grid's shards and evaluation sets through Ray (datagen generate), verified
    OUT/runs/    the nine models trained on it (train all) and their bundle, OUT/runs/models.json,
                 calibrated on OUT/calibration (infer calibrate --suite): random environments of the
                 grid's prior at continuous positions (datagen mismatch, factor in-prior, a seed of its own)
    OUT/report/  the paper's evaluations (infer evaluate): metrics.json, README.md, the figures, with the
                 exhaustive matched-field baseline beside the networks; and the mismatch suite
                 (OUT/mismatch, `suite_samples` a factor: infer evaluate --suite mismatch) scored into
                 mismatch.md, mismatch.json and mismatch.png
    OUT/trial/   the synthetic sea trial (infer trial): trial.wav through the front end, the cascade and
                 the MFP baselines (exhaustive; focalized on `focalize` pulses), Figs. 12 and 13

then prints the models, where the report is, and the plan of the paper's grid. Every config is checked
(`prepare_job`) before any work; rerunning resumes every stage (intact shards and finished models are
kept; the report and the trial are remade only when the bundle, the dataset or `focalize` changed:
OUT/*/stamp.json).
"""
from __future__ import annotations

import json
import shutil
import sys
from dataclasses import dataclass
from pathlib import Path

from datagen.common.errors import ConfigError, check_out_dir
from datagen.common.files import sha256_file, write_json
from datagen.common.ray_session import check_address
from datagen.dataset.suite import FACTORS
from datagen.generation.mismatch import PER_ENV, write_suite


@dataclass(frozen=True, eq=False)
class Job:
    """A checked main job: its configs read (each once) and its settings."""
    out: Path
    grid: object  # datagen.problem.grids.Config
    plan: object  # datagen.generation.plan.Plan of the grid printed at the end (the paper's)
    train: object  # train.config.TrainConfig
    address: str | None
    max_steps: int | None
    focalize: int
    suite_samples: int = 64  # per factor of the mismatch suite, and 4x that for the calibration set

    @property
    def data(self) -> Path:
        return self.out / "data"

    @property
    def runs(self) -> Path:
        return self.out / "runs"


def prepare_job(out="out/tiny", grid: str = "tiny", train_config: str = "tiny", plan: str = "paper",
                address: str | None = None, max_steps: int | None = None, focalize: int = 1,
                suite_samples: int = 64) -> Job:
    """Every config and setting checked, nothing done: a bad one raises ConfigError (one line)."""
    from datagen.generation.plan import make_plan
    from datagen.problem.grids import load_config
    from train.config import load_train_config
    if max_steps is not None and max_steps < 1:
        raise ConfigError("--max-steps", max_steps, "an integer >= 1")
    check_out_dir("--out", out)
    check_address(address)
    if focalize < 0:
        raise ConfigError("--focalize", focalize, "an integer >= 0 (pulses)")
    if suite_samples < 1:
        raise ConfigError("--suite-samples", suite_samples, "an integer >= 1 (samples per factor)")
    config, paper = load_config(grid), make_plan(load_config(plan))
    make_plan(config)
    return Job(Path(out), config, paper, load_train_config(train_config), address, max_steps, focalize, suite_samples)


def run_job(job: Job) -> int:
    """Run every stage (each resumes); returns the exit status."""
    from datagen.dataset.verify import verify
    from datagen.generation.generate import generate
    from datagen.generation.plan import report
    from train.fit_all import fit_all
    from train.summary import summary
    generate(job.grid, job.data, address=job.address)
    problems = verify(job.data)
    for path, problem in problems:
        print(f"BAD {path}: {problem}")
    if problems:
        return 1
    print(f"verify: every shard of {job.data} matches its manifest", file=sys.stderr)
    code = fit_all(job.train, job.data, job.runs, max_steps=job.max_steps)
    if code:
        return code
    from infer.calibration import calibrate_bundle, interval_line
    from infer.evaluate import evaluate
    from infer.mismatch import evaluate_suite
    from infer.trial import run_trial
    calibration, mismatch = job.out / "calibration", job.out / "mismatch"
    for folder, samples, seed, factors in ((calibration, 4 * job.suite_samples, CALIBRATION_SEED, ("in-prior",)),
                                           (mismatch, job.suite_samples, MISMATCH_SEED, FACTORS)):
        if not _suite_of(folder, job.grid, samples, seed):
            shutil.rmtree(folder, ignore_errors=True)
            write_suite(job.grid.path, folder, samples, seed, factors)
    stats = calibrate_bundle(job.runs, suite=calibration)
    t = [s["temperature"] for s in stats.values()]
    mass = next(s["interval_mass"] for s in stats.values() if "interval_mass" in s)
    print(f"calibrate: {len(stats)} temperatures fitted on {calibration} (random environments of the grid's prior), "
          f"T {min(t):.2f} to {max(t):.2f}; {interval_line(mass)}", file=sys.stderr)
    stamp = {"bundle": sha256_file(job.runs / "models.json"), "data": sha256_file(job.data / "dataset.json"),
             "focalize": job.focalize}
    if _stale(job.out / "report", stamp):
        evaluate(job.runs, job.data, job.out / "report", baseline="mfp", focalize_n=0)
        evaluate_suite(job.runs, job.data, mismatch, job.out / "report")
        write_json(job.out / "report" / "stamp.json", stamp)
    if _stale(job.out / "trial", stamp):
        run_trial(job.runs, job.out / "trial", baseline="mfp", data=job.data, focalize=job.focalize)
        write_json(job.out / "trial" / "stamp.json", stamp)
    print(summary(job.train, job.data, brief=True))  # the predicted passes in one line: the screen's budget
    print(f"\nmodels: {job.runs / 'models.json'}; loss curves (Fig. 6): {job.runs}/<model>/loss.png")
    print(f"report: {job.out / 'report' / 'README.md'} (metrics.json, fig7_step1.png, fig8_step2.png, "
          f"fig9_spectrum.png, fig10_snr.png, fig13_errors.png); the mismatch suite: "
          f"{job.out / 'report' / 'mismatch.md'} (mismatch.png)")
    print(f"sea trial: {job.out / 'trial' / 'README.md'} (trial.wav, fig12_trial.png, fig13_trial.png)\n")
    print(report(job.plan))
    return 0


CALIBRATION_SEED, MISMATCH_SEED = 1, 2019  # two draws of the prior: temperatures are never fitted on the test


def _suite_of(folder: Path, grid, samples: int, seed: int) -> bool:
    """True when folder holds a whole suite of this grid, size and seed (kept on a rerun)."""
    try:
        meta = json.loads((folder / "suite.json").read_text())
    except (OSError, ValueError):
        return False
    per = PER_ENV[0] * PER_ENV[1]
    return meta.get("config") == str(grid.path) and meta.get("seed") == seed and \
        meta.get("samples_per_factor") == -(-samples // per) * per


def _stale(folder: Path, stamp: dict) -> bool:
    """True when folder must be (re)made: its stamp is not this bundle's, data's and settings'."""
    try:
        if json.loads((folder / "stamp.json").read_text()) == stamp:
            print(f"{folder.name}: up to date for this bundle and data, kept", file=sys.stderr)
            return False
    except (OSError, ValueError):
        pass
    return True
