"""`python -m datagen verify DIR`: check every shard of a dataset against its manifest.

Per shard: the file exists with the recorded size and sha256; the tar parses; it holds the recorded
number of records and samples, with the expected keys (training: its group's environments, in
order) and members; every array has its shape and dtype, magnitudes are finite and in [0, 1] (they
have unit 2-norm), norms finite and >= 0. Across shards: every environment appears exactly once in
every range block, and no shard file sits on disk without a manifest row. Prints one line per bad
shard, naming it and what is wrong, and exits 1 if there is any.
"""
from __future__ import annotations

import hashlib
import json
import multiprocessing
import os
import sys
from collections import Counter
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from .manifest import SHARDS, read_dataset, read_shards
from .atomic import TMP_MARK
from .shards import HEADER, MAG, NORM, from_npy, read_records, train_key


def check_shard(root: str, row: dict, info: dict) -> str | None:
    """What is wrong with one shard (None if nothing)."""
    path = Path(root) / row["path"]
    if not path.is_file():
        return "missing"
    data = path.read_bytes()
    if len(data) != row["bytes"]:
        return f"size {len(data)} bytes, manifest says {row['bytes']} (truncated or overwritten)"
    if hashlib.sha256(data).hexdigest() != row["sha256"]:
        return "sha256 differs from the manifest (corrupted)"
    n_f = len(info["freqs_hz"])
    try:
        records = list(read_records(data))
    except Exception as e:  # tarfile raises several types; any of them means a broken archive
        return f"unreadable tar: {e}"
    if len(records) != row["records"]:
        return f"{len(records)} records, manifest says {row['records']}"
    if row["kind"] == "train":
        expected = [train_key(e, row["block"]) for e in row["envs"]]
        if [k for k, _ in records] != expected:
            return "record keys differ from the environments of its group"
    samples = 0
    for key, members in records:
        try:
            header = json.loads(members[HEADER])
            mag, norm = from_npy(members[MAG]), from_npy(members[NORM])
        except Exception as e:
            return f"record {key}: unreadable ({e!r})"
        shape = (len(header["depths_m"]), len(header["ranges_m"]), n_f)
        if mag.dtype != np.float16 or mag.shape != shape or norm.shape != shape[:2]:
            return f"record {key}: magnitudes {mag.dtype} {mag.shape}, norms {norm.shape}; expected float16 {shape}"
        if not (np.isfinite(mag).all() and mag.min() >= 0 and mag.max() <= 1):
            return f"record {key}: magnitudes not finite or outside [0, 1]"
        if not (np.isfinite(norm).all() and norm.min() >= 0):
            return f"record {key}: norms not finite or negative"
        samples += shape[0] * shape[1]
    if samples != row["samples"]:
        return f"{samples} samples, manifest says {row['samples']}"
    return None


def verify(root, jobs: int | None = None) -> list[tuple[str, str]]:
    """(path, problem) for every bad shard of the dataset in root; empty if all is well."""
    root = Path(root)
    info = read_dataset(root)
    if not (root / SHARDS).is_file():
        return [(SHARDS, "missing: the job has not finished (rerun generate to complete it)")]
    rows = read_shards(root).to_pylist()
    problems = []
    # spawn, not fork: the caller may hold Ray's threads (forking those can deadlock)
    with ProcessPoolExecutor(jobs or os.cpu_count(), mp_context=multiprocessing.get_context("spawn")) as pool:
        for row, problem in zip(rows, pool.map(check_shard, [str(root)] * len(rows), rows, [info] * len(rows))):
            if problem:
                problems.append((row["path"], problem))
    problems += coverage(rows, info)
    listed = {r["path"] for r in rows}
    for sub in ("train", "eval"):
        for p in sorted((root / sub).rglob("*.tar*")):
            rel = p.relative_to(root).as_posix()
            if rel not in listed and TMP_MARK not in p.name:
                problems.append((rel, "on disk but not in the manifest"))
    return problems


def coverage(rows: list[dict], info: dict) -> list[tuple[str, str]]:
    """Every environment exactly once per range block."""
    problems = []
    for block in range(len(info["blocks"])):
        count = Counter(e for r in rows if r["kind"] == "train" and r["block"] == block for e in r["envs"])
        missing = info["n_environments"] - len(count)
        twice = sorted(e for e, n in count.items() if n > 1)
        if missing or twice:
            problems.append((f"train/b{block}",
                             f"{missing} environments missing, {len(twice)} more than once {twice[:5]}"))
    return problems


def add_arguments(p):
    p.add_argument("dir", help="dataset directory written by `python -m datagen generate`")
    p.add_argument("--jobs", type=int, default=None, help="processes (default: one per core)")


def run(args) -> int:
    problems = verify(args.dir, args.jobs)
    for path, problem in problems:
        print(f"BAD {path}: {problem}")
    if problems:
        print(f"verify: {len(problems)} problem(s) in {args.dir}", file=sys.stderr)
        return 1
    n = read_shards(args.dir).num_rows
    print(f"verify: {n} shards OK in {args.dir}")
    return 0
