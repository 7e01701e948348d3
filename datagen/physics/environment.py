"""Range-independent shallow-water waveguide: water column, one sediment layer, fluid basement.

Units inside: m, m/s, g/cm3, dB/wavelength. The sea surface is pressure-release.

YAML format (every key in the paper's units, comments optional)::

    water:
      depth: 70.0                            # m
      ssp: [[0.0, 1480.0], [70.0, 1480.0]]   # (depth m, sound speed m/s), linear between points
      density: 1.0                           # g/cm3, optional (default 1.0)
      attenuation: 0.0                       # dB/wavelength, optional (default 0)
    sediment: {thickness: 12.0, speed: 1620.0, density: 1.6, attenuation: 0.02}
    basement: {speed: 1800.0, density: 1.8, attenuation: 0.05}   # fluid halfspace
    receiver_height: 0.2                     # m above the bottom

The SSP must start at 0 m with strictly increasing depths. Where the water is deeper than
the last SSP point, the last sound speed is held constant down to the bottom; SSP points
below the bottom are cut off (the profile is interpolated at the bottom). So one SSP serves
every water depth of a grid.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np
import yaml

from datagen.common.errors import ConfigError, check_keys, check_range

MAX_DEPTH_M = 10_000.0
MAX_SPEED_M_S = 10_000.0
MAX_DENSITY_G_CM3 = 25.0
MAX_ATTENUATION_DB_WL = 10.0


class Layer(NamedTuple):
    """A fluid layer: sound speed linear between (depth_m, speed_m_s) nodes."""

    depth_m: np.ndarray  # nodes, top to bottom, first = layer top, last = layer bottom
    speed_m_s: np.ndarray
    density_g_cm3: float
    attenuation_db_wl: float

    @property
    def top_m(self) -> float:
        return float(self.depth_m[0])

    @property
    def bottom_m(self) -> float:
        return float(self.depth_m[-1])


@dataclass(frozen=True)
class Environment:
    water_depth_m: float
    sediment_thickness_m: float
    sediment_speed_m_s: float
    sediment_density_g_cm3: float
    sediment_attenuation_db_wl: float
    basement_speed_m_s: float
    basement_density_g_cm3: float
    basement_attenuation_db_wl: float
    ssp: tuple = ((0.0, 1480.0),)  # (depth m, speed m/s) pairs
    water_density_g_cm3: float = 1.0
    water_attenuation_db_wl: float = 0.0
    receiver_height_m: float = 0.2

    def __post_init__(self):
        set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731 (frozen dataclass)
        set_("water_depth_m", check_range("water.depth", self.water_depth_m, 0, MAX_DEPTH_M, lo_open=True, unit="m"))
        set_("ssp", _check_ssp(self.ssp))
        set_("water_density_g_cm3", check_range("water.density", self.water_density_g_cm3, 0, MAX_DENSITY_G_CM3, lo_open=True, unit="g/cm3"))
        set_("water_attenuation_db_wl", check_range("water.attenuation", self.water_attenuation_db_wl, 0, MAX_ATTENUATION_DB_WL, unit="dB/wavelength"))
        for part, fields in (("sediment", ("thickness", "speed", "density", "attenuation")),
                             ("basement", ("speed", "density", "attenuation"))):
            for f in fields:
                name = f"{part}_{f}_" + {"thickness": "m", "speed": "m_s", "density": "g_cm3", "attenuation": "db_wl"}[f]
                lo, hi, unit, lo_open = {
                    "thickness": (0, MAX_DEPTH_M, "m", True),
                    "speed": (0, MAX_SPEED_M_S, "m/s", True),
                    "density": (0, MAX_DENSITY_G_CM3, "g/cm3", True),
                    "attenuation": (0, MAX_ATTENUATION_DB_WL, "dB/wavelength", False),
                }[f]
                set_(name, check_range(f"{part}.{f}", getattr(self, name), lo, hi, lo_open=lo_open, unit=unit))
        set_("receiver_height_m", check_range("receiver_height", self.receiver_height_m, 0, self.water_depth_m, hi_open=True,
                                              unit="m above the bottom (the receiver must be in the water)"))

    # -- derived geometry -------------------------------------------------------------------
    @property
    def receiver_depth_m(self) -> float:
        return self.water_depth_m - self.receiver_height_m

    @property
    def bottom_depth_m(self) -> float:
        """Depth of the sediment-basement interface (m)."""
        return self.water_depth_m + self.sediment_thickness_m

    def water_speed_m_s(self, depth_m) -> np.ndarray:
        """Water sound speed (m/s) at depth_m: linear in the SSP, constant past its last point."""
        z, c = np.asarray(self.ssp, float).T
        return np.interp(depth_m, z, c)

    def layers(self) -> list[Layer]:
        """Water, then sediment, as fluid layers with their speed nodes."""
        z, c = np.asarray(self.ssp, float).T
        inside = z < self.water_depth_m
        wz = np.append(z[inside], self.water_depth_m)
        wc = np.append(c[inside], self.water_speed_m_s(self.water_depth_m))
        water = Layer(wz, wc, self.water_density_g_cm3, self.water_attenuation_db_wl)
        sed = Layer(np.array([self.water_depth_m, self.bottom_depth_m]),
                    np.full(2, self.sediment_speed_m_s),
                    self.sediment_density_g_cm3, self.sediment_attenuation_db_wl)
        return [water, sed]

    def min_speed_m_s(self) -> float:
        return float(min(np.min(lay.speed_m_s) for lay in self.layers()))

    def replace(self, **changes) -> "Environment":
        return dataclasses.replace(self, **changes)

    # -- YAML -------------------------------------------------------------------------------
    def to_dict(self) -> dict:
        return {
            "water": {"depth": self.water_depth_m, "ssp": [list(p) for p in self.ssp],
                      "density": self.water_density_g_cm3, "attenuation": self.water_attenuation_db_wl},
            "sediment": {"thickness": self.sediment_thickness_m, "speed": self.sediment_speed_m_s,
                         "density": self.sediment_density_g_cm3, "attenuation": self.sediment_attenuation_db_wl},
            "basement": {"speed": self.basement_speed_m_s, "density": self.basement_density_g_cm3,
                         "attenuation": self.basement_attenuation_db_wl},
            "receiver_height": self.receiver_height_m,
        }

    @classmethod
    def from_dict(cls, d: dict) -> "Environment":
        if not isinstance(d, dict):
            raise ConfigError("environment", d, "a mapping with keys water, sediment, basement, receiver_height")
        check_keys("environment", d, ("water", "sediment", "basement"), ("receiver_height",))
        w, s, b = d["water"], d["sediment"], d["basement"]
        check_keys("water", w, ("depth", "ssp"), ("density", "attenuation"))
        check_keys("sediment", s, ("thickness", "speed", "density", "attenuation"))
        check_keys("basement", b, ("speed", "density", "attenuation"))
        return cls(
            water_depth_m=w["depth"], ssp=w["ssp"],
            water_density_g_cm3=w.get("density", 1.0), water_attenuation_db_wl=w.get("attenuation", 0.0),
            sediment_thickness_m=s["thickness"], sediment_speed_m_s=s["speed"],
            sediment_density_g_cm3=s["density"], sediment_attenuation_db_wl=s["attenuation"],
            basement_speed_m_s=b["speed"], basement_density_g_cm3=b["density"],
            basement_attenuation_db_wl=b["attenuation"],
            receiver_height_m=d.get("receiver_height", 0.2),
        )

    @classmethod
    def from_yaml(cls, path) -> "Environment":
        return cls.from_dict(read_yaml_file(path))

    def to_yaml(self) -> str:
        return yaml.safe_dump(self.to_dict(), sort_keys=False)


def read_yaml_file(path, flag: str = "--env"):
    """The parsed YAML of an --env file, refused in one line if it is missing or not YAML."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(flag, str(path), "an existing YAML file")
    try:
        return yaml.safe_load(path.read_text())
    except yaml.YAMLError as e:
        raise ConfigError(flag, str(path), f"valid YAML ({e})") from None


def pairs(field: str, value, what: str) -> np.ndarray:
    """(N, 2) floats, N >= 1, from a list of pairs (an SSP, a bathymetry), refused in one line otherwise."""
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError(field, value, f"a list of [{what}] pairs") from None
    if a.ndim != 2 or a.shape[1] != 2 or len(a) < 1:
        raise ConfigError(field, value, f"a list of [{what}] pairs")
    return a


def _check_ssp(ssp) -> tuple:
    a = pairs("water.ssp", ssp, "depth m, speed m/s")
    if a[0, 0] != 0.0:
        raise ConfigError("water.ssp[0].depth", float(a[0, 0]), "0 m (the profile starts at the surface)")
    steps = np.diff(a[:, 0])
    if np.any(steps <= 0):
        i = int(np.argmax(steps <= 0)) + 1
        raise ConfigError(f"water.ssp[{i}].depth", float(a[i, 0]), f"> {a[i - 1, 0]:g} m (strictly increasing)")
    for i, c in enumerate(a[:, 1]):
        check_range(f"water.ssp[{i}].speed", c, 0, MAX_SPEED_M_S, lo_open=True, unit="m/s")
    return tuple((float(z), float(c)) for z, c in a)


#: The sensitivity baseline of Sec. III B (isovelocity water at 1480 m/s as in the issue).
BASELINE = Environment(
    water_depth_m=70.0, ssp=((0.0, 1480.0), (70.0, 1480.0)),
    sediment_thickness_m=12.0, sediment_speed_m_s=1620.0, sediment_density_g_cm3=1.6,
    sediment_attenuation_db_wl=0.02, basement_speed_m_s=1800.0, basement_density_g_cm3=1.8,
    basement_attenuation_db_wl=0.05, receiver_height_m=0.2,
)
