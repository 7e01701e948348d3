"""`python -m datagen field --env ENV.yaml --out p.npy`: complex field (source depths, ranges, frequencies)."""
from __future__ import annotations

import numpy as np

from datagen.common.cli import add_band, check_band
from datagen.common.errors import ConfigError
from datagen.common.files import atomic_path
from datagen.problem.grids import grid_spec


def add_arguments(p):
    p.add_argument("--env", required=True, help="environment YAML (see README)")
    p.add_argument("--out", required=True, help="output .npy: complex64, shape (source depths, ranges, frequencies)")
    p.add_argument("--freqs", default="100:200:1", metavar="LO:HI:STEP", help="frequencies in Hz (default 100:200:1)")
    p.add_argument("--depths", default="2:60:2", metavar="LO:HI:STEP", help="source depths in m (default 2:60:2)")
    p.add_argument("--ranges-km", default="1:20:0.1", metavar="LO:HI:STEP", help="ranges in km (default 1:20:0.1)")
    add_band(p)


def run(args) -> int:
    from pathlib import Path

    from datagen.physics.environment import Environment
    from datagen.physics.field import check_positions, pressure_from_modes
    from datagen.physics.modes import solve

    env = Environment.from_yaml(args.env)
    freqs = grid_spec("--freqs", args.freqs)
    check_band("--freqs", freqs, args.band)
    depths = grid_spec("--depths", args.depths)
    ranges_m = 1000.0 * grid_spec("--ranges-km", args.ranges_km)
    check_positions(env, depths, ranges_m, "--depths", "--ranges-km", ("km", 1000.0))
    out = Path(args.out)
    if out.suffix != ".npy":
        raise ConfigError("--out", str(out), "a path ending in .npy")
    p = pressure_from_modes(solve(env, freqs), depths, ranges_m)  # inputs checked above, in the user's terms
    out.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(out) as tmp:
        np.save(tmp, p)
    print(f"wrote {out}: complex64 {p.shape} = ({len(depths)} source depths {depths[0]:g}-{depths[-1]:g} m, "
          f"{len(ranges_m)} ranges {ranges_m[0] / 1e3:g}-{ranges_m[-1] / 1e3:g} km, "
          f"{len(freqs)} frequencies {freqs[0]:g}-{freqs[-1]:g} Hz)")
    return 0
