"""`python -m datagen modes --env ENV.yaml --freq 150`: trapped modes at one frequency, as KRAKEN prints them
(of a range-independent environment; a KRAKEN .env gives its own frequency)."""
from __future__ import annotations

import json

from datagen.common.cli import add_band, add_env, check_band
from datagen.common.errors import ConfigError


def add_arguments(p):
    add_env(p)
    p.add_argument("--freq", type=float, default=None, help="frequency (Hz; default: a .env's own, else required)")
    p.add_argument("--json", action="store_true", help="one JSON object instead of a table")
    add_band(p)


def run(args) -> int:
    from datagen.physics.environment import Environment
    from datagen.physics.modes import solve
    from datagen.physics.track import load_environment

    wg = load_environment(args.env, args.bty)
    env = wg.waveguide
    if not isinstance(env, Environment):
        raise ConfigError("--env", args.env, "a range-independent environment (modes are per node; `field` takes a track)")
    if args.freq is None:
        if wg.freqs_hz is None:
            raise ConfigError("--freq", None, "a frequency in Hz (only a KRAKEN .env carries its own)")
        args.freq = float(wg.freqs_hz[0])
    check_band("--freq", [args.freq], args.band)
    m = solve(env, [args.freq])
    n = int(m.count[0])
    k = m.k[0, :n]
    c = m.phase_speed_m_s[0, :n]
    if args.json:
        print(json.dumps({"freq_hz": args.freq, "modes": n,
                          "k_real_per_m": k.real.tolist(), "k_imag_per_m": k.imag.tolist(),
                          "phase_speed_m_s": c.tolist()}))
        return 0
    print(f"{n} trapped modes at {args.freq:g} Hz (phase speed below the basement's {env.basement_speed_m_s:g} m/s)")
    print(f"{'mode':>4} {'Re k (1/m)':>16} {'Im k (1/m)':>14} {'c phase (m/s)':>14}")
    for i in range(n):
        print(f"{i + 1:4d} {k[i].real:16.10f} {k[i].imag:14.6e} {c[i]:14.4f}")
    return 0
