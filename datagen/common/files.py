"""Files written whole or not at all, and their digests.

Every file the project writes goes under a temporary name in the same folder and is renamed on
success (`atomic_path`, `write_json`), so a reader never sees half a file and an existing file
survives a failed write.
"""
from __future__ import annotations

import contextlib
import hashlib
import json
import os
import uuid
from pathlib import Path

TMP_MARK = ".tmp-"  # in the name of every file still being written; a dead writer's leftovers carry it


@contextlib.contextmanager
def atomic_path(path):
    """Yield a temporary path beside `path` (same suffix); rename it to `path` if the block succeeds,
    delete it if the block raises. Readers never see half a file, and an existing `path` survives
    a failed write."""
    path = Path(path)
    tmp = path.with_name(f"{path.stem}{TMP_MARK}{uuid.uuid4().hex[:12]}{path.suffix}")
    try:
        yield tmp
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_text(path, text: str):
    """Write a text file atomically (temporary name, then rename)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(path) as tmp:
        tmp.write_text(text)


def write_bytes(path, data: bytes):
    """Write a binary file atomically (temporary name, then rename)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)


def write_json(path, obj):
    """Write JSON atomically (temporary name, then rename)."""
    write_text(path, json.dumps(obj, indent=1) + "\n")


def sha256_file(path, chunk: int = 1 << 22) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        while block := f.read(chunk):
            h.update(block)
    return h.hexdigest()
