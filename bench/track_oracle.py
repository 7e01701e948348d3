"""Where adiabatic and coupled modes part: datagen.physics.track's adiabatic field against pykrak's
one-way coupled-mode field (tests/pykrak_oracle.coupled_field, an independent mode solver and
coupling) on upslope-from-the-source wedges of growing slope, at 100 and 200 Hz.

    python bench/track_oracle.py      # bench/results/track_oracle.json, ~1 minute here

Reported per wedge and frequency: the correlation of the two complex fields, their relative
difference after one fitted complex factor (the codes' conventions differ by a sign), and the
median and 90th-percentile |TL difference|. pykrak is GPL-3: an oracle here, never imported by datagen.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from physics_checks import field_agreement  # noqa: E402
from pykrak_oracle import coupled_field  # noqa: E402

from datagen.physics.environment import BASELINE  # noqa: E402
from datagen.physics.track import Track, track_pressure  # noqa: E402

#: (receiver-end water depth m, far-end depth m, length of the slope m); flat beyond it, 10 km in all
WEDGES = ((68.0, 73.0, 10000.0), (68.0, 73.0, 2000.0), (60.0, 80.0, 2000.0), (50.0, 90.0, 1000.0))
STEP_M = 50.0  # node spacing of both codes (stair steps for pykrak)


def main() -> int:
    rows = []
    nodes = np.arange(0.0, 10000.0 + 1, STEP_M)
    sources, ranges = np.array([10.0, 30.0, 45.0]), np.arange(1000.0, 10001.0, 50.0)
    for d0, d1, length in WEDGES:
        envs = [BASELINE.replace(water_depth_m=d0 + (d1 - d0) * min(x, length) / length) for x in nodes]
        zr = envs[0].receiver_depth_m
        for f in (100.0, 200.0):
            pa = track_pressure(Track(tuple(nodes), tuple(envs)), [f], sources, ranges)[..., 0]
            pc = coupled_field(envs, nodes, f, zr, sources, ranges)
            row = {"wedge_m": [d0, d1, length], "slope_deg": float(np.degrees(np.arctan((d1 - d0) / length))),
                   "freq_hz": f, **field_agreement(pa, pc)}
            rows.append(row)
            print(f"{d0:g}->{d1:g} m over {length / 1e3:g} km ({row['slope_deg']:.2f} deg), {f:g} Hz: correlation "
                  f"{row['correlation']:.5f}, relative difference {row['relative_difference']:.3f}, |dTL| median "
                  f"{row['median_abs_dtl_db']:.2f} dB, p90 {row['p90_abs_dtl_db']:.2f} dB", flush=True)
    out = Path(__file__).resolve().parent / "results" / "track_oracle.json"
    out.write_text(json.dumps({"node_step_m": STEP_M, "rows": rows}, indent=1) + "\n")
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
