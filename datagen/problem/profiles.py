"""A sound-speed profile prior for the training grid: a family of water columns with a few physical
parameters, one profile drawn per environment (the paper's first limitation, Sec. V: it trains on one
isovelocity column, and a real ocean refracts).

The family, `thermocline` (what a shelf sea shows over a year: a mixed layer over a linear
thermocline, isothermal water below; winter's upward-refracting column is the same shape with a
negative jump and the mixed layer gone)::

    c(z) = bottom + surface_delta          for z <= mixed_layer
           linear down to `bottom`         for mixed_layer <= z <= mixed_layer + thermocline
           bottom                          below (Environment holds the last speed to the seabed,
                                           and cuts a profile that runs past it)

Config (a grid config's `grid.water.ssp`; every span [lower, upper], drawn uniformly)::

    ssp:
      family: thermocline
      seed: 19                        # the draws: environment i's profile comes from (seed, i) alone
      surface_delta_m_s: [-20, 50]    # surface minus bottom speed (m/s): > 0 summer, < 0 winter
      mixed_layer_m: [0, 30]          # m
      thermocline_m: [5, 80]          # m, thickness of the linear part
      bottom_m_s: [1470, 1495]        # m/s

A profile per environment, not an axis: the grid keeps its size and every environment a profile of
its own, so the networks never see two environments that differ only in the water column. The draw
depends on (seed, environment index) only, so a resume, a Ray worker or a reader rebuilding the
grid from dataset.json gets the same profile without any state.
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from datagen.common.errors import ConfigError, check_keys, check_seed

FAMILY = "thermocline"
#: parameter -> (unit, the physical bounds a span must lie in)
PARAMETERS = {
    "surface_delta_m_s": ("m/s", (-60.0, 60.0)),
    "mixed_layer_m": ("m", (0.0, 200.0)),
    "thermocline_m": ("m", (1.0, 500.0)),
    "bottom_m_s": ("m/s", (1400.0, 1560.0)),
}
#: the manifest's and the record headers' column of each parameter
COLUMNS = {name: f"ssp_{name}" for name in PARAMETERS}
#: sea water's sound speed in a shelf sea, the bound on any speed of a profile (m/s)
SEAWATER_M_S = (1400.0, 1600.0)


@dataclass(frozen=True)
class ProfilePrior:
    seed: int
    spans: dict  # parameter -> (lo, hi)

    def draw(self, i: int) -> dict[str, float]:
        """Environment i's parameters (COLUMNS names): the same for the same (seed, i), whoever asks."""
        return self.sample(np.random.default_rng([self.seed, int(i)]))

    def sample(self, rng: np.random.Generator) -> dict[str, float]:
        """One draw of the prior from rng (an evaluation suite's in-prior profiles, say)."""
        return {COLUMNS[n]: float(rng.uniform(*self.spans[n])) for n in PARAMETERS}

    def table(self, n: int) -> dict[str, np.ndarray]:
        """COLUMNS name -> the value of every environment 0..n-1."""
        rows = [self.draw(i) for i in range(n)]
        return {c: np.array([r[c] for r in rows]) for c in COLUMNS.values()}

    def to_dict(self) -> dict:
        return {"family": FAMILY, "seed": self.seed, **{n: list(self.spans[n]) for n in PARAMETERS}}

    @classmethod
    def from_dict(cls, raw, where: str = "grid.water.ssp", floor_m_s: float | None = None) -> "ProfilePrior":
        """Check a prior; `floor_m_s` (the grid's slowest sediment) bounds every speed from above: water
        faster than its seabed traps no mode."""
        if not isinstance(raw, Mapping):
            raise ConfigError(where, raw, f"a mapping: family, seed and a [lower, upper] span of each of {list(PARAMETERS)}")
        check_keys(where, raw, ("family", "seed", *PARAMETERS))
        if raw["family"] != FAMILY:
            raise ConfigError(f"{where}.family", raw["family"], f"'{FAMILY}' (the one family this version draws)")
        seed = check_seed(f"{where}.seed", raw["seed"])
        spans = {}
        for name, (unit, (lo_ok, hi_ok)) in PARAMETERS.items():
            span = raw[name]
            ok = isinstance(span, list | tuple) and len(span) == 2 and all(
                isinstance(v, int | float) and not isinstance(v, bool) and np.isfinite(v) for v in span)
            if not ok or not span[0] <= span[1]:
                raise ConfigError(f"{where}.{name}", span, f"[lower, upper] in {unit}, lower <= upper")
            if span[0] < lo_ok or span[1] > hi_ok:
                raise ConfigError(f"{where}.{name}", list(span), f"a span within [{lo_ok:g}, {hi_ok:g}] {unit}")
            spans[name] = (float(span[0]), float(span[1]))
        top = (spans["bottom_m_s"][0] + spans["surface_delta_m_s"][0], spans["bottom_m_s"][1] + spans["surface_delta_m_s"][1])
        lo, hi = SEAWATER_M_S
        if top[0] < lo or top[1] > hi:
            raise ConfigError(f"{where}.surface_delta_m_s", list(spans["surface_delta_m_s"]),
                              f"a jump that keeps the surface speed (bottom_m_s + surface_delta_m_s, "
                              f"{top[0]:g} to {top[1]:g} m/s) within sea water's [{lo:g}, {hi:g}] m/s")
        fastest = max(top[1], spans["bottom_m_s"][1])
        if floor_m_s is not None and fastest >= floor_m_s:
            raise ConfigError(where, f"speeds up to {fastest:g} m/s",
                              f"water slower than the grid's slowest sediment, {floor_m_s:g} m/s (else no mode is trapped)")
        return cls(seed, spans)


def profile(params: Mapping) -> tuple:
    """The SSP ((depth m, speed m/s), ...) of one draw (COLUMNS names, as `draw` gives them)."""
    bottom = params[COLUMNS["bottom_m_s"]]
    top = bottom + params[COLUMNS["surface_delta_m_s"]]
    ml = params[COLUMNS["mixed_layer_m"]]
    foot = ml + params[COLUMNS["thermocline_m"]]
    nodes = [(0.0, top)] + ([(ml, top)] if ml > 0 else []) + [(foot, bottom)]
    return tuple((float(z), float(c)) for z, c in nodes)


def strength(env) -> float:
    """An environment's thermocline strength: its surface sound speed minus its speed at the bottom
    (m/s; > 0 a downward-refracting column, 0 isovelocity)."""
    return float(env.water_speed_m_s(0.0) - env.water_speed_m_s(env.water_depth_m))
