"""requirements.lock pins every dependency that pyproject.toml declares, at one exact version."""
import re
from pathlib import Path

import tomllib

ROOT = Path(__file__).resolve().parent.parent


def test_lock_pins_every_declared_dependency_once():
    pins = re.findall(r"^([a-z0-9][a-z0-9._-]*)==([0-9][^\s;#]*)$", (ROOT / "requirements.lock").read_text(), re.M)
    names = [n for n, _ in pins]
    assert len(names) == len(set(names)) > 50
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    declared = project["dependencies"] + [d for extra in project["optional-dependencies"].values() for d in extra]
    for dep in declared:
        name = re.match(r"[A-Za-z0-9._-]+", dep).group(0).lower().replace("_", "-")
        assert name in names, f"{name} is in pyproject.toml but not in requirements.lock: run `make lock`"
    assert dict(pins)["torch"] == "2.13.0"  # no local label: a CUDA build of the release satisfies it
