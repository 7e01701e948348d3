"""`python -m datagen field --env ENV.yaml --out p.npy`: complex field (source depths, ranges, frequencies)."""
from __future__ import annotations

import numpy as np

from datagen.common.cli import add_band, add_env, check_band
from datagen.common.errors import ConfigError
from datagen.common.files import atomic_path
from datagen.problem.grids import grid_spec


def add_arguments(p):
    add_env(p)
    p.add_argument("--out", required=True, help="output .npy: complex64, shape (source depths, ranges, frequencies)")
    p.add_argument("--freqs", default=None, metavar="LO:HI:STEP",
                   help="frequencies in Hz (default: a .env's own, else 100:200:1)")
    p.add_argument("--depths", default=None, metavar="LO:HI:STEP",
                   help="source depths in m (default: a .env's own, else 2:60:2)")
    p.add_argument("--ranges-km", default="1:20:0.1", metavar="LO:HI:STEP", help="ranges in km (default 1:20:0.1)")
    add_band(p)


def run(args) -> int:
    from pathlib import Path

    from datagen.physics.field import check_positions, pressure_from_modes
    from datagen.physics.modes import solve
    from datagen.physics.track import Track, load_environment, track_pressure

    wg = load_environment(args.env, args.bty)
    env = wg.waveguide
    freqs = _grid("--freqs", args.freqs, wg.freqs_hz, "100:200:1")
    check_band("--freqs", freqs, args.band)
    depths = _grid("--depths", args.depths, wg.source_depths_m, "2:60:2")
    ranges_m = 1000.0 * grid_spec("--ranges-km", args.ranges_km)
    if isinstance(env, Track):
        env.check_positions(depths, ranges_m, "--depths", "--ranges-km", ("km", 1000.0))
    else:
        check_positions(env, depths, ranges_m, "--depths", "--ranges-km", ("km", 1000.0))
    out = Path(args.out)
    if out.suffix != ".npy":
        raise ConfigError("--out", str(out), "a path ending in .npy")
    # inputs checked above, in the user's terms
    if isinstance(env, Track):
        track = env.refined()
        print(f"track: {len(env.ranges_m)} nodes, refined to {len(track.ranges_m)} (datagen.physics.track.refined)")
        p = track_pressure(track, freqs, depths, ranges_m)
    else:
        p = pressure_from_modes(solve(env, freqs), depths, ranges_m)
    out.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(out) as tmp:
        np.save(tmp, p)
    print(f"wrote {out}: complex64 {p.shape} = ({len(depths)} source depths {depths[0]:g}-{depths[-1]:g} m, "
          f"{len(ranges_m)} ranges {ranges_m[0] / 1e3:g}-{ranges_m[-1] / 1e3:g} km, "
          f"{len(freqs)} frequencies {freqs[0]:g}-{freqs[-1]:g} Hz)")
    return 0


def _grid(flag: str, given, own, fallback: str):
    """The flag as given, else the .env's own values, else the fallback grid."""
    if given is not None:
        return grid_spec(flag, given)
    return own if own is not None else grid_spec(flag, fallback)
