"""`python -m datagen sensitivity --out DIR`: Eq. 11 around the baseline (Fig. 5), PNG + CSV
(datagen.problem.sensitivity.write_sensitivity)."""
from __future__ import annotations

from datagen.common.cli import add_env


def add_arguments(p):
    # no --bty: Eq. 11 perturbs a range-independent baseline (it was accepted, and ignored without --env)
    add_env(p, required=False, what="baseline environment (default: the paper's Sec. III B baseline)", bty=False)
    p.add_argument("--out", default="out/sensitivity", help="output folder (default out/sensitivity)")
    p.add_argument("--source-range-km", type=float, default=12.0, help="baseline source range (km, default 12)")
    p.add_argument("--source-depth", type=float, default=28.0, help="baseline source depth (m, default 28)")


def run(args) -> int:
    import time

    from datagen.common.errors import ConfigError
    from datagen.physics.environment import Environment
    from datagen.physics.track import load_environment
    from datagen.problem.sensitivity import SWEEPS, sweep_values, write_sensitivity

    t0, done = time.perf_counter(), [0]

    def progress(s):
        done[0] += 1
        el = time.perf_counter() - t0
        print(f"[{done[0]:2d}/{len(SWEEPS)}] {s.label}: {len(sweep_values(s))} values, "
              f"{el:.1f} s elapsed, ETA {el / done[0] * (len(SWEEPS) - done[0]):.1f} s", flush=True)

    env = load_environment(args.env).waveguide if args.env else None
    if env is not None and not isinstance(env, Environment):
        raise ConfigError("--env", args.env, "a range-independent baseline environment (Eq. 11 perturbs one)")
    csv, png = write_sensitivity(args.out, env, 1000.0 * args.source_range_km, args.source_depth, progress)
    print(f"wrote {csv} and {png}")
    return 0
