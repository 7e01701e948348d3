"""Read a generated dataset: records, samples, or shuffled batches of features for a model.

    ds = Dataset("out/tiny")
    for batch in ds.batches("ResNet50-2-2-R", batch_size=384, seed=0):
        batch.features   # (384, 101) float32, Eqs. 2-4 with n_f = 20
        batch.label      # (384,) int64 classes of the model (datagen.labels)
        batch.range_m, batch.depth_m, batch.env
    for s in ds.samples("ResNet50-1"): ...       # one sample at a time (slow path, same content)
    ds.eval_records("case3-snr10")               # evaluation sets, with the complex pressure

A model reads only the shards of its range blocks (datagen.shards.range_blocks), so every byte it
reads belongs to a sample it uses, up to the tar headers. The tar container and its iteration are
WebDataset's (so shard shuffling and splitting over nodes and DataLoader workers work as there);
each record's arrays are decoded whole with numpy and the features computed for many records at
once, which is what makes the batched path fast.

Shuffling: shard order is shuffled, records within a shard are in a seeded random order of
environments already, and `batches` permutes the samples of `chunk_records` records at a time
(about 40,000 to 80,000 samples from as many environments) before cutting batches.

`python -m datagen read DIR --model NAME` prints samples; `--batches N` times the batched path.
"""
from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator, NamedTuple

import numpy as np

from .errors import ConfigError
from .features import N_F, features
from .labels import ModelSpec, in_interval, label
from .manifest import read_dataset
from .plan import Plan
from .shards import HEADER, MAG, NORM, from_npy


@dataclass(frozen=True, eq=False)
class Record:
    key: str
    env: int  # grid environment index; -1 for an evaluation record
    depths_m: np.ndarray  # (Z,)
    ranges_m: np.ndarray  # (R,)
    mag: np.ndarray  # (Z, R, F) float16, unit 2-norm per sample
    norm: np.ndarray  # (Z, R) float32
    header: dict
    arrays: dict  # further members (evaluation: p, spectrum, noise), name -> array


class Sample(NamedTuple):
    features: np.ndarray  # (F,)
    range_m: float
    depth_m: float
    env: int
    label: int  # class of the model, -1 without a model


class Batch(NamedTuple):
    features: np.ndarray  # (B, F)
    range_m: np.ndarray
    depth_m: np.ndarray
    env: np.ndarray
    label: np.ndarray  # int64 classes of the model


def decode(sample: dict) -> Record:
    """A WebDataset sample (member extension -> bytes) -> Record."""
    header = json.loads(sample[HEADER])
    arrays = {k[:-4]: from_npy(v) for k, v in sample.items() if k.endswith(".npy") and k not in (MAG, NORM)}
    return Record(sample["__key__"], header.get("env", -1), np.asarray(header["depths_m"]),
                  np.asarray(header["ranges_m"]), from_npy(sample[MAG]), from_npy(sample[NORM]), header, arrays)


class Dataset:
    def __init__(self, root):
        self.root = Path(root)
        self.info = read_dataset(self.root)
        self.freqs_hz = np.asarray(self.info["freqs_hz"])
        self.models = {m["name"]: _spec(m) for m in self.info["models"]}
        self._blocks = {m["name"]: m["blocks"] for m in self.info["models"]}

    def model(self, name: str) -> ModelSpec:
        if name not in self.models:
            raise ConfigError("--model", name, f"one of {list(self.models)}")
        return self.models[name]

    def shards(self, model: str | None = None) -> list[str]:
        """Paths of the training shards a model reads (every one without a model)."""
        blocks = range(len(self.info["blocks"])) if model is None else self._blocks[self.model(model).name]
        return [str(self.root / Plan.shard_path(g, b)) for b in blocks for g in range(self.info["groups"])]

    def records(self, model: str | None = None, shuffle: bool = False, seed: int = 0) -> Iterator[Record]:
        """Training records of a model's shards, shard order shuffled (seeded) if asked."""
        import webdataset as wds
        urls = self.shards(model)
        if shuffle:
            urls = [urls[i] for i in np.random.default_rng(seed).permutation(len(urls))]
        for sample in wds.WebDataset(urls, shardshuffle=False, empty_check=False):
            yield decode(sample)

    def eval_records(self, name: str) -> list[Record]:
        import webdataset as wds
        path = self.root / "eval" / f"{name}.tar"
        if not path.is_file():
            have = sorted(p.stem for p in (self.root / "eval").glob("*.tar"))
            raise ConfigError("evaluation set", name, f"one of {have}")
        return [decode(s) for s in wds.WebDataset(str(path), shardshuffle=False, empty_check=False)]

    def samples(self, model: str | None = None, n_f: int = N_F, records=None) -> Iterator[Sample]:
        """One sample at a time, in record order: the simple path (tests, inspection)."""
        spec = None if model is None else self.model(model)
        for rec in self.records(model) if records is None else records:
            mag, r, z = _select(rec, spec)
            feats = features(mag, n_f)
            classes = np.full(len(r), -1) if spec is None else label(spec, r, z)
            for i in range(len(r)):
                yield Sample(feats[i], float(r[i]), float(z[i]), rec.env, int(classes[i]))

    def batches(self, model: str, batch_size: int = 384, seed: int = 0, shuffle: bool = True,
                chunk_records: int = 64, n_f: int = N_F, dtype=np.float32, drop_last: bool = True) -> Iterator[Batch]:
        """Batches of features (Eqs. 2-4) and labels for one model, from whole records at a time."""
        spec = self.model(model)
        if batch_size < 1 or chunk_records < 1:
            raise ConfigError("batch_size, chunk_records", (batch_size, chunk_records), "integers >= 1")
        rng = np.random.default_rng(seed) if shuffle else None
        parts = []
        for rec in self.records(model, shuffle=shuffle, seed=seed):
            mag, r, z = _select(rec, spec)
            parts.append((mag, r, z, np.full(len(r), rec.env)))
            if len(parts) >= chunk_records:
                rest = yield from self._cut(parts, spec, batch_size, rng, n_f, dtype)
                parts = [] if rest is None else [rest]
        rest = yield from self._cut(parts, spec, batch_size, rng, n_f, dtype)
        if rest is not None and not drop_last:
            yield _batch(rest, spec, n_f, dtype)

    @staticmethod
    def _cut(parts, spec, batch_size, rng, n_f, dtype):
        """Yield the full batches of the pooled parts; return the left-over samples (or None)."""
        if not parts:
            return None
        mag, r, z, env = (np.concatenate(a) for a in zip(*parts))
        if rng is not None:
            order = rng.permutation(len(r))
            mag, r, z, env = mag[order], r[order], z[order], env[order]
        full = len(r) // batch_size * batch_size
        feats = features(mag[:full], n_f, dtype)
        classes = label(spec, r[:full], z[:full])
        for i in range(0, full, batch_size):
            s = slice(i, i + batch_size)
            yield Batch(feats[s], r[s], z[s], env[s], classes[s])
        return (mag[full:], r[full:], z[full:], env[full:]) if full < len(r) else None


def _batch(part, spec, n_f, dtype) -> Batch:
    mag, r, z, env = part
    return Batch(features(mag, n_f, dtype), r, z, env, label(spec, r, z))


def _select(rec: Record, spec: ModelSpec | None):
    """Flatten a record to (magnitudes (N, F), range_m (N,), depth_m (N,)), keeping the samples
    inside the model's interval (all of them, for a record of one of its blocks)."""
    z, r = np.meshgrid(rec.depths_m, rec.ranges_m, indexing="ij")
    mag, r, z = rec.mag.reshape(-1, rec.mag.shape[-1]), r.ravel(), z.ravel()
    if spec is not None:
        keep = in_interval(spec, r)
        if not keep.all():
            mag, r, z = mag[keep], r[keep], z[keep]
    return mag, r, z


def _spec(d: dict) -> ModelSpec:
    keys = ("name", "task", "interval_m", "n_classes", "edges_m", "first_m", "last_m", "step_m")
    return ModelSpec(**{k: tuple(d[k]) if isinstance(d[k], list) else d[k] for k in keys})


def add_arguments(p):
    p.add_argument("dir", help="dataset directory written by `python -m datagen generate`")
    p.add_argument("--model", default=None, help="read only what this model uses (a name of Table 3)")
    p.add_argument("--eval", default=None, metavar="SET",
                   help="read an evaluation set instead (validation, case1, ..., case3-snr10)")
    p.add_argument("--limit", type=int, default=10, help="samples to print (default 10)")
    p.add_argument("--batches", type=int, default=0, metavar="N",
                   help="instead: time N shuffled batches of --batch-size for --model and print the rate")
    p.add_argument("--batch-size", type=int, default=384)


def run(args) -> int:
    ds = Dataset(args.dir)
    if args.batches:
        if args.model is None:
            raise ConfigError("--model", None, f"a model for --batches, one of {list(ds.models)}")
        t0, n = time.perf_counter(), 0
        for i, b in enumerate(ds.batches(args.model, args.batch_size)):
            n += len(b.label)
            if i + 1 == args.batches:
                break
        dt = time.perf_counter() - t0
        print(f"read: {n:,} samples in {n // args.batch_size} batches in {dt:.2f} s: {n / dt:,.0f} samples/s")
        return 0
    records = ds.eval_records(args.eval) if args.eval else None
    for i, s in enumerate(ds.samples(args.model, records=records)):
        if i == args.limit:
            break
        head = " ".join(f"{v:.3f}" for v in s.features[:6])
        print(f"env {s.env:>6}  range {s.range_m / 1e3:6.2f} km  depth {s.depth_m:4.0f} m  class {s.label:>3}  "
              f"features [{head} ...] ({len(s.features)})")
    return 0
