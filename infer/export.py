"""`python -m infer export --models runs/ --format onnx [--quantize int8 --data DIR]`: every model of
the bundle as OUT/onnx/<name>.onnx (torch.onnx.export through torch.export, a dynamic batch axis;
features (N, F) in, logits (N, K) out), checked against torch on the validation features' shape
before it is kept. `Localizer(..., backend="onnx")` then runs on onnxruntime.

--quantize int8 also writes OUT/onnx-int8/<name>.onnx (`Localizer(..., backend="onnx-int8")`):
onnxruntime static quantization of the fp32 file, QDQ format, int8 weights per output channel and
uint8 activations per tensor, their ranges the min and max seen on real features: the validation
set of --data (datagen.dataset.dataset.validation_arrays, each model's interval, Eqs. 2-4). The first
convolution and the final fully connected layer stay fp32. OUT/onnx-int8/check.json records, per
model and on those same validation features, the fraction of samples whose argmax class int8 and
fp32 agree on and both validation accuracies.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from datagen.common.errors import ConfigError
from datagen.problem.features import same_freqs

INT8 = "onnx-int8"  # OUT/onnx-int8/: the int8 files and check.json
CHECK = "check.json"
BATCH = 256  # samples per calibration / check batch


def bundle_models(bundle) -> dict:
    from train.bundle import read_bundle
    models = read_bundle(bundle)
    if not models:
        raise ConfigError("--models", str(bundle), "a bundle with finished models (models.json)")
    return models


def export(bundle) -> list[Path]:
    import onnxruntime as ort
    import torch

    from datagen.common.files import atomic_path
    from train.bundle import load_network
    models = bundle_models(bundle)
    out = Path(bundle) / "onnx"
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for name, entry in models.items():
        net = load_network(bundle, name)
        f = len(entry["features"]["freqs_hz"])
        x = torch.rand(7, f)
        batch = torch.export.Dim("batch", min=1, max=1 << 20)
        path = out / f"{name}.onnx"
        with atomic_path(path) as tmp:
            # the weights inside the one file: an external .data file would keep the temporary name
            torch.onnx.export(net, (x,), str(tmp), input_names=["features"], output_names=["logits"],
                              dynamic_shapes={"x": {0: batch}}, dynamo=True, external_data=False, verbose=False)
            got = ort.InferenceSession(str(tmp), providers=["CPUExecutionProvider"]).run(None, {"features": x.numpy()})[0]
            with torch.no_grad():
                ref = net(x).numpy()
            if not np.allclose(got, ref, rtol=1e-4, atol=1e-4):
                raise RuntimeError(f"{name}: ONNX differs from torch by {np.abs(got - ref).max():.2e}")
        written.append(path)
        print(f"export {name}: {path}")
    return written


def validation_features(bundle, data) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """name -> (features (N, F) float32, true class (N,)) of the dataset's validation samples inside
    each model's interval, the model's class grid from the bundle."""
    from datagen.dataset.dataset import Dataset, validation_arrays
    from train.bundle import spec_of
    models = bundle_models(bundle)
    ds = Dataset(data)
    if not ds.has_eval("validation"):
        raise ConfigError("--data", str(data), "a dataset with its validation set (eval/validation.tar)")
    if any(not same_freqs(ds.freqs_hz, e["features"]["freqs_hz"]) for e in models.values()):
        raise ConfigError("--data", str(data), "a dataset of the bundle's frequencies")
    out = {}
    for name, entry in models.items():
        x, y, _ = validation_arrays(ds, spec_of(entry))
        out[name] = (x, y)
    return out


def noisy_features(bundle, data) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """name -> (features, true classes) of the dataset's noisy test sets (case3-snr*: a test environment
    at the paper's SNRs), inside each model's interval: held out from the calibration, which sees only
    the noiseless validation set. Empty where the dataset has no noisy set."""
    from datagen.dataset.dataset import Dataset, validation_arrays
    from train.bundle import spec_of
    ds = Dataset(data)
    sets = [s for s in ds.eval_sets if s.startswith("case3-snr")]
    out = {}
    for name, entry in bundle_models(bundle).items() if sets else ():
        parts = [validation_arrays(ds, spec_of(entry), s)[:2] for s in sets]
        x, y = np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts])
        if len(x):
            out[name] = (x, y)
    return out


class Batches:
    """onnxruntime.quantization's CalibrationDataReader protocol over features x (N, F): {"features": (B, F)}
    batches, then None."""

    def __init__(self, x: np.ndarray, size: int = BATCH):
        self._it = ({"features": np.ascontiguousarray(x[i:i + size], np.float32)} for i in range(0, len(x), size))

    def get_next(self):
        return next(self._it, None)


def fp32_nodes(model_path: Path) -> list[str]:
    """The first Conv and every Gemm of an exported model: kept fp32 by the quantizer. The first
    convolution reads the features themselves and the Gemm writes the logits whose argmax is the
    answer; together < 1 % of the arithmetic. On the mini bundle (out/mini) this raised the int8 / fp32
    argmax agreement of the step-2 models from 84-94 % to 91-97 %."""
    import onnx
    nodes = onnx.load(str(model_path), load_external_data=False).graph.node
    convs = [n.name for n in nodes if n.op_type == "Conv"]
    return convs[:1] + [n.name for n in nodes if n.op_type == "Gemm"]


def quantize_one(src: Path, dst: Path, x: np.ndarray) -> None:
    """dst: src statically quantized to int8 (QDQ), activation ranges calibrated on features x (N, F)."""
    import tempfile

    from onnxruntime.quantization import (
        CalibrationMethod,
        QuantFormat,
        QuantType,
        quantize_static,
    )
    from onnxruntime.quantization.shape_inference import quant_pre_process
    with tempfile.TemporaryDirectory(prefix="quant-") as d:
        pre = Path(d) / "pre.onnx"  # shapes inferred, graph optimized: what the quantizer expects
        quant_pre_process(str(src), str(pre))
        # uint8 activations: onnxruntime's CPU kernels then fuse every Conv and Add into QLinearConv and
        # QLinearAdd; with int8 ones 21 of the 53 Convs and every Add of a full-size ResNet50-1D stayed fp32
        # between Dequantize and Quantize (one core, batch 256: 240 ms against 835 ms, fp32 1194 ms)
        quantize_static(str(pre), str(dst), Batches(x), quant_format=QuantFormat.QDQ, per_channel=True,
                        activation_type=QuantType.QUInt8, weight_type=QuantType.QInt8,
                        calibrate_method=CalibrationMethod.MinMax, nodes_to_exclude=fp32_nodes(pre))


def session(path: Path):
    import onnxruntime as ort
    opts = ort.SessionOptions()
    opts.intra_op_num_threads = 1
    return ort.InferenceSession(str(path), opts, providers=["CPUExecutionProvider"])


def argmax(sess, x: np.ndarray) -> np.ndarray:
    """(N,) argmax class of an onnxruntime session on features x (N, F), in batches."""
    return np.concatenate([sess.run(None, b)[0].argmax(1) for b in iter(Batches(x).get_next, None)])


def agreement(fp32: Path, int8: Path, x: np.ndarray, y: np.ndarray | None) -> dict:
    """How the int8 model agrees with the fp32 one on features x (N, F); accuracies where the true
    classes y (N,) are known."""
    a, b = argmax(session(fp32), x), argmax(session(int8), x)
    out = {"samples": int(len(x)), "same_argmax": round(float(np.mean(a == b)), 4)}
    if y is not None:
        out |= {"accuracy_fp32": round(float(np.mean(a == y)), 4), "accuracy_int8": round(float(np.mean(b == y)), 4)}
    return out


def quantize(bundle, calibration: dict[str, tuple[np.ndarray, np.ndarray | None]], source: str,
             held_out: dict[str, tuple[np.ndarray, np.ndarray]] | None = None) -> list[Path]:
    """OUT/onnx-int8/<name>.onnx from OUT/onnx/<name>.onnx for every model, calibrated on
    calibration[name] = (features (N, F), true classes (N,) or None), and OUT/onnx-int8/check.json
    (the agreement on those features, `source` saying what they are, and on held_out[name], samples
    the calibration never saw)."""
    import onnxruntime as ort

    from datagen.common.files import atomic_path, write_json
    models = bundle_models(bundle)
    out = Path(bundle) / INT8
    out.mkdir(parents=True, exist_ok=True)
    (out / CHECK).unlink(missing_ok=True)  # a run that fails half-way leaves no check of other files
    checks, written = {}, []
    for name in models:
        src, path = Path(bundle) / "onnx" / f"{name}.onnx", out / f"{name}.onnx"
        if not src.is_file():
            raise ConfigError("--quantize", "int8", f"an fp32 export first: {src} missing (python -m infer export)")
        x, y = calibration[name]
        with atomic_path(path) as tmp:
            quantize_one(src, tmp, x)
            checks[name] = agreement(src, tmp, x, y)
            if held_out and name in held_out:
                checks[name]["held_out_noisy"] = agreement(src, tmp, *held_out[name])
        written.append(path)
        noisy = checks[name].get("held_out_noisy")
        print(f"export {name}: {path} (int8; same argmax as fp32 on {checks[name]['same_argmax']:.1%}"
              + (f", {noisy['same_argmax']:.1%} of {noisy['samples']} held-out noisy samples)" if noisy else ")"))
    write_json(out / CHECK, {
        "quantization": "onnxruntime.quantization.quantize_static: QDQ, int8 weights per output channel, uint8 "
                        "activations per tensor (MinMax calibration); the first Conv and the Gemm kept fp32",
        "onnxruntime": ort.__version__, "calibration": source,
        "check": "on the calibration features themselves: same_argmax = fraction of samples whose argmax class "
                 "int8 and fp32 agree on; accuracy_* = fraction whose argmax is the true class; held_out_noisy: the "
                 "same on the noisy test sets (case3-snr*), which the calibration never saw",
        "models": checks})
    return written


def export_bundle(bundle, quantize_to: str | None = None, data=None) -> list[Path]:
    """OUT/onnx/ for every model of the bundle and, with quantize_to "int8", OUT/onnx-int8/ calibrated
    on data's validation set; returns the files written."""
    if quantize_to not in (None, "int8"):
        raise ConfigError("--quantize", quantize_to, "int8, or none")
    if quantize_to and not data:  # before any work
        raise ConfigError("--data", None, "a dataset whose validation set calibrates --quantize int8")
    calibration = validation_features(bundle, data) if quantize_to else None
    written = export(bundle)
    if calibration:
        written += quantize(bundle, calibration, f"the validation set of {data} "
                                                 f"(datagen.dataset.dataset.validation_arrays)",
                            noisy_features(bundle, data))
    return written
