"""Position grids, the environment grid of Table 2 and the run configuration (configs/*.yaml).

A config file holds (every key required unless noted; a [lower, upper, count] triple means `count`
uniformly spaced values from lower to upper inclusive, count 1 meaning lower == upper)::

    base: paper.yaml          # optional: start from this file (relative path) and replace whole top-level keys
    n_environments: 139392    # must equal the product of the grid counts
    water: {ssp: [[0, 1480], [73, 1480]], density: 1.0, attenuation: 0.0}   # shared by every environment
                              # (with grid.water.ssp: by the validation and test environments only)
    receiver_height: 0.2      # m above the bottom, shared
    grid:                     # Table 2 training set: one triple per parameter
      water: {depth: [68, 73, 11]}
      sediment: {thickness: [...], speed: [...], density: [...], attenuation: [...]}
      basement: {speed: [...], density: [...], attenuation: [...]}
                              # optional grid.water.ssp: a profile prior, one profile drawn per
                              # environment in place of water.ssp (datagen.problem.profiles)
    positions: {freqs_hz: [100, 200, 101], source_depths_m: [2, 60, 30], ranges_km: [1, 20, 191]}
    validation: {water: {depth: 69}, sediment: {...}, basement: {...}}    # one environment
    test_cases: {case1: {...}, ...}                                       # named environments
    labels: {step1_edges_km: [1, 5, 10, 15, 20], range_step_km: 0.1, depth_classes_m: [2, 60, 30]}
    models: [{name: ResNet50-1, task: interval, range_km: [1, 20], classes: 4}, ...]   # Table 3
    generate: {...}           # optional, not checked here: exposed raw as Config.generate

Environments (validation, test cases) use the Environment YAML layout; the shared `water` and
`receiver_height` fill in what they leave out. Everything is checked on load and a bad value raises
ConfigError naming its field (e.g. grid.sediment.speed, positions.source_depths_m).

The environment index is mixed radix over the grid parameters in Table 2 order (water depth most
significant, basement attenuation least), i.e. numpy C order over `EnvironmentGrid.shape`.
"""
from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from datagen.common.config_files import read_yaml, resolve_config
from datagen.common.errors import ConfigError, check_keys
from datagen.physics.environment import Environment
from datagen.problem.labels import ModelSpec, step2_models
from datagen.problem.profiles import ProfilePrior, profile


def _frozen(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


#: Default position grids (Table 2 / Sec. III A), built from integers so the values are exact.
FREQS_HZ = _frozen(np.arange(100, 201) * 1.0)  # 101 frequencies, 1 Hz apart
SOURCE_DEPTHS_M = _frozen(np.arange(1, 31) * 2.0)  # 2 .. 60 m every 2 m (30)
RANGES_M = _frozen(np.arange(10, 201) * 100.0)  # 1 .. 20 km every 0.1 km (191)

#: Grid parameters in Table 2 order: (YAML section, key, Environment field).
GRID_PARAMETERS = (
    ("water", "depth", "water_depth_m"),
    ("sediment", "thickness", "sediment_thickness_m"),
    ("sediment", "speed", "sediment_speed_m_s"),
    ("sediment", "density", "sediment_density_g_cm3"),
    ("sediment", "attenuation", "sediment_attenuation_db_wl"),
    ("basement", "speed", "basement_speed_m_s"),
    ("basement", "density", "basement_density_g_cm3"),
    ("basement", "attenuation", "basement_attenuation_db_wl"),
)
_REQUIRED = ("n_environments", "water", "receiver_height", "grid", "positions", "validation",
             "test_cases", "labels", "models")
_OPTIONAL = ("base", "generate")


class EnvironmentGrid:
    """The Cartesian product of one value axis per grid parameter; `fixed` holds the shared
    Environment fields (ssp, water_density_g_cm3, water_attenuation_db_wl, receiver_height_m).
    With a profile prior (datagen.problem.profiles) each environment's ssp is its own draw instead
    of fixed["ssp"], and its parameters carry the draw's (ssp_* columns)."""

    def __init__(self, axes: Mapping[str, np.ndarray], fixed: Mapping, profiles: ProfilePrior | None = None):
        self.axes = {name: _frozen(np.array(axes[name], float)) for _, _, name in GRID_PARAMETERS}
        self.fixed = dict(fixed)
        self.profiles = profiles
        self.names = tuple(self.axes)
        self.shape = tuple(len(a) for a in self.axes.values())

    def __len__(self) -> int:
        return int(np.prod(self.shape))

    def parameters(self, i: int) -> dict[str, float]:
        """Environment field -> value of environment i (and its profile's parameters, if drawn)."""
        if not (isinstance(i, (int, np.integer)) and 0 <= i < len(self)):
            raise ConfigError("environment index", i, f"an integer in [0, {len(self) - 1}]")
        idx = np.unravel_index(int(i), self.shape)
        params = {name: float(self.axes[name][j]) for name, j in zip(self.names, idx)}
        return {**params, **self.profiles.draw(int(i))} if self.profiles else params

    def environment(self, i: int) -> Environment:
        params = self.parameters(i)
        fixed = {**self.fixed, "ssp": profile(params)} if self.profiles else self.fixed
        return Environment(**{n: params[n] for n in self.names}, **fixed)

    def table(self) -> dict[str, np.ndarray]:
        """Environment field (and ssp_* column) -> value of every environment (float64, index order)."""
        idx = np.unravel_index(np.arange(len(self)), self.shape)
        table = {name: self.axes[name][j] for name, j in zip(self.names, idx)}
        return {**table, **self.profiles.table(len(self))} if self.profiles else table

    def index_of(self, params):
        """Inverse of `parameters`: a mapping (or an Environment) with a value for every grid
        parameter (scalars give an int, arrays an int64 array). Off-grid values raise ConfigError."""
        get = params.get if isinstance(params, Mapping) else lambda k: getattr(params, k, None)
        idx = []
        for name in self.names:
            if get(name) is None:
                raise ConfigError(name, "missing", "a value for every grid parameter")
            v = np.asarray(get(name), float)
            axis = self.axes[name]
            j = np.abs(v[..., None] - axis).argmin(axis=-1)
            off = ~np.isclose(axis[j], v, rtol=1e-9, atol=0)
            if np.any(off):
                raise ConfigError(name, float(v[off].flat[0]), f"a grid value, one of {axis.tolist()}")
            idx.append(j)
        flat = np.ravel_multi_index(tuple(idx), self.shape)
        return int(flat) if np.ndim(flat) == 0 else flat.astype(np.int64)


@dataclass(frozen=True, eq=False)
class Config:
    path: Path
    grid: EnvironmentGrid
    freqs_hz: np.ndarray
    source_depths_m: np.ndarray
    ranges_m: np.ndarray
    validation: Environment
    test_cases: dict[str, Environment]
    models: tuple[ModelSpec, ...]
    generate: dict = field(default_factory=dict)

    def model(self, name: str) -> ModelSpec:
        for m in self.models:
            if m.name == name:
                return m
        raise ConfigError("model", name, f"one of {[m.name for m in self.models]}")


def load_config(path) -> Config:
    """Read and check a config file; `path` may also be a bare name in configs/ ('paper', 'tiny')."""
    path = resolve_config(path)
    raw = read_yaml(path)
    check_keys("", raw, _REQUIRED, _OPTIONAL)
    shared = _shared(raw)
    grid = _grid(raw["grid"], shared)
    claimed = raw["n_environments"]
    if isinstance(claimed, bool) or not isinstance(claimed, int) or claimed != len(grid):
        raise ConfigError("n_environments", claimed,
                          f"{len(grid)}, the product of the grid counts {' x '.join(map(str, grid.shape))}")
    check_keys("positions", raw["positions"], ("freqs_hz", "source_depths_m", "ranges_km"))
    pos = raw["positions"]
    freqs_hz = uniform("positions.freqs_hz", pos["freqs_hz"])
    source_depths_m = uniform("positions.source_depths_m", pos["source_depths_m"])
    ranges_m = uniform("positions.ranges_km", pos["ranges_km"], scale=1e3)
    for name, values in (("freqs_hz", freqs_hz), ("source_depths_m", source_depths_m), ("ranges_km", ranges_m)):
        if values[0] <= 0:
            raise ConfigError(f"positions.{name}", pos[name], "a lower bound > 0")
    validation = _environment("validation", raw["validation"], shared)
    if not isinstance(raw["test_cases"], Mapping):
        raise ConfigError("test_cases", raw["test_cases"], "a mapping: name -> environment")
    test_cases = {str(k): _environment(f"test_cases.{k}", v, shared) for k, v in raw["test_cases"].items()}
    shallowest = min([("grid.water.depth", grid.axes["water_depth_m"][0]), ("validation", validation.water_depth_m)]
                     + [(f"test_cases.{k}", e.water_depth_m) for k, e in test_cases.items()], key=lambda t: t[1])
    if source_depths_m[-1] >= shallowest[1]:
        raise ConfigError("positions.source_depths_m", pos["source_depths_m"],
                          f"sources shallower than the shallowest water depth, {shallowest[1]:g} m ({shallowest[0]})")
    models = _models(raw["labels"], raw["models"])
    step1 = next(m for m in models if m.task == "interval")
    depth = next(m for m in models if m.task == "depth")
    _within("positions.ranges_km", ranges_m, step1.interval_m, 1e3, "km", "the step-1 span")
    _within("positions.source_depths_m", source_depths_m, (depth.first_m, depth.last_m), 1.0, "m", "the depth classes")
    generate = raw.get("generate") or {}
    if not isinstance(generate, Mapping):
        raise ConfigError("generate", generate, "a mapping")
    return Config(path=path, grid=grid, freqs_hz=freqs_hz, source_depths_m=source_depths_m, ranges_m=ranges_m,
                  validation=validation, test_cases=test_cases, models=models, generate=dict(generate))


def uniform(field: str, spec, scale: float = 1.0) -> np.ndarray:
    """[lower, upper, count] -> `count` uniformly spaced values times `scale` (read-only float64).

    Values are rounded to 12 significant digits, so decimal grids give the floats one would type
    (1.6, not 1.6000000000000001)."""
    ok = isinstance(spec, (list, tuple)) and len(spec) == 3 and all(
        isinstance(v, (int, float)) and not isinstance(v, bool) for v in spec)
    if not ok:
        raise ConfigError(field, spec, "[lower, upper, count]")
    lo, hi, n = spec
    if not isinstance(n, int) or n < 1:
        raise ConfigError(f"{field}.count", n, "an integer >= 1")
    if not lo <= hi or not np.isfinite([lo, hi]).all():
        raise ConfigError(field, spec, "finite bounds with lower <= upper")
    if (n == 1) != (lo == hi):
        raise ConfigError(field, spec, "count 1 exactly when lower == upper")
    values = np.linspace(lo * scale, hi * scale, n)
    return _frozen(np.array([float(f"{v:.12g}") for v in values]))


def _shared(raw: dict) -> dict:
    """The shared Environment YAML parts: water (without depth) and receiver_height."""
    check_keys("water", raw["water"], ("ssp",), ("density", "attenuation"))
    return {"water": dict(raw["water"]), "receiver_height": raw["receiver_height"]}


def _environment(where: str, d, shared: dict) -> Environment:
    """An Environment from its YAML layout, the shared parts filling in what it leaves out."""
    if not isinstance(d, Mapping):
        raise ConfigError(where, d, "an environment mapping (water, sediment, basement)")
    water = d.get("water") or {}
    if not isinstance(water, Mapping):
        raise ConfigError(f"{where}.water", water, "a mapping (depth, optionally ssp, density, attenuation)")
    merged = {**shared, **d, "water": {**shared["water"], **water}}
    try:
        return Environment.from_dict(merged)
    except ConfigError as e:
        raise ConfigError(_origin(where, e.field, d, shared), e.value, e.allowed) from None


def _origin(where: str, field: str, d: Mapping, shared: dict) -> str:
    """The config field of an Environment error: a shared value keeps its own name (water.ssp[1].depth),
    anything else gets the environment's prefix (validation.sediment.speed)."""
    section, _, rest = field.partition(".")
    key = re.split(r"[.\[]", rest)[0]

    def has(m: Mapping) -> bool:
        return section in m and (not key or (isinstance(m[section], Mapping) and key in m[section]))

    return field if has(shared) and not has(d) else f"{where}.{field}"


def _grid(raw, shared: dict) -> EnvironmentGrid:
    check_keys("grid", raw, ("water", "sediment", "basement"))
    axes = {}
    for section, key, name in GRID_PARAMETERS:
        optional = ("ssp",) if section == "water" else ()
        check_keys(f"grid.{section}", raw[section], [k for s, k, _ in GRID_PARAMETERS if s == section], optional)
        axes[name] = uniform(f"grid.{section}.{key}", raw[section][key])
    profiles = None
    if "ssp" in raw["water"]:
        profiles = ProfilePrior.from_dict(raw["water"]["ssp"], "grid.water.ssp",
                                          floor_m_s=float(axes["sediment_speed_m_s"][0]))

    def corner(c: int) -> Environment:
        layout = {}
        for section, key, name in GRID_PARAMETERS:
            layout.setdefault(section, {})[key] = float(axes[name][c])
        return _environment("grid", layout, shared)

    # Environment checks its fields one by one, so the two corners vouch for the whole grid.
    low, _ = corner(0), corner(-1)
    fixed = {"ssp": low.ssp, "water_density_g_cm3": low.water_density_g_cm3,
             "water_attenuation_db_wl": low.water_attenuation_db_wl, "receiver_height_m": low.receiver_height_m}
    return EnvironmentGrid(axes, fixed, profiles)


def _models(labels, rows) -> tuple[ModelSpec, ...]:
    check_keys("labels", labels, ("step1_edges_km", "range_step_km", "depth_classes_m"))
    edges_m = _km_list("labels.step1_edges_km", labels["step1_edges_km"])
    step_km = labels["range_step_km"]
    if isinstance(step_km, bool) or not isinstance(step_km, (int, float)) or not step_km > 0:
        raise ConfigError("labels.range_step_km", step_km, "a number > 0 (km)")
    step_m = float(f"{step_km * 1e3:.12g}")
    depths = uniform("labels.depth_classes_m", labels["depth_classes_m"])
    if len(depths) < 2:
        raise ConfigError("labels.depth_classes_m", labels["depth_classes_m"], "a count >= 2")
    if not isinstance(rows, list) or not rows:
        raise ConfigError("models", rows, "a list of {name, task, range_km, classes}")
    models = []
    for i, row in enumerate(rows):
        check_keys(f"models[{i}]", row, ("name", "task", "range_km", "classes"))
        interval_m = _km_list(f"models.{row['name']}.range_km", row["range_km"], length=2)
        classes = {"interval": {"edges_m": edges_m},
                   "range": {"first_m": interval_m[0], "last_m": interval_m[1], "step_m": step_m},
                   "depth": {"first_m": float(depths[0]), "last_m": float(depths[-1]),
                             "step_m": float(depths[1] - depths[0])}}.get(row["task"], {})
        models.append(ModelSpec(name=str(row["name"]), task=row["task"], interval_m=interval_m,
                                n_classes=row["classes"], **classes))
    names = [m.name for m in models]
    if len(set(names)) != len(names):
        raise ConfigError("models", names, "unique names")
    if [m.task for m in models].count("interval") != 1:
        raise ConfigError("models", names, "exactly one step-1 (task interval) model")
    for k in range(len(edges_m) - 1):
        step2_models(models, k)  # every step-1 class must have its range and depth model
    return tuple(models)


def _km_list(field: str, values, length: int | None = None) -> tuple[float, ...]:
    """A list of increasing ranges in km (at least 2, or exactly `length`) -> m, 12 significant digits."""
    ok = isinstance(values, list) and len(values) >= 2 and (length is None or len(values) == length) and all(
        isinstance(v, (int, float)) and not isinstance(v, bool) for v in values) and all(np.diff(values) > 0)
    if not ok:
        n = f"{length}" if length else "at least 2"
        raise ConfigError(field, values, f"a list of {n} increasing ranges (km)")
    return tuple(float(f"{v * 1e3:.12g}") for v in values)


def _within(field: str, values: np.ndarray, bounds, scale: float, unit: str, what: str):
    lo, hi = bounds
    if values[0] < lo - 1e-6 or values[-1] > hi + 1e-6:
        raise ConfigError(field, [values[0] / scale, values[-1] / scale],
                          f"values within {what}, [{lo / scale:g}, {hi / scale:g}] {unit}")


MAX_GRID_POINTS = 100_000


def grid_spec(field: str, spec: str) -> np.ndarray:
    """'lo:hi:step' (inclusive) -> values as typed (rounded to 12 significant digits)."""
    try:
        lo, hi, step = (float(s) for s in spec.split(":"))
    except ValueError:
        raise ConfigError(field, spec, "LO:HI:STEP, three numbers") from None
    if not np.isfinite([lo, hi, step]).all() or not step > 0 or hi < lo:
        raise ConfigError(field, spec, "finite LO:HI:STEP with STEP > 0 and HI >= LO")
    n = int(np.floor((hi - lo) / step + 1e-9)) + 1
    if n > MAX_GRID_POINTS:
        raise ConfigError(field, spec, f"at most {MAX_GRID_POINTS:,} points")
    return uniform(field, [lo, lo + step * (n - 1), n]) if n > 1 else np.array([lo])
