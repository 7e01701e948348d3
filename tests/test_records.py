"""The strict reader (datagen.dataset.records): what it refuses, and that `verify` and `Dataset` refuse the
same damaged or foreign shards with the same message."""
import io
import json
import os
import shutil
import subprocess
import sys
import tarfile
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from conftest import member, rewrite, tar_members

from datagen.common.errors import ConfigError, ShardError
from datagen.dataset.dataset import Dataset
from datagen.dataset.format import from_npy
from datagen.dataset.manifest import DATASET, SHARD_SCHEMA, SHARDS, read_shards
from datagen.dataset.records import Layout, read_records
from datagen.dataset.verify import verify

ROOT = Path(__file__).resolve().parent.parent
SHARD = "train/b3/00001.tar"  # ResNet50-2-2-R reads block 3


def plain(key, members):
    return [member(f"{key}.{ext}", data) for ext, data in members.items()]


def damaged_messages(root: Path) -> tuple[str, str]:
    """(verify's problem for SHARD, the reader's error for SHARD): they must agree."""
    problems = dict(verify(root, jobs=1))
    with pytest.raises(ShardError) as e:
        for _ in Dataset(root).records("ResNet50-2-2-R"):
            pass
    assert e.value.shard == SHARD
    return problems[SHARD], e.value.detail


def first_key(root):
    return tar_members(root / SHARD)[0][0]


@pytest.mark.parametrize("damage, expected", [
    ("symlink", "not a regular file"),
    ("foreign", "foreign member"),
    ("missing", "missing member"),
    ("oversize", "more than the"),
    ("shape", "expected float16"),
    ("nan", "values not finite or outside [0, 1]"),
    ("above-one", "values not finite or outside [0, 1]"),
    ("header", "unreadable header"),
])
def test_verify_and_reader_refuse_the_same_shards_with_the_same_message(copy_dataset, damage, expected):
    root = copy_dataset()
    k0 = first_key(root)

    def members_of(key, members):
        out = plain(key, members)
        if key != k0:
            return out
        if damage == "symlink":
            ti = tarfile.TarInfo(f"{key}.mag.npy")
            ti.type, ti.linkname = tarfile.SYMTYPE, "/etc/passwd"
            return [(ti, None)] + out[1:]
        if damage == "foreign":
            return out + [member(f"{key}.extra.npy", b"x")]
        if damage == "missing":
            return [m for m in out if not m[0].name.endswith(".norm.npy")]
        if damage == "oversize":
            return [member(f"{key}.json", b" " * (1 << 17))] + out[:-1]
        if damage == "shape":
            mag = from_npy(members["mag.npy"])[:, :-1]
            buf = io.BytesIO()
            np.save(buf, np.ascontiguousarray(mag))
            return [member(f"{key}.mag.npy", buf.getvalue())] + out[1:]
        if damage == "nan":
            mag = from_npy(members["mag.npy"]).copy()
            mag[0, 0, 3] = np.nan
            buf = io.BytesIO()
            np.save(buf, mag)
            return [member(f"{key}.mag.npy", buf.getvalue())] + out[1:]
        if damage == "above-one":
            mag = from_npy(members["mag.npy"]).copy()
            mag[1, 2, 3] = np.float16(1.001)
            buf = io.BytesIO()
            np.save(buf, mag)
            return [member(f"{key}.mag.npy", buf.getvalue())] + out[1:]
        if damage == "header":
            return out[:-1] + [member(f"{key}.json", b"{not json")]
        raise AssertionError(damage)

    rewrite(root, SHARD, members_of)
    by_verify, by_reader = damaged_messages(root)
    assert by_verify == by_reader and expected in by_reader, (by_verify, by_reader)
    assert f"record {k0}" in by_reader  # names the record (and the member, where there is one)
    # the CLI says it in one line, exit status 1
    r = subprocess.run([sys.executable, "-m", "datagen", "read", str(root), "--model", "ResNet50-2-2-R",
                        "--limit", "100000"], capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert r.returncode == 1 and r.stderr.strip().splitlines()[-1] == f"error: bad shard: {SHARD}: {by_reader}"


def test_truncated_shard_is_an_error_naming_the_member(tiny_dataset):
    root = tiny_dataset[0]
    data = (root / SHARD).read_bytes()
    info = json.loads((root / DATASET).read_text())
    with pytest.raises(ShardError) as e:
        list(read_records(io.BytesIO(data[:5000]), SHARD, Layout.train(info)))
    assert e.value.shard == SHARD and ("truncated" in str(e.value) or "unreadable tar" in str(e.value))


def test_skip_policy_drops_a_bad_shard_counts_it_and_goes_on(copy_dataset):
    root = copy_dataset()
    good = Dataset(root)
    n = sum(r.mag.shape[0] * r.mag.shape[1] for r in good.records("ResNet50-2-2-R"))
    assert n == good.samples_of("ResNet50-2-2-R")
    (root / SHARD).write_bytes((root / SHARD).read_bytes()[:3000])
    ds = Dataset(root, errors="skip")
    got = sum(r.mag.shape[0] * r.mag.shape[1] for r in ds.records("ResNet50-2-2-R"))
    assert got < n and len(ds.skipped) == 1 and ds.skipped[0].startswith(SHARD)


@pytest.mark.parametrize("name", ["pipe:touch /tmp/oceanloc-pwned", "../../etc/passwd", "/etc/passwd",
                                  "file:///etc/passwd", "case1/../../x"])
def test_no_path_leaves_the_dataset_or_runs_a_command(copy_dataset, name):
    root = copy_dataset()
    with pytest.raises(ConfigError):
        Dataset(root).eval_records(name)
    # a hostile manifest row is refused too, and nothing runs
    rows = read_shards(root).to_pylist()
    rows[0]["path"] = name
    pq.write_table(pa.Table.from_pylist(rows, schema=SHARD_SCHEMA), root / SHARDS)
    ds = Dataset(root)
    with pytest.raises(ShardError) as e:
        list(ds.read_shard(name))
    assert "dataset" in str(e.value)
    assert dict(verify(root, jobs=1))[name].startswith(("not a path inside", "leads out"))
    assert not os.path.exists("/tmp/oceanloc-pwned")


def test_a_link_out_of_the_dataset_is_refused(copy_dataset, tmp_path):
    root = copy_dataset()
    outside = tmp_path / "outside.tar"
    shutil.copy(root / SHARD, outside)
    (root / SHARD).unlink()
    (root / SHARD).symlink_to(outside)
    with pytest.raises(ShardError) as e:
        next(Dataset(root).read_shard(SHARD))
    assert "leads out of the dataset" in str(e.value)


def test_unfinished_or_foreign_datasets_are_refused_in_one_line(copy_dataset):
    root = copy_dataset()
    (root / SHARDS).unlink()
    for call in (lambda: Dataset(root), lambda: verify(root)):
        with pytest.raises(ConfigError) as e:
            call()
        assert "has not finished" in str(e.value)


def test_another_format_is_refused(tiny_dataset, tmp_path):
    root = tmp_path / "old"
    shutil.copytree(tiny_dataset[0], root)
    info = json.loads((root / DATASET).read_text())
    (root / DATASET).write_text(json.dumps({**info, "format": "oceanloc-shards/1"}))
    r = subprocess.run([sys.executable, "-m", "datagen", "verify", str(root)], capture_output=True, text=True,
                       cwd=ROOT, timeout=120)
    assert r.returncode == 2 and r.stderr.strip() == (
        "error: dataset.json format: got 'oceanloc-shards/1'; allowed: oceanloc-shards/2 (this version of datagen "
        "reads only that: regenerate the dataset)")


def test_counts_come_from_the_manifest(tiny_dataset):
    ds = Dataset(tiny_dataset[0])
    assert ds.samples_of("ResNet50-1") == 16 * 30 * 191
    assert ds.samples_of("ResNet50-2-4-D") == 16 * 30 * 61
    assert ds.shards("ResNet50-2-2-R") == [f"train/b{b}/{g:05d}.tar" for b in (1, 2, 3) for g in range(4)]


def test_every_record_names_its_engine(tiny_dataset):
    ds = Dataset(tiny_dataset[0])
    ids = {r.header["engine"] for r in ds.records()} | {r.header["engine"] for r in ds.eval_records("case1")}
    assert ids == {ds.info["engine"]["id"]}


def test_shards_are_webdataset_shards(tiny_dataset):
    """The format is WebDataset's: its own reader sees the same records and members."""
    import webdataset as wds
    root = tiny_dataset[0]
    ours = [(r.key, r.mag.shape) for r in Dataset(root).read_shard(SHARD)]
    theirs = [(s["__key__"], from_npy(s["mag.npy"]).shape, sorted(k for k in s if not k.startswith("__")))
              for s in wds.WebDataset(str(root / SHARD), shardshuffle=False, empty_check=False)]
    assert [(k, shape) for k, shape, _ in theirs] == ours
    assert all(members == ["json", "mag.npy", "norm.npy"] for *_, members in theirs)


def test_dataset_id_is_the_data_not_the_commit_that_resumed_it(copy_dataset):
    """A rerun of generate from a later checkout rewrites dataset.json with its commit: the dataset
    (and the models trained on it) keep their id; another shard does not."""
    from datagen.dataset.manifest import dataset_id
    root = copy_dataset()
    before = dataset_id(root)
    info = json.loads((root / DATASET).read_text())
    info["engine"]["commit"] = "0" * 40
    (root / DATASET).write_text(json.dumps(info))
    assert dataset_id(root) == before
    rows = read_shards(root).to_pylist()
    rows[3]["sha256"] = "f" * 64
    pq.write_table(pa.Table.from_pylist(rows, schema=SHARD_SCHEMA), root / SHARDS)
    assert dataset_id(root) != before
