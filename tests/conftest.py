"""Shared fixtures.

ray_local: one real local Ray for the whole session (2 CPUs, 200 MB object store, no dashboard).
RAY_AUTH_MODE=disabled keeps ray.init from writing an auth token. The Ray Job test
(tests/test_ray_job.py) runs its own head on other ports and stops only that head, so it may run
before, after or between the tests that use this one.

tiny_dataset: configs/tiny.yaml generated once through ray_local (with its evaluation sets); tests
that damage it work on a copy (`copy_dataset`).
"""
import os
import shutil
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="session")
def ray_local():
    os.environ["RAY_AUTH_MODE"] = "disabled"
    # Ray's tqdm support replaces builtins.print in the driver, which numba code that prints
    # (pykrak's, in the oracle tests of the same session) can then no longer compile
    os.environ["RAY_TQDM_PATCH_PRINT"] = "0"
    import ray
    ray.init(address="local", num_cpus=2, object_store_memory=200 * 2**20, include_dashboard=False,
             logging_level="WARNING", log_to_driver=False)
    yield ray
    ray.shutdown()


@pytest.fixture(scope="session")
def tiny_dataset(ray_local, tmp_path_factory):
    from datagen.generate import generate
    from datagen.grids import load_config
    root = tmp_path_factory.mktemp("tiny") / "data"
    summary = generate(load_config(ROOT / "configs" / "tiny.yaml"), root)
    return root, summary


@pytest.fixture
def copy_dataset(tiny_dataset, tmp_path):
    def make():
        dst = tmp_path / "copy"
        shutil.copytree(tiny_dataset[0], dst)
        return dst
    return make
