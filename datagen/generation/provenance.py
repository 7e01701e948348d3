"""Which code made a dataset: the package version, the commit when known, and the engine's identity.

The engine is everything that decides a stored number: the physics (datagen.physics: environment,
modes, field), the replica job that turns a field into stored samples (datagen.generation.replica),
and the float16 path and shard format (datagen.common.float16, datagen.dataset.format and writer).
Its identity is the package version, its numerical settings and a sha256 of those
source files, so an edit of the engine changes it even where no version was bumped. dataset.json
keeps all of it (`engine`); every record header keeps the short id (`engine`), and a resumed job
refuses a dataset whose engine differs.
"""
from __future__ import annotations

import functools
import hashlib
import json
import subprocess
from pathlib import Path

from datagen import __version__

_HERE = Path(__file__).resolve().parents[1]  # the datagen package
#: relative to the datagen package; moving one changes the engine id (bump __version__ with it)
ENGINE_FILES = ("physics/environment.py", "physics/modes.py", "physics/field.py", "generation/replica.py",
                "common/float16.py", "dataset/format.py", "dataset/writer.py")


def settings() -> dict:
    """The engine's numerical settings (the constants a reader of the numbers would ask for)."""
    from datagen.dataset import format as shards
    from datagen.physics import modes
    return {"cutoff_margin": modes.CUTOFF_MARGIN, "magnus_per_wavelength": modes.MAGNUS_PER_WAVELENGTH,
            "max_growth_per_sublayer": modes.MAX_GROWTH_PER_SUBLAYER, "newton_rtol": modes.NEWTON_RTOL,
            "phase": "float64", "field": "complex64", "stored": "float16 |p| per sample at unit 2-norm",
            "format": shards.FORMAT}


def commit() -> str | None:
    """The git commit of the package's checkout ('+dirty' if it has changes), None if not a checkout."""
    try:
        head = subprocess.run(["git", "-C", str(_HERE), "rev-parse", "HEAD"], capture_output=True, text=True,
                              timeout=10)
        if head.returncode != 0:
            return None
        dirty = subprocess.run(["git", "-C", str(_HERE), "status", "--porcelain", "--untracked-files=no", "."],
                               capture_output=True, text=True, timeout=10).stdout.strip()
        return head.stdout.strip() + ("+dirty" if dirty else "")
    except (OSError, subprocess.SubprocessError):
        return None


@functools.lru_cache(maxsize=1)
def _identity() -> dict:
    digest = hashlib.sha256()
    for name in ENGINE_FILES:
        digest.update(name.encode() + b"\0" + (_HERE / name).read_bytes())
    ident = {"version": __version__, "settings": settings(), "source_sha256": digest.hexdigest()}
    short = hashlib.sha256(json.dumps(ident, sort_keys=True).encode()).hexdigest()[:16]
    return {"id": f"{__version__}-{short}", **ident}


def engine_id() -> str:
    """The short id every record header carries: version and a digest of settings and sources."""
    return _identity()["id"]


def engine() -> dict:
    """dataset.json's `engine`: the id, version, settings, source digest, and the commit when known."""
    return {**_identity(), "commit": commit()}
