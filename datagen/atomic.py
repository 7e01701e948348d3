"""Write a file whole or not at all: under a temporary name in the same folder, renamed on success."""
from __future__ import annotations

import contextlib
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
