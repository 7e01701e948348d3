"""Shard format: WebDataset tar files of records, each record a block of samples sharing their labels.

A record holds the samples of one environment at every source depth and every range of one range
block (see `range_blocks`), as tar members named KEY.EXT:

  KEY.mag.npy    float16 (Z, R, F): |p| at the F frequencies, each sample (z, r) scaled to unit 2-norm
  KEY.norm.npy   float32 (Z, R): the 2-norm of |p| that was divided out (KRAKEN normalization, re 1 m)
  KEY.json       labels and provenance: environment index and parameters, block, depths_m, ranges_m

Sample (z, r) sits at depths_m[z], ranges_m[r]: labels are implicit, so a sample costs its 202 bytes
of magnitudes plus a share of the record's tar headers (about 210 bytes in all on the paper's grid).
Evaluation records add KEY.p.npy, the clean complex64 pressure (Z, R, F), and, where the set shapes
or corrupts it, KEY.spectrum.npy (|S(f)|, float32 (F,)) and KEY.noise.npy (complex64 (Z, R, F)).

Unit 2-norm keeps float16 in range (no element exceeds 1, and the largest is at least 1/sqrt(F),
so float16's absolute step near zero, 6e-8, is below 1e-6 of a sample's peak), and makes the SNR of
Eq. 13 a property of the noise alone: sigma^2 = 10^(-SNR/10). Measured cost of the float16 rounding
in the features (Eqs. 2-4) against float32: bench/results/generate.json, float16_feature_error.

Shards are written under a temporary name and renamed when complete, with fixed tar metadata, so
the same inputs give byte-identical shards (and sha256).
"""
from __future__ import annotations

import functools
import io
import json
import math
import tarfile

import numpy as np

from datagen.common.float16 import to_float16
from datagen.problem.labels import in_interval

FORMAT = "oceanloc-shards/2"  # 2: engine id in every header, evaluation layouts in dataset.json
MAG, NORM, HEADER = "mag.npy", "norm.npy", "json"

TAR_BLOCK = 512


def range_blocks(ranges_m, models) -> tuple[tuple[int, int], ...]:
    """Cut the range axis into maximal runs of ranges that the same set of models sees.

    Every model's interval is then a union of whole blocks, so a model reads exactly its samples.
    Returns (start, stop) index pairs. Table 3 gives 7 blocks: [1, 4), [4, 6], (6, 9), [9, 11],
    (11, 14), [14, 16], (16, 20] km.
    """
    ranges_m = np.asarray(ranges_m, float)
    seen = np.stack([in_interval(m, ranges_m) for m in models], axis=1)
    cuts = np.flatnonzero(np.any(seen[1:] != seen[:-1], axis=1)) + 1
    edges = [0, *cuts.tolist(), len(ranges_m)]
    return tuple(zip(edges[:-1], edges[1:]))


def train_key(env: int, block: int) -> str:
    return f"e{env:06d}-b{block}"


def unit_spectra(a) -> tuple[np.ndarray, np.ndarray]:
    """|p| samples (Z, R, F) float32 -> (float16 (Z, R, F) scaled to unit 2-norm, float32 (Z, R) norms).

    A sample with no field at all (norm 0) stays all zeros."""
    a = np.asarray(a, np.float32)
    norm = np.sqrt(np.einsum("zrf,zrf->zr", a, a))
    scale = np.divide(1.0, norm, out=np.zeros_like(norm), where=norm > 0)
    return to_float16(a * scale[..., None]), norm


def npy_header(a: np.ndarray) -> bytes:
    """The .npy header (format 1.0) of array a; the file is this header followed by a's C-order bytes."""
    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(buf, np.lib.format.header_data_from_array_1_0(np.asarray(a, order="C")))
    return buf.getvalue()


def from_npy(data) -> np.ndarray:
    """A read-only array viewing the .npy bytes `data` (no copy)."""
    head = bytes(data[:_NPY_HEAD_MAX])
    shape, fortran, dtype, offset = _npy_layout(head[:_npy_header_len(head)])
    flat = np.frombuffer(data, dtype, count=math.prod(shape), offset=offset)
    return flat.reshape(shape[::-1]).T if fortran else flat.reshape(shape)


_NPY_HEAD_MAX = 4096


def _npy_header_len(head: bytes) -> int:
    """Length of the .npy header (magic, version, length field, dict) at the start of head."""
    if head[:6] != b"\x93NUMPY" or head[6] not in (1, 2):
        raise ValueError("not a .npy array of format 1.0 or 2.0")
    if head[6] == 1:
        return 10 + int.from_bytes(head[8:10], "little")
    return 12 + int.from_bytes(head[8:12], "little")


@functools.lru_cache(maxsize=256)
def _npy_layout(header: bytes) -> tuple[tuple[int, ...], bool, np.dtype, int]:
    """(shape, Fortran order, dtype, data offset) of a .npy header; cached, since every record of a
    block has the same header and parsing one costs tens of microseconds."""
    f = io.BytesIO(header)
    read = {(1, 0): np.lib.format.read_array_header_1_0, (2, 0): np.lib.format.read_array_header_2_0}
    shape, fortran, dtype = read[np.lib.format.read_magic(f)](f)
    if dtype.hasobject:
        raise ValueError("object arrays are not stored")
    return shape, fortran, dtype, len(header)


def record_members(mag, norm, header: dict, **extra) -> dict:
    """The tar members of one record: extension -> bytes, or an array to be stored as EXT.npy
    (extra arrays go in as EXT.npy too)."""
    members = {MAG: mag, NORM: norm}
    members.update({f"{ext}.npy": a for ext, a in extra.items()})
    members[HEADER] = json.dumps(header, separators=(",", ":")).encode()
    return members


def member_size(data) -> int:
    """Bytes of a member's data: bytes as they are, an array as .npy."""
    return len(npy_header(data)) + data.nbytes if isinstance(data, np.ndarray) else len(data)


def member_bytes(size: int) -> int:
    """Bytes a tar member of `size` bytes takes in the archive (header + padded data)."""
    return TAR_BLOCK + -(-size // TAR_BLOCK) * TAR_BLOCK


def archive_bytes(member_sizes) -> int:
    """Bytes of a tar archive holding members of these sizes, as tarfile writes it (end marker and
    padding to its 10240-byte record size included)."""
    body = sum(member_bytes(s) for s in member_sizes) + 2 * TAR_BLOCK
    return -(-body // tarfile.RECORDSIZE) * tarfile.RECORDSIZE


def tar_header(name: str, size: int) -> bytes:
    """The USTAR header of a regular file (mode 644, owner 0, mtime 0): the bytes that
    tarfile.TarInfo.tobuf(USTAR_FORMAT) makes, four times faster (this runs 21 times per environment)."""
    n = name.encode("ascii")
    if len(n) > 100:
        raise ValueError(f"tar member name longer than 100 bytes: {name}")
    h = bytearray(TAR_BLOCK)
    h[:len(n)] = n
    # mode, uid, gid, size, mtime, and the checksum field as blanks while summing
    h[100:156] = b"0000644\x000000000\x000000000\x00%011o\x0000000000000\x00        " % size
    h[156] = ord("0")  # regular file
    h[257:265] = b"ustar\x0000"
    h[148:156] = b"%06o\x00 " % sum(h)
    return bytes(h)


