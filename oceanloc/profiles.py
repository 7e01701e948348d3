"""Training across sound-speed profiles, measured (`python -m oceanloc profiles`): sweeps of the same
recipe on datasets with and without a profile prior (oceanloc.sweep --mismatch, one sweep per
dataset, or more on one dataset: another budget, say), scored on one mismatch suite, side by side:
each model alone and the exhaustive search over each dataset's replicas (listed once however many
sweeps share the dataset), factor by factor, and step-1 accuracy against the thermocline strength
of the suite's water columns, beside the span the training prior draws.

The thermocline strength of a sample is its environment's surface sound speed minus its speed at the
bottom (datagen.problem.profiles.strength): 0 for the isovelocity in-prior factor, 20-50 m/s for
ssp-summer, a few m/s below 0 for ssp-winter.

Every interval here is a cluster bootstrap over the suite's environments (infer.evaluate.mean_interval
with groups): the 32 samples of one environment share its seabed and water column, so their errors
are not independent draws, and an interval that treats them so (Wilson's) is too narrow. Each
headline interval is computed here from the sweep's per-sample results (`*_ci95_env`), so a sweep
scored before infer.mismatch resampled environments, whose stored intervals are Wilson's, reads
the same as a newer one; the stored ones stay in profiles.json beside them.

Writes OUT/profiles.json (every number), OUT/profiles.md (the table) and OUT/profiles.png.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from datagen.common.errors import ConfigError
from datagen.common.files import write_json, write_text

#: the suite's factors that vary the water column, and the in-prior one that does not
PROFILE_FACTORS = ("in-prior", "ssp-summer", "ssp-winter")
STRENGTH_BINS = np.array([-25.0, -10.0, -5.0, -1.0, 1.0, 20.0, 30.0, 40.0, 55.0])  # m/s


def read_runs(runs: dict, model: str) -> dict:
    """label -> {networks: factor scores, mfp: factor scores, search: the label whose search over the
    same replicas stands for this run's (the first run on that dataset), prior: the dataset's profile
    prior or None}. Two sweeps on one dataset searched the same replicas: their searches are one
    method, listed once."""
    from datagen.dataset.manifest import dataset_id, read_dataset
    from infer.paper import CASES
    from oceanloc.sweep import MFP_RESULT
    out = {}
    for label, folder in runs.items():
        folder = Path(folder)
        found = sorted(folder.glob(f"*/{model}/sweep.json"))
        if len(found) != 1:  # a run is one variant: which of several would be a silent choice
            raise ConfigError("--runs", f"{label}={folder}",
                              f"a sweep directory with one trained {model} (found "
                              f"{', '.join(f.parent.parent.name for f in found) or 'none'}; sweep each variant to its own --out)")
        row = json.loads(found[0].read_text())
        mfp = folder / MFP_RESULT
        if "mismatch" not in row or not mfp.is_file():
            raise ConfigError("--runs", f"{label}={folder}", "a sweep scored on a suite (oceanloc sweep --mismatch)")
        mfp = json.loads(mfp.read_text())
        if mfp["suite"] != row["mismatch"]["suite"]:
            raise ConfigError("--runs", f"{label}={folder}", "its model and its search scored on the same suite")
        data = mfp.get("dataset") or dataset_id(mfp["data"])  # sweeps before the search kept its dataset's id
        first = next((k for k, r in out.items() if r["dataset"] == data), label)
        out[label] = {"variant": found[0].parent.parent.name, "suite": row["mismatch"]["suite"],
                      "networks": row["mismatch"]["factors"], "mfp": mfp["factors"], "dataset": data,
                      "search": first, "prior": read_dataset(mfp["data"]).get("ssp_prior"),
                      "cases": {c: row[c] for c in CASES if c in row}, "case_metric": row.get("test")}
    suites = {json.dumps(r["suite"], sort_keys=True) for r in out.values()}
    if len(suites) != 1:
        raise ConfigError("--runs", list(runs), "sweeps scored on one and the same suite")
    return out


def paired(results: dict, factors) -> dict:
    """Per factor, on the same samples: each later run's step-1 accuracy minus the first run's, the
    networks, then each other dataset's search minus the first's, then each run's networks minus its
    dataset's search; the difference in points with its paired interval, environments resampled (a
    difference whose interval holds 0 is not told apart)."""
    from infer.evaluate import paired_difference
    labels = list(results)
    first = results[labels[0]]
    searches = [label for label, r in results.items() if r["search"] == label]
    pairs = [(f"{label} - {labels[0]} networks", results[label]["networks"], first["networks"]) for label in labels[1:]]
    pairs += [(f"{label} - {labels[0]} mfp", results[label]["mfp"], first["mfp"]) for label in searches[1:]]
    pairs += [(f"{label} networks - mfp", r["networks"], results[r["search"]]["mfp"]) for label, r in results.items()]
    out = {}
    for name in factors:
        for key, first, second in pairs:
            a, b = first.get(name, {}), second.get(name, {})
            if "correct" not in a or "correct" not in b or a["env"] != b["env"]:
                continue
            d = paired_difference(100 * np.asarray(a["correct"], float), 100 * np.asarray(b["correct"], float), a["env"])
            out.setdefault(name, {})[key] = {"points": d["difference"], "ci95": d["ci95"]}
    return out


def clustered(scores: dict) -> dict:
    """A table cell's headline interval again, environments resampled: step-1 accuracy from its
    per-sample `correct`, a range or depth model's MAE from its `error` (keys ending `_ci95_env`)."""
    from infer.evaluate import mae_interval
    from infer.mismatch import share
    out = {}
    if "correct" in scores:
        out["step1_accuracy_ci95_env"] = share(scores["correct"], scores["env"])[1]
    for key in ("range_mae_km", "depth_mae_m"):
        if key in scores and "error" in scores:
            out[f"{key}_ci95_env"] = mae_interval(scores["error"], groups=scores["env"])
    return out


def binned(correct, strength, groups) -> list[dict]:
    """Step-1 accuracy per bin of thermocline strength, its interval over the bin's environments."""
    from infer.mismatch import accuracy
    correct, groups = np.asarray(correct, float), np.asarray(groups)
    rows = []
    for lo, hi in zip(STRENGTH_BINS[:-1], STRENGTH_BINS[1:]):
        k = (strength >= lo) & (strength < hi)
        if k.sum():
            rows.append({"strength_m_s": [float(lo), float(hi)], "mean_strength_m_s": float(strength[k].mean()),
                         "samples": int(k.sum()), "environments": len(set(groups[k])),
                         **accuracy(correct[k], groups[k])})
    return rows


def compare(runs: dict, suite_dir, out, model: str = "ResNet50-1") -> dict:
    """The side-by-side table and figure of sweeps scored on one suite (see the module docstring)."""
    from datagen.dataset.suite import read_suite
    from infer.mismatch import strengths
    from oceanloc.sweep import suite_id
    suite, factors = read_suite(suite_dir, "--mismatch")
    results = read_runs(runs, model)
    if next(iter(results.values()))["suite"] != suite_id(suite):
        raise ConfigError("--mismatch", str(suite_dir), "the suite the sweeps were scored on")
    m = {"model": model, "suite": str(suite_dir), "runs": {k: str(v) for k, v in runs.items()}, "table": {},
         "strength": {}, "priors": {k: r["prior"] for k, r in results.items()},
         "searches": {k: r["search"] for k, r in results.items()},
         "cases": {k: r["cases"] for k, r in results.items()},  # the paper's tests: isovelocity water
         "case_metric": next(iter(results.values()))["case_metric"]}
    for name in factors:
        m["table"][name] = {f"{label} {method}": {**{k: v for k, v in r[method][name].items()
                                                     if not isinstance(v, list) or k.endswith("_ci95")},
                                                  **clustered(r[method][name])}
                            for label, r in results.items() for method in methods(r, label)}
    for label, r in results.items():
        for method in methods(r, label):
            correct, strength, groups = [], [], []
            for name in PROFILE_FACTORS:
                if name in factors and "correct" in r[method].get(name, {}):
                    correct += r[method][name]["correct"]
                    strength += strengths(suite, name, r[method][name]["env"]).tolist()
                    groups += [f"{name}/{e}" for e in r[method][name]["env"]]  # env indices count per factor
            if correct:
                m["strength"][f"{label} {method}"] = binned(correct, np.array(strength), groups)
    m["paired"] = paired(results, factors)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    m["figure"] = str(draw(m, out / "profiles.png"))
    write_json(out / "profiles.json", m)
    write_text(out / "profiles.md", markdown(m))
    return m


def methods(run: dict, label: str) -> tuple:
    """The columns a run brings: its networks, and its search where it is the first on its dataset."""
    return ("networks", "mfp") if run["search"] == label else ("networks",)


def markdown(m: dict) -> str:
    cols = list(next(iter(m["table"].values())))
    lines = [f"{m['model']} alone and exhaustive MFP over each dataset's replicas, on the same suite samples "
             f"({m['suite']}); step-1 accuracy % (95 % interval, the suite's environments resampled), or MAE "
             "where the model is a range or depth model."
             + "".join(f" {k}'s search is {v}'s: the same replicas." for k, v in m["searches"].items() if k != v),
             "",
             "| factor | samples | " + " | ".join(cols) + " |", "|---|---|" + "---|" * len(cols)]
    for name, row in m["table"].items():
        cells = [_cell(row[c]) for c in cols]
        lines.append(f"| {name} | {next(iter(row.values()))['samples']} | " + " | ".join(cells) + " |")
    if m.get("paired"):
        pairs = list(dict.fromkeys(k for v in m["paired"].values() for k in v))
        lines += ["", "Paired differences in step-1 accuracy (points, on the same samples; 95 % interval, "
                  "environments resampled):",
                  "", "| factor | " + " | ".join(pairs) + " |", "|---|" + "---|" * len(pairs)]
        for name, row in m["paired"].items():
            lines.append(f"| {name} | " + " | ".join(
                f"{row[k]['points']:+.1f} ({row[k]['ci95'][0]:+.1f} to {row[k]['ci95'][1]:+.1f})" if k in row else ""
                for k in pairs) + " |")
    if any(m.get("cases", {}).values()):  # comparisons written before profiles.json kept the cases have none
        cases = list(dict.fromkeys(c for v in m["cases"].values() for c in v))
        fmt = ".1f" if m["case_metric"].endswith("_percent") else ".2f"
        lines += ["", f"{m['model']} alone on the paper's cases 1-4, isovelocity water ({m['case_metric']}):",
                  "", "| run | " + " | ".join(cases) + " |", "|---|" + "---|" * len(cases)]
        lines += [f"| {label} | " + " | ".join(f"{v[c]:{fmt}}" if c in v else "" for c in cases) + " |"
                  for label, v in m["cases"].items() if v]
    return "\n".join(lines) + "\n"


def _cell(scores: dict) -> str:
    """A score's headline with its interval: accuracy to 0.1 %, MAE to 0.01."""
    key = next((k for k in scores if k.endswith(("_percent", "_km", "_m"))), None)
    if key is None:
        return ""
    fmt = ".1f" if key.endswith("_percent") else ".2f"
    ci = key.replace("_percent", "") + "_ci95"  # step1_accuracy_ci95, range_mae_km_ci95
    lo, hi = scores.get(f"{ci}_env", scores[ci])
    return f"{scores[key]:{fmt}} ({lo:{fmt}}-{hi:{fmt}})"


def draw(m: dict, path: Path) -> Path:
    """Step-1 accuracy against thermocline strength, every run's networks (solid) and search (dashed),
    the training priors' spans shaded."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(8, 4.8))
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    labels = list(m["runs"])
    for i, label in enumerate(labels):
        prior = m["priors"][label]
        if prior and m["searches"][label] == label:  # one shade per dataset
            lo, hi = prior["surface_delta_m_s"]
            ax.axvspan(lo, hi, color=colors[i], alpha=0.08, label=f"{label}: training prior's surface jump")
        for method, style in (("networks", "-o"), ("mfp", "--s")):
            rows = m["strength"].get(f"{label} {method}", [])
            if not rows:
                continue
            x = np.array([r["mean_strength_m_s"] for r in rows])
            y = np.array([r["step1_accuracy_percent"] for r in rows])
            ci = np.array([r["step1_accuracy_ci95"] for r in rows])
            ax.errorbar(x, y, yerr=np.abs(ci.T - y), fmt=style, color=colors[i], capsize=3,
                        label=f"{label}: {m['model'] if method == 'networks' else 'exhaustive MFP'}")
    ax.set_xlabel("thermocline strength: surface minus bottom sound speed (m/s)")
    ax.set_ylabel("step-1 accuracy (%)")
    ax.set_ylim(0, 102)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower left")
    ax.set_title("Range interval under the suite's water columns (95 % intervals over environments)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
