"""Scaling curves (`python -m oceanloc scaling`): from a sweep of widths x budgets (oceanloc.sweep,
configs/sweeps/mini-scaling.yaml), each model's test metric against the sample passes it trained
for, one power law per width, and the passes each law predicts for the paper's numbers.

The metric is what the paper reports for the model, in two views (VIEWS): the mean over cases 1-4,
and the in-prior factor of a mismatch suite where the sweep was scored on one (--mismatch). ResNet50-1's step-1
error (100 - accuracy, %), ResNet50-2-2-R's range MAE (km) and ResNet50-2-2-D's depth MAE (m); and
where a sweep trained all nine models, the cascade's range MAE over 1-20 km (km) against their
passes together, read at the mini's 0.5 km only (the paper reports no cascade figure). Per
width, a least-squares line in log-log, metric = a * passes^-b, over that width's budgets (each one
point, the mean over the seeds it was trained from, however many); the passes it predicts for the paper's
best numbers (97.9 % step-1 accuracy, i.e. a 2.1 % error, 0.08 km and 0.2 m: Figs. 7 and 8, cases
1-2, case 1 and cases 2-3), reached here by the mean of the four cases, are (a / target)^(1/b). A width with fewer
than two budgets, or whose metric does not fall with passes (b <= 0), gets no prediction.

Two points fix a line and test nothing, so where a width has three budgets or more the fit is also
checked the way it is used, by extrapolation: the law through every budget but the largest
predicts the largest's metric, beside what it measured (`holdout`), and the residuals' rms in log
is given. Extrapolating a power law by orders of magnitude stays a rough guide, and says so where
it is printed.

Runs come from sweep directories and from scaling.csv files written before (so budgets trained in
another session join the fit). A point given twice (one model, width, passes and seed) must read the
same metric: the seed (loader.seed) fixes the weights and the data order, so a rerun on the same
CPU family reproduces its metric, and `reproduced` lists the points that did. A budget trained from
several seeds enters its law as the seeds' mean, and `seeds` gives their spread: the part of a
point's error that one trained network hides (the suite's intervals are over its environments). A model's runs must all be scored on one suite, the samples
its curves and pairs compare; two models may be scored on two (`suites` names each model's).

Where runs were scored on a suite sample by sample, the changes the points alone cannot tell apart
from the suite's sampling are paired on the same samples (`paired`: each width's largest budget
against the one before, each width against the next narrower at equal passes).

Writes OUT/scaling.csv (every run), OUT/scaling.json (each view's fits and predictions, the paired
changes), OUT/scaling.md (the runs, the laws and the changes, to read) and OUT/scaling.png (a row
per view).
"""
from __future__ import annotations

import csv
import io
import itertools
import json
from pathlib import Path

import numpy as np

from datagen.common.errors import ConfigError, check_out_dir
from datagen.common.files import write_json, write_text
from oceanloc.sweep import CASCADE, result_path, sample_scores

#: what is fitted of each model's test figure (step-1 accuracy %, range MAE km, depth MAE m): an error
#: that falls; the step-2 models of the
#: 5-10 km interval, the one the paper's Fig. 8 reports; and the cascade of a sweep of all nine
#: models (oceanloc.sweep.CASCADE): its range MAE over 1-20 km against the nine models' passes together
METRIC = {"ResNet50-1": ("step-1 error % (100 - accuracy)", lambda acc: 100.0 - acc),
          "ResNet50-2-2-R": ("range MAE km", lambda mae: mae),
          "ResNet50-2-2-D": ("depth MAE m", lambda mae: mae),
          CASCADE: ("cascade range MAE km, 1-20 km", lambda mae: mae)}
MAE_KEY = {"ResNet50-2-2-R": "range_mae_km", "ResNet50-2-2-D": "depth_mae_m",  # the suite scores of the step-2 models
           CASCADE: "range_mae_km"}  # and of the cascade


def schedule_passes(grid: str = "paper", train: str = "paper") -> dict:
    """A schedule in sample passes per model: the training config's epochs x the grid's samples per
    epoch (datagen.generation.plan), as train summary counts them; the cascade's, its nine models'
    together. The paper's by default; ("mini", "mini") is make mini's."""
    from datagen.generation.plan import make_plan
    from datagen.problem.grids import load_config
    from train.config import load_train_config
    plan, cfg = make_plan(load_config(grid)), load_train_config(train)
    every = {m.name: cfg.epochs[m.task] * plan.samples(m) for m in plan.config.models}
    return {**{m: p for m, p in every.items() if m in METRIC}, CASCADE: sum(every.values())}


BEST = "the paper's best case"  # what `predicted_passes`, the plot and train summary read
MINI = "the mini's target"  # the one target of a figure the paper has not (the cascade's)


def targets() -> dict:
    """model -> {target: metric} the laws are read at: the paper's best case (Figs. 7 and 8: 97.9 %
    on cases 1 and 2, 0.08 km on case 1, 0.2 m on cases 2 and 3), its mean over the four cases, and
    the mini reproduction's own targets (95 % step-1 accuracy, 0.3 km, 2 m, and the cascade's 0.5 km
    over 1-20 km, which the paper does not report: docs/results/mini.md)."""
    from infer.paper import PAPER
    acc = PAPER["step1_accuracy_percent"]
    out = {"ResNet50-1": {BEST: 100.0 - max(acc.values()), "the paper's four-case mean": 100.0 - np.mean(list(acc.values())),
                          MINI: 100.0 - 95.0}}
    for model, mini in (("ResNet50-2-2-R", 0.3), ("ResNet50-2-2-D", 2.0)):
        mae = PAPER[MAE_KEY[model]]
        out[model] = {BEST: min(mae.values()), "the paper's four-case mean": float(np.mean(list(mae.values()))),
                      MINI: mini}
    out[CASCADE] = {MINI: 0.5}
    return out


def passes_to(a: float, b: float, target: float) -> float | None:
    """The passes at which metric = a * passes^-b reaches target; None where it never does or only
    beyond a float's range (computed in logs: a law that barely falls overflows)."""
    log_p = np.log(a / target) / b if b > 0 else np.inf
    return float(np.exp(log_p)) if log_p < 700 else None


#: the two views of a model's metric: the paper's cases (what its targets are defined on: four
#: environments, so a budget's figure moves with how training happened to treat one of them) and
#: the in-prior factor of the suite the sweep was scored on (--mismatch: thousands of samples from
#: environments drawn across the training prior, with 95 % intervals over environments)
VIEWS = {"in_prior": "in-prior suite", "cases": "mean of cases 1-4"}  # the one to read first
SUITE_FACTOR = "in-prior"
#: `suite`: the start of the in-prior factor's sha256, so runs scored on two suites are not fitted as one
COLUMNS = ("variant", "model", "width", "seed", "passes", "seconds", "cases", "in_prior", "in_prior_lo", "in_prior_hi",
           "suite")
SCORES = COLUMNS[-4:]  # what a scored sweep adds to a run
#: the columns of a scaling.csv written before runs had seeds: every run of it trained from seed 0
#: (loader.seed's default, which no sweep before mini-scaling-seeds.yaml changed)
UNSEEDED = tuple(c for c in COLUMNS if c != "seed")


def suite_key(suite: dict) -> str:
    """What names the in-prior samples of a suite (oceanloc.sweep.suite_id's, as a sweep recorded it)."""
    return suite["sha256"][SUITE_FACTOR][:16]


def suite_metric(model: str, scores: dict) -> tuple[float, float, float]:
    """(metric, lo, hi) of a model on a suite factor (infer.mismatch.alone_suite's scores), as the
    metric is fitted: ResNet50-1's error % (so its interval flips), the range MAE km or the depth MAE m."""
    f = METRIC[model][1]
    if model == "ResNet50-1":
        lo, hi = scores["step1_accuracy_ci95"]
        return f(scores["step1_accuracy_percent"]), f(hi), f(lo)
    key = MAE_KEY[model]
    return scores[key], *scores[f"{key}_ci95"]


def read_sweep(runs, variants=None) -> list[dict]:
    """One row per trained (variant, model) of a sweep directory (of the `variants` named, if given):
    width (from the variant's written config), passes, the cases' metric, and the in-prior suite's
    where the sweep was scored on one."""
    from infer.paper import CASES
    from train.config import load_train_config
    path = Path(runs) / "sweep.csv"
    if not path.is_file():
        raise ConfigError("--runs", str(runs), "a sweep directory with sweep.csv (python -m oceanloc sweep) "
                                               "or a scaling.csv (python -m oceanloc scaling)")
    rows = []
    with open(path) as f:
        table = list(csv.DictReader(f))
    for r in table:
        if r["model"] not in METRIC or (variants is not None and r["variant"] not in variants):
            continue
        cfg = load_train_config(Path(runs) / "configs" / f"{r['variant']}.yaml")
        cases = METRIC[r["model"]][1](np.mean([float(r[c]) for c in CASES]))
        prior, scores = (None,) * 4, None
        if r.get(f"mm:{SUITE_FACTOR}"):  # scored on a suite: its intervals are in the model's own result
            scored = json.loads(result_path(runs, r["variant"], r["model"]).read_text())["mismatch"]
            scores = scored["factors"][SUITE_FACTOR]
            prior = (*suite_metric(r["model"], scores), suite_key(scored["suite"]))
        rows.append({"variant": r["variant"], "model": r["model"], "width": cfg.width, "seed": cfg.seed,
                     "passes": int(r["samples"]),
                     "seconds": float(r["seconds"]), "cases": float(cases),
                     **dict(zip(SCORES, prior)), "per_sample": per_sample(r["model"], scores, prior[-1])})
    return rows


def per_sample(model: str, scores: dict | None, suite: str | None) -> dict | None:
    """A suite-scored run's metric sample by sample, as it is fitted (ResNet50-1's error in points,
    a step-2 model's absolute error in km or m), with each sample's environment and the suite they
    come from: what pairs two runs."""
    if not scores or "env" not in scores:
        return None
    v = sample_scores(scores)
    return {"metric": METRIC[model][1](v) if model == "ResNet50-1" else v, "env": list(scores["env"]), "suite": suite}


def paired(larger: list[dict], smaller: list[dict]) -> dict | None:
    """larger's in-prior metric minus smaller's on the same suite samples, over the seeds both points
    were trained from and scored sample by sample on (`seeds`; each point's runs of them averaged
    sample by sample, so a seed's own network is on both sides), with its 95 % interval over
    environments (< 0: the larger point, in budget or width, is better), and with two seeds or more
    the change seed by seed (`by_seed`: the spread the environments' interval does not hold); None
    where no seed is shared so, or the two were scored on different samples (a suite of another seed
    has the same environment labels, so its name is compared too)."""
    from infer.evaluate import paired_difference
    scored = lambda runs: {r["seed"]: r["per_sample"] for r in runs if r.get("per_sample")}
    a, b = scored(larger), scored(smaller)
    seeds = sorted(set(a) & set(b))
    first = a[seeds[0]] if seeds else None
    if not seeds or any(x[k]["suite"] != first["suite"] or x[k]["env"] != first["env"] for x in (a, b) for k in seeds):
        return None
    mean = lambda x: np.mean([x[k]["metric"] for k in seeds], axis=0)
    out = {**paired_difference(mean(a), mean(b), first["env"]), "seeds": seeds}
    if len(seeds) > 1:
        out["by_seed"] = {str(k): float(np.mean(a[k]["metric"] - b[k]["metric"])) for k in seeds}
    return out


def points(rows: list[dict], model: str) -> dict:
    """width -> passes -> the runs of that point (one a seed), in ascending order of each."""
    out = {}
    for r in sorted((r for r in rows if r["model"] == model), key=lambda r: (r["width"], r["passes"], r["seed"])):
        out.setdefault(r["width"], {}).setdefault(r["passes"], []).append(r)
    return out


def steps(rows: list[dict]) -> dict:
    """The in-prior metric's paired changes that the laws' points alone cannot tell apart from the
    suite's sampling: `budget`, model -> width -> the largest budget against the one before (did
    the last budget still buy anything?); `width`, model -> passes -> each width against the next
    narrower one at the same passes."""
    out = {"budget": {}, "width": {}}
    for model in sorted({r["model"] for r in rows}):
        # the pairs are chosen among every point, scored or not: a largest budget known only from a
        # scaling.csv leaves its width without a last step rather than moving the step down a budget
        mine = points(rows, model)
        for width, by_passes in mine.items():
            budgets = list(by_passes)
            if len(budgets) >= 2 and (d := paired(by_passes[budgets[-1]], by_passes[budgets[-2]])):
                out["budget"].setdefault(model, {})[str(width)] = {"passes": budgets[-2:], **d}
        for passes in sorted({p for by_passes in mine.values() for p in by_passes}):
            widths = [w for w in mine if passes in mine[w]]
            for narrower, wider in itertools.pairwise(widths):
                if d := paired(mine[wider][passes], mine[narrower][passes]):
                    out["width"].setdefault(model, {}).setdefault(str(passes), []).append(
                        {"widths": [narrower, wider], **d})
    return out


def seed_spread(rows: list[dict]) -> dict:
    """model -> width -> passes -> {seeds, and per view `values` (seed -> metric), their mean and
    sample standard deviation (sd), and on the suite `se`, one run's standard error over the suite's
    environments (its 95 % interval's half-width / 1.96, the mean over the seeds: what one run's
    interval holds, beside the sd it does not)}, for every point trained from more than one seed."""
    out = {}
    for model in sorted({r["model"] for r in rows}):
        for width, by_passes in points(rows, model).items():
            for passes, runs in by_passes.items():
                if len(runs) < 2:
                    continue
                entry = {"seeds": [r["seed"] for r in runs]}
                for view in VIEWS:
                    v = {str(r["seed"]): r[view] for r in runs if r[view] is not None}
                    if len(v) >= 2:
                        entry[view] = {"values": v, "mean": float(np.mean(list(v.values()))),
                                       "sd": float(np.std(list(v.values()), ddof=1))}
                if "in_prior" in entry:
                    entry["in_prior"]["se"] = float(np.mean([(r["in_prior_hi"] - r["in_prior_lo"]) / 2 / 1.96
                                                             for r in runs if r["in_prior"] is not None]))
                out.setdefault(model, {}).setdefault(str(width), {})[str(passes)] = entry
    return out


def read_table(path) -> list[dict]:
    """The rows of a scaling.csv this command wrote before (in-prior cells empty where not scored)."""
    with open(path) as f:
        reader = csv.DictReader(f)
        if tuple(reader.fieldnames or ()) not in (COLUMNS, UNSEEDED):
            raise ConfigError("--runs", str(path), f"a scaling.csv with the columns {','.join(COLUMNS)}")
        rows = list(reader)
    bad = [r for r in rows if r["model"] not in METRIC]
    if bad:
        raise ConfigError("--runs", f"{path}: model {bad[0]['model']}", f"runs of {sorted(METRIC)}")
    number = lambda v: float(v) if v else None
    return [{"variant": r["variant"], "model": r["model"], "width": int(r["width"]), "seed": int(r.get("seed", 0)),
             "passes": int(r["passes"]),
             "seconds": float(r["seconds"]), "cases": float(r["cases"]),
             **{c: number(r[c]) for c in SCORES[:-1]}, "suite": r["suite"] or None, "per_sample": None} for r in rows]


def read_runs(sources, variants=None) -> tuple[list[dict], list[dict]]:
    """The runs of every source (a sweep directory, of its `variants` if given, or a scaling.csv), each
    point once, and the points that more than one source gave (with the same metrics, else refused)."""
    sources = [sources] if isinstance(sources, str | Path) else list(sources)
    rows, seen, reproduced = [], {}, []
    for source in sources:
        for r in (read_table(source) if Path(source).is_file() else read_sweep(source, variants)):
            key = (r["model"], r["width"], r["passes"], r["seed"])
            if key not in seen:
                seen[key] = r
                rows.append(r)
                continue
            first = seen[key]
            if first["suite"] and r["suite"] and first["suite"] != r["suite"]:
                raise ConfigError("--runs", f"{r['model']} width {r['width']} at {r['passes']} passes from seed {r['seed']} scored on "
                                  f"suites {first['suite']} and {r['suite']}",
                                  "runs scored on one suite (the in-prior figures of two suites are not one curve)")
            both = [v for v in VIEWS if first[v] is not None and r[v] is not None]
            if all(np.isclose(first[v], r[v], rtol=1e-9, atol=0) for v in both):
                reproduced.append({"model": r["model"], "width": r["width"], "passes": r["passes"], "seed": r["seed"],
                                   **{v: r[v] for v in both}})
                for c in (*SCORES, "per_sample"):  # a rerun may add the suite's scores
                    first[c] = first[c] if first[c] is not None else r[c]
                continue
            v = next(v for v in both if not np.isclose(first[v], r[v], rtol=1e-9, atol=0))
            raise ConfigError("--runs", f"{r['model']} width {r['width']} at {r['passes']} passes from seed {r['seed']} "
                              f"reads {first[v]:.6g} and {r[v]:.6g} ({VIEWS[v]})",
                              "one run per model, width, passes and seed, or reruns that reproduce it")
    if not rows:
        raise ConfigError("--runs", [str(s) for s in sources], f"runs of {sorted(METRIC)}")
    for model, suites in suites_of(rows).items():
        if len(suites) > 1:
            raise ConfigError("--runs", f"{model}'s runs scored on {len(suites)} suites ({', '.join(suites)})",
                              "a model's runs scored on one suite (the in-prior figures of two suites are not one curve)")
    return rows, reproduced


def suites_of(rows: list[dict]) -> dict:
    """model -> the suites its runs were scored on (each model's curves and pairs compare one)."""
    return {m: sorted({r["suite"] for r in rows if r["model"] == m and r["suite"]}) for m in sorted({r["model"] for r in rows})}


def power_law(pts) -> tuple[float, float]:
    """(a, b) of metric = a * passes^-b, least squares in log-log."""
    slope, icpt = np.polyfit(np.log([p for p, _ in pts]), np.log([m for _, m in pts]), 1)
    return float(np.exp(icpt)), float(-slope)


def fit(rows: list[dict], view: str = "cases") -> dict:
    """model -> width -> {runs, budgets, target, a, b, predicted_passes (at the paper's best case),
    predictions (at every target), and with three budgets or more log_rms and holdout}, on one view
    of the metric (VIEWS), each budget's runs (its seeds) entering as their mean; rows without the
    view are left out."""
    goals, fits = targets(), {}
    rows = [r for r in rows if r[view] is not None]
    for model in sorted({r["model"] for r in rows}):
        for width, by_passes in points(rows, model).items():
            pts = [(p, float(np.mean([r[view] for r in runs]))) for p, runs in by_passes.items()]
            entry = {"runs": sum(map(len, by_passes.values())), "budgets": len(pts), "target": goals[model].get(BEST)}
            if len(pts) >= 2 and all(m > 0 for _, m in pts):
                a, b = power_law(pts)
                predictions = {name: passes_to(a, b, t) for name, t in goals[model].items()}
                entry.update(a=a, b=b, predicted_passes=predictions.get(BEST), predictions=predictions)
                if len(pts) >= 3:
                    resid = np.log([m for _, m in pts]) - np.log([a * p ** -b for p, _ in pts])
                    (last, measured), rest = pts[-1], [q for q in pts if q[0] < pts[-1][0]]
                    ha, hb = power_law(rest)
                    predicted = ha * last ** -hb
                    entry.update(log_rms=float(np.sqrt(np.mean(resid ** 2))),
                                 holdout={"passes": last, "fitted_up_to": rest[-1][0], "a": ha, "b": hb,
                                          "predicted": predicted, "measured": measured,
                                          "ratio": measured / predicted})
            fits.setdefault(model, {})[str(width)] = entry
    return fits


def plot(rows: list[dict], fits: dict, mfp: dict | None, path: Path) -> None:
    """One column per model, one row per view that has fits: the runs, each width's law out to the
    paper's number, the law without the largest budget (the check), the paper's number and schedule;
    on the suite, the runs' 95 % intervals and the exhaustive search's figure on the same samples."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    goals, schedule = targets(), schedule_passes()
    views = [v for v in VIEWS if fits.get(v)]
    models = sorted({m for v in views for m in fits[v]})
    fig, axes = plt.subplots(len(views), len(models), figsize=(5.2 * len(models), 3.8 * len(views)), dpi=150,
                             squeeze=False)
    for row, view in zip(axes, views):
        for ax, model in zip(row, models):
            by_width = fits[view].get(model, {})
            goal = BEST if BEST in goals[model] else MINI  # the line drawn, and where each law is drawn out to
            for i, (width, f) in enumerate(sorted(by_width.items(), key=lambda kv: int(kv[0]))):
                runs = sorted((r for r in rows if r["model"] == model and r["width"] == int(width)
                               and r[view] is not None), key=lambda r: r["passes"])
                x, y = np.array([r["passes"] for r in runs]), np.array([r[view] for r in runs])
                color = f"C{i}"
                if view == "in_prior":
                    # a bootstrap interval need not hold its point: clipped, as errorbar refuses a negative length
                    err = np.clip([[r[view] - r["in_prior_lo"], r["in_prior_hi"] - r[view]] for r in runs], 0, None).T
                    ax.errorbar(x, y, yerr=err, fmt="o", ms=4, capsize=2, color=color, label=f"width {width} (95 %)")
                else:
                    ax.loglog(x, y, "o", color=color, label=f"width {width}")
                if "b" in f:
                    end = f["predictions"].get(goal) or x[-1]
                    xs = np.logspace(np.log10(x[0]), np.log10(max(end, x[-1])), 50)
                    ax.loglog(xs, f["a"] * xs ** -f["b"], "-", color=color, lw=1,
                              label=f"fit: {f['a']:.3g} x passes^{-f['b']:.2f}")
                if "holdout" in f:  # the check: the law without the largest budget, out to it
                    h = f["holdout"]
                    xs = np.logspace(np.log10(x[0]), np.log10(h["passes"]), 30)
                    ax.loglog(xs, h["a"] * xs ** -h["b"], "--", color=color, lw=0.8,
                              label=f"without the largest: {h['predicted']:.3g} predicted, {h['measured']:.3g} measured")
            if view == "in_prior" and mfp and model in mfp:
                ax.axhline(mfp[model], color="C3", ls="-.", lw=1,
                           label=f"exhaustive MFP, same samples: {mfp[model]:.3g}")
            ax.axhline(goals[model][goal], color="k", ls="--", lw=1,
                       label=f"{'paper' if goal == BEST else 'mini target'}: {goals[model][goal]:.3g}")
            ax.axvline(schedule[model], color="gray", ls=":", lw=1, label="paper's schedule")
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_xlabel("sample passes")
            ax.set_ylabel(f"{METRIC[model][0]}, {VIEWS[view]}")
            ax.set_title(f"{model}: {VIEWS[view]}")
            ax.grid(alpha=0.3, which="both")
            ax.legend(fontsize=6, loc="lower left", framealpha=0.5)  # the points fall from the upper left
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def markdown(rows: list[dict], fits: dict, mfp: dict | None, changes: dict, suites: dict, spread: dict) -> str:
    """OUT/scaling.md: the runs, and each view's laws with their checks."""
    fmt = lambda v: "" if v is None else f"{v:.3g}"
    lines = ["| variant | model | width | seed | passes | seconds | mean of cases 1-4 | in-prior suite (95 %) |",
             "|---|---|---|---|---|---|---|---|"]
    for r in sorted(rows, key=lambda r: (r["model"], r["width"], r["passes"], r["seed"])):
        prior = "" if r["in_prior"] is None else f"{r['in_prior']:.3g} ({r['in_prior_lo']:.3g}-{r['in_prior_hi']:.3g})"
        lines.append(f"| {r['variant']} | {r['model']} | {r['width']} | {r['seed']} | {r['passes']:,} | {r['seconds']:.0f} | "
                     f"{fmt(r['cases'])} | {prior} |")
    lines += ["", "Metric: " + "; ".join(f"{m}: {METRIC[m][0]}" for m in METRIC if any(r["model"] == m for r in rows)) + ".", ""]
    named = {m: v[0] for m, v in suites.items() if v}
    if len(set(named.values())) > 1:  # named where they differ: one seed's samples, bit for bit only where one CPU family drew them
        lines += [("Each model's runs were scored on one suite, the models on more than one (the start of each "
                   "suite's in-prior sha256): " + "; ".join(f"{m}: {k}" for m, k in named.items()) + "."), ""]
    if mfp:
        lines += [("Exhaustive MFP over the same replicas on the in-prior suite: " + "; ".join(
            f"{asked}, {mfp[m]:.3g} {unit} ({mfp[f'{m}_ci95'][0]:.3g}-{mfp[f'{m}_ci95'][1]:.3g})"
            for m, (asked, unit) in SEARCHED.items() if m in mfp) + "."), ""]
    names = list(targets()["ResNet50-1"])  # every target; a model without one (the cascade's paper figures) reads "-"
    lines += [("| view | model | width | budgets | law | passes to " + " / ".join(names)
               + " | check: the law without the largest budget, at it |"), "|---|---|---|---|---|---|---|"]
    for view, by_model in fits.items():
        for model, by_width in by_model.items():
            for width, f in sorted(by_width.items(), key=lambda kv: int(kv[0])):
                law = f"{f['a']:.3g} x passes^-{f['b']:.2f}" if "b" in f else "none"
                pred = (" / ".join("-" if n not in f["predictions"] else f"{f['predictions'][n]:.2g}" if f["predictions"][n]
                                   else "none" for n in names) if "b" in f else "none")
                h = f.get("holdout")
                check = (f"{h['predicted']:.3g} predicted, {h['measured']:.3g} measured ({h['ratio']:.2f}x)"
                         if h else "")
                budgets = f.get("budgets", f["runs"])  # a scaling.json written before runs had seeds: one run a budget
                n = f"{budgets}" + ("" if f["runs"] == budgets else f" ({f['runs']} runs)")
                lines.append(f"| {VIEWS[view]} | {model} | {width} | {n} | {law} | {pred} | {check} |")
    change = lambda c: f"{c['difference']:+.3g} ({c['ci95'][0]:+.3g} to {c['ci95'][1]:+.3g})" + (
        "; seed by seed " + ", ".join(f"{v:+.3g}" for v in c["by_seed"].values()) if c.get("by_seed") else "")
    rows_of = [(model, width, f"{c['passes'][0]:,} to {c['passes'][1]:,} passes", change(c))
               for model, by_width in changes["budget"].items()
               for width, c in sorted(by_width.items(), key=lambda kv: int(kv[0]))]
    rows_of += [(model, f"{c['widths'][0]} to {c['widths'][1]}", f"{int(passes):,} passes", change(c))
                for model, by_passes in changes["width"].items() for passes, cs in by_passes.items() for c in cs]
    if rows_of:
        lines += ["", ("Paired on the in-prior suite's samples (95 % interval, environments resampled; < 0: the "
                       "larger budget or the wider network is better): each width's largest budget against the "
                       "one before, then each width against the next narrower at the same passes."), "",
                  "| model | width | passes | change in the metric |", "|---|---|---|---|"]
        lines += [f"| {' | '.join(r)} |" for r in rows_of]
    seeded = [(model, width, passes, e) for model, by_width in spread.items() for width, by_passes in by_width.items()
              for passes, e in by_passes.items()]
    if seeded:
        cell = lambda e: "" if e is None else (f"{e['mean']:.3g} (sd {e['sd']:.2g}; " + ", ".join(
            f"seed {k}: {v:.3g}" for k, v in e["values"].items()) + ")")
        lines += ["", ("Points trained from several seeds (loader.seed: the initial weights and the data order; each "
                       "law takes their mean): the standard deviation between trained networks, beside one run's "
                       "standard error over the suite's environments (its 95 % interval's half-width / 1.96, the "
                       "mean over the seeds), which is all one run's interval holds."), "",
                  "| model | width | passes | seeds | mean of cases 1-4 | in-prior suite | one run's in-prior standard error |",
                  "|---|---|---|---|---|---|---|"]
        lines += [f"| {model} | {width} | {int(passes):,} | {len(e['seeds'])} | {cell(e.get('cases'))} | "
                  f"{cell(e.get('in_prior'))} | {fmt(e.get('in_prior', {}).get('se'))} |"
                  for model, width, passes, e in seeded]
    return "\n".join(lines) + "\n"


#: the figures the exhaustive search has beside a network's on the suite: the question it is asked
#: whole (the interval, and the range over 1-20 km); the step-2 models answer inside their interval,
#: which the search is not told, so it has none beside them
SEARCHED = {"ResNet50-1": ("ResNet50-1's question", "% error"), CASCADE: ("the cascade's range over 1-20 km", "km of range MAE")}


def mfp_in_prior(sources, suites: dict) -> dict | None:
    """The exhaustive search's figure on the runs' in-prior samples for each model of SEARCHED
    (ResNet50-1's step-1 error %, the cascade's range MAE km) with its interval, from a sweep's
    OUT/mfp-mismatch.json (oceanloc.sweep) on the suite that model's runs were scored on (suites:
    model -> its suite keys), where a source has one."""
    found = {}
    for source in sources:
        path = Path(source) / "mfp-mismatch.json"
        if not path.is_file():
            continue
        written = json.loads(path.read_text())
        if SUITE_FACTOR not in written["factors"]:
            continue
        for model in SEARCHED:
            if model not in found and suite_key(written["suite"]) in suites.get(model, []):
                value, lo, hi = suite_metric(model, written["factors"][SUITE_FACTOR])
                found.update({model: value, f"{model}_ci95": [lo, hi]})
                found.setdefault("suite", written["suite"])
    return found or None


def scaling(runs, out, variants=None) -> dict:
    """`runs`: one source or several (sweep directories, scaling.csv files), all read before OUT is
    written, so OUT/scaling.csv may be one of them. `variants`: only these of the sweep directories
    (one recipe's budgets of a sweep that pairs two recipes: two curves are not one fit)."""
    sources = [runs] if isinstance(runs, str | Path) else list(runs)
    rows, reproduced = read_runs(sources, variants)
    fits = {view: fit(rows, view) for view in VIEWS}
    suites = suites_of(rows)
    mfp = mfp_in_prior(sources, suites)
    out = check_out_dir("--out", out)
    out.mkdir(parents=True, exist_ok=True)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(COLUMNS)
    w.writerows([["" if r[c] is None else r[c] for c in COLUMNS] for r in rows])
    write_text(out / "scaling.csv", buf.getvalue())
    changes, spread = steps(rows), seed_spread(rows)
    result = {"views": VIEWS, "fits": fits, "mfp_in_prior": mfp, "paired": changes, "reproduced": reproduced,
              "suites": {m: next(iter(v), None) for m, v in suites.items()}, "seeds": spread,
              "paper_passes": schedule_passes(), "runs": [str(s) for s in sources]}
    write_json(out / "scaling.json", result)
    write_text(out / "scaling.md", markdown(rows, fits, mfp, changes, suites, spread))
    plot(rows, fits, mfp, out / "scaling.png")
    return result
