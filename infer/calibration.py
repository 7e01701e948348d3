"""Calibrated uncertainty (beyond the paper): one temperature per model, fitted on the validation set.

Temperature scaling (Guo et al. 2017): probabilities softmax(z / T) with the single T > 0 that
minimizes the negative log-likelihood of the validation set (eval/validation.tar cut to the
model's interval, the set the checkpoint was chosen on; scipy.optimize.minimize_scalar over log T).
It changes no decision (the argmax) and only how confident the probabilities are. The expected
calibration error (ECE, 15 equal-width confidence bins) is reported before and after.
"""
from __future__ import annotations

import numpy as np
from scipy.optimize import minimize_scalar

ECE_BINS = 15


def softmax(z: np.ndarray) -> np.ndarray:
    z = z - z.max(axis=1, keepdims=True)
    e = np.exp(z)
    return e / e.sum(axis=1, keepdims=True)


def nll(logits: np.ndarray, y: np.ndarray, t: float = 1.0) -> float:
    """Mean negative log-likelihood of classes y under softmax(logits / t)."""
    z = logits / t
    z = z - z.max(axis=1, keepdims=True)
    return float(np.mean(np.log(np.exp(z).sum(axis=1)) - z[np.arange(len(y)), y]))


def fit_temperature(logits: np.ndarray, y: np.ndarray) -> float:
    """The T in [0.05, 20] minimizing nll(logits, y, T)."""
    res = minimize_scalar(lambda s: nll(logits, y, np.exp(s)), bounds=(np.log(0.05), np.log(20.0)), method="bounded")
    return float(np.exp(res.x))


def ece(probs: np.ndarray, y: np.ndarray, bins: int = ECE_BINS) -> float:
    """Expected calibration error: sum over confidence bins of |accuracy - confidence| x bin share."""
    conf, pred = probs.max(axis=1), probs.argmax(axis=1)
    edges = np.linspace(0, 1, bins + 1)
    which = np.clip(np.digitize(conf, edges[1:-1]), 0, bins - 1)
    total = 0.0
    for b in range(bins):
        m = which == b
        if m.any():
            total += m.mean() * abs((pred[m] == y[m]).mean() - conf[m].mean())
    return float(total)


def calibrate(localizer, dataset) -> dict:
    """Fit every model's temperature on the validation set; returns name -> {temperature, nll and
    ece before and after} (the caller writes the temperatures into the bundle)."""
    from datagen.dataset.dataset import validation_arrays
    out = {}
    for name, spec in localizer.specs.items():
        x, y, _ = validation_arrays(dataset, spec)
        logits = localizer.logits(name, x)
        t = fit_temperature(logits, y)
        out[name] = {"temperature": t, "nll_before": nll(logits, y), "nll_after": nll(logits, y, t),
                     "ece_before": ece(softmax(logits), y), "ece_after": ece(softmax(logits / t), y),
                     "samples": int(len(y))}
    return out


def calibrate_bundle(models, data) -> dict:
    """Fit every model's temperature on data's validation set and store it in the bundle (models.json
    `temperature` and `calibration`); returns name -> the statistics of `calibrate`."""
    from datagen.dataset.dataset import Dataset
    from infer.cascade import Localizer
    from train.bundle import read_bundle, write_entry
    stats = calibrate(Localizer(models), Dataset(data))
    entries = read_bundle(models)
    for name, s in stats.items():
        write_entry(models, {**entries[name], "temperature": s["temperature"], "calibration": s})
    return stats
