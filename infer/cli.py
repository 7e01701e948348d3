"""`python -m infer COMMAND`: in the command convention of datagen and train (datagen.cli.run_commands)."""
from __future__ import annotations

from datagen.cli import run_commands

COMMANDS = {
    "localize": ("infer.localize", "range and depth, with 90% credible intervals, of spectra in a .npy (JSON + CSV)"),
    "calibrate": ("infer.calibrate", "fit each model's temperature on the validation set; store it in the bundle"),
    "evaluate": ("infer.evaluate", "the paper's tests (Figs. 7-10, 13) on a dataset's evaluation sets: metrics.json, PNGs"),
    "trial": ("infer.trial", "a synthetic replay of the sea experiment (Sec. IV): .wav, front end, cascade, Figs. 12-13"),
    "export": ("infer.export", "write the bundle's models as ONNX for onnxruntime (same answers as torch, tested)"),
}


def main(argv=None) -> int:
    return run_commands("python -m infer", "Source localization with the trained cascade (Niu et al., JASA 2019).",
                        COMMANDS, argv)
