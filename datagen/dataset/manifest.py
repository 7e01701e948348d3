"""The dataset's record of what is on disk: a journal while the job runs, Parquet when it is done.

    DIR/dataset.json               grid axes, positions, range blocks, models (datagen.generation.plan.Plan.dataset_info)
    DIR/manifest/journal.jsonl     one line per finished shard, appended (and fsynced) as shards finish
    DIR/manifest/shards.parquet    one row per shard: path, kind, group, block, records, samples, bytes, sha256, envs
    DIR/manifest/envs.parquet      one row per environment: env, group, and its grid parameters
    DIR/manifest/verified.json     written by a `verify` that found nothing wrong: the dataset id it checked

The journal is the job's memory across crashes: a rerun trusts only shards it lists (and then checks
their size and sha256). Query the Parquet files with pyarrow, pandas or DuckDB, e.g.
``duckdb.sql("select * from 'DIR/manifest/shards.parquet' where block = 3")``.
"""
from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from datagen.common.errors import ConfigError
from datagen.common.files import atomic_path, write_json
from datagen.dataset.format import FORMAT

JOURNAL = "manifest/journal.jsonl"
VERIFIED = "manifest/verified.json"
SHARDS = "manifest/shards.parquet"
ENVS = "manifest/envs.parquet"
DATASET = "dataset.json"

SHARD_SCHEMA = pa.schema([
    ("path", pa.string()),  # relative to DIR
    ("kind", pa.string()),  # train or eval
    ("group", pa.int64()),  # shard group (train), -1 for eval
    ("block", pa.int64()),  # range block (train), -1 for eval
    ("records", pa.int64()),
    ("samples", pa.int64()),
    ("bytes", pa.int64()),
    ("sha256", pa.string()),
    ("envs", pa.list_(pa.int64())),  # environment indices in record order (train)
])


def append_journal(root, rows: list[dict]):
    path = Path(root) / JOURNAL
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "a") as f:
        for row in rows:
            f.write(json.dumps(row, separators=(",", ":")) + "\n")
        f.flush()
        os.fsync(f.fileno())


def read_journal(root) -> dict[str, dict]:
    """path -> the latest journal row for it; a line torn by a crash is ignored."""
    path = Path(root) / JOURNAL
    rows = {}
    if path.is_file():
        for line in path.read_text().splitlines():
            try:
                row = json.loads(line)
            except json.JSONDecodeError:
                continue
            rows[row["path"]] = row
    return rows


def write_manifest(root, shard_rows: list[dict], plan):
    """Write both Parquet tables from the finished shards' rows and the plan's environment grid."""
    root = Path(root)
    shard_rows = sorted(shard_rows, key=lambda r: (r["kind"], r["group"], r["block"], r["path"]))
    shards = pa.Table.from_pylist([{f: r[f] for f in SHARD_SCHEMA.names} for r in shard_rows], schema=SHARD_SCHEMA)
    group = np.empty(plan.n_envs, np.int64)
    for g, envs in enumerate(plan.groups):
        group[envs] = g
    table = plan.config.grid.table()
    envs = pa.table({"env": np.arange(plan.n_envs), "group": group, **table})
    for name, t in ((SHARDS, shards), (ENVS, envs)):
        path = root / name
        with atomic_path(path) as tmp:
            pq.write_table(t, tmp)


def read_shards(root) -> pa.Table:
    return pq.read_table(Path(root) / SHARDS)


def read_envs(root) -> pa.Table:
    return pq.read_table(Path(root) / ENVS)


def read_dataset(root, finished: bool = True) -> dict:
    """dataset.json of the dataset in root, refused (one line, ConfigError) if there is none, if it
    is of another format, or, with `finished`, if its job has not written the manifest yet."""
    root = Path(root)
    path = root / DATASET
    if not path.is_file():
        raise ConfigError("dataset", str(root), f"a directory written by `python -m datagen generate` (no {DATASET})")
    try:
        info = json.loads(path.read_text())
    except (OSError, ValueError) as e:
        raise ConfigError("dataset", str(path), f"readable JSON ({e})") from None
    if not isinstance(info, dict) or info.get("format") != FORMAT:
        got = info.get("format") if isinstance(info, dict) else None
        raise ConfigError(f"{DATASET} format", got, f"{FORMAT} (this version of datagen reads only that: "
                                                    f"regenerate the dataset)")
    if finished and not (root / SHARDS).is_file():
        raise ConfigError("dataset", str(root), f"a finished dataset ({SHARDS} is missing: its generate job has "
                                                f"not finished; rerun the same command to complete it)")
    return info


def dataset_id(root) -> str:
    """The dataset's identity, 16 hex digits: sha256 of dataset.json but the commit that last wrote it
    (a resume from a later checkout rewrites it; the engine id already says which code made the
    numbers) and of the shard manifest's rows (so of every shard's sha256). A model bundle names the
    dataset it was trained on by it."""
    info = read_dataset(root)
    info["engine"] = {k: v for k, v in info["engine"].items() if k != "commit"}
    rows = read_shards(root).to_pylist()
    return hashlib.sha256(json.dumps([info, rows], sort_keys=True).encode()).hexdigest()[:16]


def mark_verified(root):
    write_json(Path(root) / VERIFIED, {"dataset_id": dataset_id(root)})


def is_verified(root) -> bool:
    """A `verify` found nothing wrong with the dataset as it is now."""
    path = Path(root) / VERIFIED
    try:
        return json.loads(path.read_text())["dataset_id"] == dataset_id(root)
    except (OSError, ValueError, KeyError):
        return False
