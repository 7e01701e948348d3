"""Reading config files (grid configs, training configs): YAML with an optional `base` file merged
in, found by path or by a bare name in configs/."""
from __future__ import annotations

from pathlib import Path

import yaml

from datagen.common.errors import ConfigError

# configs/ of the checkout, else the copy installed inside the package (pyproject: datagen.configs)
_CHECKOUT_CONFIGS = Path(__file__).resolve().parents[2] / "configs"
CONFIG_DIR = _CHECKOUT_CONFIGS if (_CHECKOUT_CONFIGS / "paper.yaml").is_file() else Path(__file__).resolve().parents[1] / "configs"


def resolve_config(path, folder: Path = CONFIG_DIR) -> Path:
    """A config file's path: `path` itself, or a bare name ('paper', 'tiny') in folder."""
    p = Path(path)
    if not p.is_file() and p.suffix == "" and (folder / f"{p}.yaml").is_file():
        return folder / f"{p}.yaml"
    if not p.is_file():
        raise ConfigError("config", str(path), f"an existing YAML file or a name in {folder}")
    return p


def read_yaml(path: Path, deep: bool = False, seen: tuple = ()) -> dict:
    """A config file's top-level mapping with its `base` file merged in (this file's keys win;
    with deep, nested mappings merge key by key too)."""
    if path.resolve() in seen:
        raise ConfigError("base", str(path), "no cycle of base files")
    try:
        raw = yaml.safe_load(path.read_text())
    except yaml.YAMLError as e:
        raise ConfigError("config", str(path), f"valid YAML ({e})") from None
    if not isinstance(raw, dict):
        raise ConfigError("config", str(path), "a YAML mapping at the top level")
    if "base" not in raw:
        return raw
    base = path.parent / str(raw.pop("base"))
    if not base.is_file():
        raise ConfigError("base", str(base), "an existing YAML file (relative to the config)")
    return merge(read_yaml(base, deep, seen + (path.resolve(),)), raw, deep)


def merge(base: dict, over: dict, deep: bool) -> dict:
    """base with over's keys winning; with deep, nested mappings merge key by key."""
    out = dict(base)
    for k, v in over.items():
        out[k] = merge(base[k], v, deep) if deep and isinstance(v, dict) and isinstance(base.get(k), dict) else v
    return out
