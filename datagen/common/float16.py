"""float16 <-> float32 conversion through torch's vectorized (F16C) kernels.

numpy 2.4 converts element by element: ~4.6 ns per value to float16 and ~2 ns back on this
machine, slower than computing a replica's features; torch converts the same arrays bit-exactly
(round to nearest even) about 16x faster. Arrays are shared with torch, not copied in.
"""
from __future__ import annotations

import warnings

import numpy as np


def _torch():
    import torch  # deferred: importing torch costs about a second

    return torch


def _shared(x):
    """x as a tensor without a copy; a read-only array (a memory-mapped shard) is only read."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="The given NumPy array is not writable")
        return _torch().from_numpy(x)


def to_float16(x) -> np.ndarray:
    """float32 array -> float16 array (same shape), IEEE round to nearest even."""
    return _shared(np.ascontiguousarray(x, dtype=np.float32)).to(_torch().float16).numpy()


def to_float32(h) -> np.ndarray:
    """float16 array -> float32 array (same shape), exact."""
    return _shared(np.ascontiguousarray(h, dtype=np.float16)).to(_torch().float32).numpy()
