"""Writing shards of the format (datagen.dataset.format): one tar at a time, atomically, hashed as written."""
from __future__ import annotations

import hashlib
import os
import tarfile
import uuid
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from datagen.common.files import TMP_MARK
from datagen.dataset.format import TAR_BLOCK, npy_header, tar_header


@dataclass(frozen=True)
class ShardInfo:
    path: Path
    records: int
    samples: int
    bytes: int
    sha256: str


class ShardWriter:
    """Write one shard atomically: members go to `path` + '.tmp-<job>-<unique>', which is renamed to
    `path` on a clean close and deleted if the block raises. A reader (or a resumed job) never sees
    half a shard under the final name.

    No fsync: the rename is atomic against a crash of the writer, and against a crash of the machine
    the job does not trust a file's name but its journal row, whose size and sha256 a rerun checks.

        with ShardWriter(path) as w:
            w.add(key, record_members(...), samples)
        info = w.info
    """

    def __init__(self, path, job: str = ""):
        self.path = Path(path)
        self.tmp = self.path.with_name(f"{self.path.name}{TMP_MARK}{job}-{uuid.uuid4().hex[:12]}")
        self.info: ShardInfo | None = None
        self._records = self._samples = 0

    def __enter__(self) -> "ShardWriter":
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file = open(self.tmp, "wb")
        self._hash = hashlib.sha256()
        self._offset = 0
        return self

    def add(self, key: str, members: dict, samples: int):
        """Append one record: members as from `record_members` (extension -> bytes or array)."""
        for ext, data in members.items():
            if isinstance(data, np.ndarray):  # written from the array's memory: no serialized copy
                data = np.asarray(data, order="C")  # (ascontiguousarray would make 0-d arrays 1-d)
                pieces = [npy_header(data), memoryview(data).cast("B")]
            else:
                pieces = [data]
            size = sum(len(p) for p in pieces)
            for p in (tar_header(f"{key}.{ext}", size), *pieces, bytes(-size % TAR_BLOCK)):
                self._put(p)
        self._records += 1
        self._samples += samples

    def _put(self, b):
        self._hash.update(b)
        self._file.write(b)
        self._offset += len(b)

    def __exit__(self, exc_type, exc, tb):
        try:
            try:
                if exc_type is None:  # end-of-archive marker and padding, as tarfile.TarFile.close writes them
                    self._put(bytes(2 * TAR_BLOCK))
                    self._put(bytes(-self._offset % tarfile.RECORDSIZE))
            finally:
                self._file.close()
            if exc_type is None:
                os.replace(self.tmp, self.path)
        except BaseException:
            self.tmp.unlink(missing_ok=True)  # a failed finish (disk full) leaves nothing behind
            raise
        if exc_type is not None:
            self.tmp.unlink(missing_ok=True)
            return False
        self.info = ShardInfo(self.path, self._records, self._samples, self._offset, self._hash.hexdigest())
        return False
