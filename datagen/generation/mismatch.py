"""The mismatch suite (`python -m datagen mismatch --config mini --out DIR`): evaluation samples from a
stated, seeded prior that departs from the training grid's in one factor at a time, and in all of them
at once: what a real ocean brings and the replicas lack. `infer evaluate --suite mismatch` scores the
networks and matched-field processing on it (infer.mismatch).

Positions are continuous, never on the label grid: each drawn environment gets PER_ENV source depths
uniform in [2, 60] m and ranges uniform in [1, 20] km (their product: the samples that share its
modes). What each factor changes from the in-prior draw (the numbers: PRIOR, written into suite.json):

    in-prior         every seabed parameter uniform within the grid's span of it (a fixed one stays
                     fixed), the grid's water column (a draw of its profile prior, where it has one),
                     no noise: the training prior, between its nodes
    seabed           each span widened by half its width on each side, down to half the grid's least
                     value at most (sediment 1-44 m thick on Table 2's 2-30; about a third of every span's
                     draws fall outside the grid), and sediment density and attenuation, basement
                     density and attenuation drawn over wide spans of their own
    ssp-summer       a thermocline: a mixed layer over a linear drop to colder bottom water
    ssp-winter       sound speed rising linearly with depth from a colder surface
    range-dependent  the receiver's water depth from the in-prior draw, then a bathymetry node every
                     2 km out to 20 km, each within +-1.5 m of the last (adiabatic modes,
                     datagen.physics.track, nodes refined by its rule)
    noise            white circular noise (Eq. 13) at 5, 10, 15 or 20 dB
    coloured         ambient noise whose power falls 3-9 dB per octave, at those SNRs over the band
    ship             the towing ship's own noise: a source 100-500 m beyond the towed one at 3-6 m,
                     propagated through the same waveguide, its spectrum and phases random, at those SNRs
    spectrum         a source spectrum of the Sec. III D 3 family per sample (period and phase drawn)
    airgun           an airgun-like signature: a primary and its bubble pulse, S(f) = 1 + a exp(-i 2 pi f T)
                     with T 0.05-0.1 s (ripples every 10-20 Hz) and a 0.3-0.7
    all              all of them together: the wide seabed, a summer or winter profile, a range-dependent
                     bottom, the airgun, coloured ambient noise and the ship's, each at an SNR of its own

DIR/<factor>.npz: mag (N, F) float32, the observed magnitudes at unit 2-norm per sample; range_m,
depth_m (N,); env (N,) the sample's environment, an index into the factor's list in suite.json;
snr_db and ship_snr_db (N,), NaN where there is no such noise. DIR/suite.json: the prior, the seed,
the grid config, the frequencies, and per factor its samples, sha256 and environments (each one
whole: an environment's fields, or a track's receiver environment and bathymetry). The format and
its strict reader: datagen.dataset.suite.
"""
from __future__ import annotations

import hashlib
import io
import sys
import zlib
from dataclasses import dataclass

import numpy as np

from datagen.common.errors import ConfigError, check_out_dir, check_seed
from datagen.common.files import write_bytes, write_json
from datagen.common.progress import Throttle
from datagen.dataset.suite import FACTORS, FORMAT
from datagen.problem.observation import noise, random_spectra, ship_spectrum
from datagen.problem.suite_prior import PER_ENV, PRIOR

#: what each factor turns on
USES = {
    "in-prior": set(), "seabed": {"seabed"}, "ssp-summer": {"ssp-summer"}, "ssp-winter": {"ssp-winter"},
    "range-dependent": {"range-dependent"}, "noise": {"noise"}, "coloured": {"coloured"}, "ship": {"ship"},
    "spectrum": {"spectrum"}, "airgun": {"airgun"},
    "all": {"seabed", "ssp", "range-dependent", "coloured", "ship", "airgun"},
}


def _u(rng, span) -> float:
    return float(rng.uniform(*span))


def draw_environment(grid, rng, uses: set):
    """(Environment, its description for suite.json) of one draw: the grid's spans, widened and
    with the profile the factor asks for."""
    from datagen.physics.environment import Environment
    p = {}
    for name, axis in grid.axes.items():
        lo, hi = float(axis.min()), float(axis.max())
        if "seabed" in uses:
            if name in PRIOR["seabed"]:
                lo, hi = PRIOR["seabed"][name]
            else:
                w = PRIOR["seabed"]["widen"] * (hi - lo)
                lo, hi = max(lo - w, 0.5 * lo), hi + w  # a thickness stays positive: at least half the grid's least
        p[name] = _u(rng, (lo, hi))
    fixed = dict(grid.fixed)
    kind = "summer" if "ssp-summer" in uses else "winter" if "ssp-winter" in uses else \
        str(rng.choice(["summer", "winter"])) if "ssp" in uses else None
    if kind == "summer":
        s = PRIOR["ssp-summer"]
        top, ml, th, bottom = _u(rng, s["surface_m_s"]), _u(rng, s["mixed_layer_m"]), _u(rng, s["thermocline_m"]), \
            _u(rng, s["bottom_m_s"])
        fixed["ssp"] = ((0.0, top), (ml, top), (ml + th, bottom))
    elif kind == "winter":
        s = PRIOR["ssp-winter"]
        top, g = _u(rng, s["surface_m_s"]), _u(rng, s["gradient_per_s"])
        deepest = 80.0  # below any water depth drawn: the profile is linear over the whole column
        fixed["ssp"] = ((0.0, top), (deepest, top + g * deepest))
    elif grid.profiles is not None:  # a grid that draws its profiles: in its prior means one of its draws
        from datagen.problem.profiles import profile
        fixed["ssp"] = profile(grid.profiles.sample(rng))
    return Environment(**p, **fixed)


def draw_track(env, rng, grid):
    """A range-dependent track from the receiver's environment: a node every node_m, each water
    depth within step_m of the last and inside the grid's depth span widened by step_m."""
    from datagen.physics.track import Track
    s = PRIOR["range-dependent"]
    axis = grid.axes["water_depth_m"]
    lo, hi = float(axis.min()) - s["step_m"], float(axis.max()) + s["step_m"]
    nodes = np.arange(0.0, s["out_to_m"] + 1.0, s["node_m"])
    depths = [env.water_depth_m]
    for _ in nodes[1:]:
        depths.append(float(np.clip(depths[-1] + rng.uniform(-s["step_m"], s["step_m"]), lo, hi)))
    return Track.of_bathymetry(env, np.stack([nodes, depths], 1))


def coloured_noise(received, snr_db, freqs_hz, rng) -> np.ndarray:
    """Circular noise at snr_db over the band (Eq. 13's sigma^2) whose power falls db_per_octave
    (drawn per sample) with frequency."""
    f = np.asarray(freqs_hz, float)
    slope = rng.uniform(*PRIOR["coloured"]["db_per_octave"], received.shape[:-1] + (1,))
    power = 10 ** (slope / 10 * np.log2(f / f[0]))
    power /= power.mean(-1, keepdims=True)  # the band's total power stays sigma^2
    return (noise(received, snr_db, rng) * np.sqrt(power)).astype(np.complex64)


def at_snr(received, n, snr_db) -> np.ndarray:
    """n scaled per sample so that ||received||^2 / ||n||^2 is snr_db."""
    s = np.sum(np.abs(received) ** 2, -1, keepdims=True)
    e = np.sum(np.abs(n) ** 2, -1, keepdims=True)
    return n * np.sqrt(s / (10 ** (np.asarray(snr_db)[..., None] / 10) * np.maximum(e, 1e-300)))


@dataclass
class Drawn:
    mag: np.ndarray
    range_m: np.ndarray
    depth_m: np.ndarray
    snr_db: np.ndarray
    ship_snr_db: np.ndarray
    environment: dict


def draw_one(factor: str, grid, freqs_hz, rng) -> Drawn:
    """One environment's PER_ENV samples of a factor."""
    from datagen.physics.field import pressure
    from datagen.physics.track import solve_track, track_pressure
    uses = USES[factor]
    pos = PRIOR["positions"]
    env = draw_environment(grid, rng, uses)
    depths = np.sort(rng.uniform(*pos["depth_m"], PER_ENV[0]))
    ranges = np.sort(rng.uniform(*pos["range_m"], PER_ENV[1]))
    if "range-dependent" in uses:
        track = draw_track(env, rng, grid)
        described = {"receiver": env.to_dict(), "bathymetry_m": [list(map(float, b)) for b in
                                                                 zip(track.ranges_m, track.water_depth_m(track.ranges_m))]}
        modes = solve_track(track.refined(), freqs_hz)
        field = lambda z, r: track_pressure(modes, None, z, r)  # noqa: E731
    else:
        described = env.to_dict()
        field = lambda z, r: pressure(env, freqs_hz, z, r)  # noqa: E731
    p = field(depths, ranges)  # (Z, R, F)
    shape = p.shape[:-1]
    f = np.asarray(freqs_hz, float)
    if "spectrum" in uses:
        p = p * random_spectra(f, int(np.prod(shape)), rng).reshape(p.shape)
    if "airgun" in uses:
        a = PRIOR["airgun"]
        period = rng.uniform(*a["bubble_period_s"], shape + (1,))
        ratio = rng.uniform(*a["bubble_ratio"], shape + (1,))
        p = p * (1 + ratio * np.exp(-2j * np.pi * f * period))
    snr = np.full(shape, np.nan)
    ship_snr = np.full(shape, np.nan)
    received = p
    if uses & {"noise", "coloured"}:
        snr = rng.choice(PRIOR["snr_db"], shape)
        n = noise(p, snr, rng) if "noise" in uses else coloured_noise(p, snr, f, rng)
        received = received + n
    if "ship" in uses:
        s = PRIOR["ship"]
        ship_snr = rng.choice(PRIOR["snr_db"], shape)
        beyond = rng.uniform(*s["beyond_m"], len(ranges))
        ship = field([_u(rng, s["depth_m"])], ranges + beyond)[0]  # (R, F): one ship per range, over every depth
        spectrum = ship_spectrum(f, rng)
        phases = np.exp(2j * np.pi * rng.uniform(size=p.shape))  # a source of its own: incoherent with the towed one
        received = received + at_snr(p, spectrum * ship[None] * phases, ship_snr)
    mag = np.abs(received).astype(np.float32)
    mag /= np.linalg.norm(mag, axis=-1, keepdims=True)
    z, r = np.meshgrid(depths, ranges, indexing="ij")
    return Drawn(mag.reshape(-1, len(f)), r.ravel(), z.ravel(), snr.ravel(), ship_snr.ravel(), described)


def factor_rng(seed: int, factor: str, i: int) -> np.random.Generator:
    return np.random.default_rng([seed, zlib.crc32(factor.encode()), i])


def write_suite(config, out, samples: int = 2048, seed: int = 2019, factors=FACTORS, progress: bool = True) -> dict:
    """Draw and write the suite; returns suite.json's content. Every check before any work."""
    from datagen.problem.grids import load_config
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 1:
        raise ConfigError("--samples", samples, "an integer >= 1 (per factor)")
    check_seed("--seed", seed)
    unknown = [f for f in factors if f not in FACTORS]
    if unknown or not factors:
        raise ConfigError("--factors", unknown or list(factors), f"some of {list(FACTORS)}")
    cfg = load_config(config)
    out = check_out_dir("--out", out)
    if (out / "suite.json").exists():
        raise ConfigError("--out", str(out), "a directory without a suite (it holds one: remove it or pick another)")
    per = PER_ENV[0] * PER_ENV[1]
    n_env = -(-samples // per)
    freqs = np.asarray(cfg.freqs_hz, float)
    suite = {"format": FORMAT, "config": str(cfg.path), "seed": seed, "freqs_hz": freqs.tolist(),
             "samples_per_factor": n_env * per, "prior": PRIOR, "factors": {}}
    throttle, done, total = Throttle(), 0, n_env * len(factors)
    files = {}
    for factor in factors:
        drawn = []
        for i in range(n_env):
            drawn.append(draw_one(factor, cfg.grid, freqs, factor_rng(seed, factor, i)))
            done += 1
            # a line every few seconds once it has run that long, and one at the end
            if progress and (done == total or throttle.elapsed > throttle.seconds and throttle.due()):
                el = throttle.elapsed
                print(f"mismatch: {done}/{total} environments ({factor}), {done / el:.1f} env/s, "
                      f"ETA {(total - done) * el / done:.0f} s", file=sys.stderr, flush=True)
        arrays = {"mag": np.concatenate([d.mag for d in drawn]),
                  "range_m": np.concatenate([d.range_m for d in drawn]),
                  "depth_m": np.concatenate([d.depth_m for d in drawn]),
                  "env": np.repeat(np.arange(n_env), per),
                  "snr_db": np.concatenate([d.snr_db for d in drawn]),
                  "ship_snr_db": np.concatenate([d.ship_snr_db for d in drawn])}
        buf = io.BytesIO()
        np.savez(buf, **arrays)
        files[factor] = buf.getvalue()
        suite["factors"][factor] = {"samples": len(arrays["mag"]), "sha256": hashlib.sha256(files[factor]).hexdigest(),
                                    "environments": [d.environment for d in drawn]}
    out.mkdir(parents=True, exist_ok=True)
    for factor, data in files.items():
        write_bytes(out / f"{factor}.npz", data)
    write_json(out / "suite.json", suite)  # last: a suite.json means every file is there
    return suite
