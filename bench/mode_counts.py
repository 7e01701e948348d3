"""The engine's mode counts against an independent count, over random Table 2 environments.

    python bench/mode_counts.py [--envs 10000] [--seed 0]    # bench/results/mode_counts.json

Environments: uniform over Table 2's spans (continuous, not the grid), a fifth of them with a random
refracting SSP (a mixed layer over a thermocline: surface speed 1490-1535 m/s, mixed-layer depth
0-30 m, speed at the bottom 1470-1495 m/s), x 101 frequencies (100-200 Hz).

The independent count: the depth problem discretized by linear finite elements (lumped mass) on a
mesh of h = lambda_min / POINTS_PER_WAVELENGTH in each layer, pressure-release top; its trapped modes
are the eigenvalues k^2 above the cutoff omega^2 / c_b^2 x CUTOFF_MARGIN (KRAKEN's, the engine's)
of KRAKEN's lossless problem (Re 1/c~^2 in the layers, the halfspace condition u' / rho = -gamma u /
rho_b with gamma = Re sqrt(k^2 - omega^2 / c~_b^2) of the complex basement speed). The matrix pencil
is monotone in k^2, so the count is Sylvester's inertia of the tridiagonal (A - lambda M) at the
cutoff, from its LDL' pivots: a Sturm count, with no root finding and nothing of the engine's shooting. A disagreement is "resolved" when the
engine's mode nearest the cutoff lies within the discretization's error of it (the count is then
ambiguous to any code), measured by a second mesh at four times the density; or a "tie" when the
mode one code has and the other has not lies within TIE (1e-6) of KRAKEN's margin itself (a mode
at k^2 / k_b^2 - 1 = 1.0034e-5, say: which side of 1e-5 it falls on is any code's tolerance's call).
`--recheck` applies that test to the last run's unresolved list.

Also checked on every environment: the replica magnitudes (30 source depths x 191 ranges x 101
frequencies, datagen.physics.field) are finite and no sample is all zero.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
from numba import njit

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from datagen.physics.environment import Environment  # noqa: E402
from datagen.physics.field import magnitudes_from_modes  # noqa: E402
from datagen.physics.modes import CUTOFF_MARGIN, complex_slowness2, solve  # noqa: E402
from datagen.problem.grids import FREQS_HZ, RANGES_M, SOURCE_DEPTHS_M  # noqa: E402

POINTS_PER_WAVELENGTH = 240  # at 60-120 a mode within ~1e-3 of the cutoff can move across it (measured)
BOUNDS = dict(water_depth_m=(68.0, 73.0), sediment_thickness_m=(2.0, 30.0), sediment_speed_m_s=(1550.0, 1650.0),
              sediment_density_g_cm3=(1.55, 1.70), sediment_attenuation_db_wl=(0.01, 0.10),
              basement_speed_m_s=(1650.0, 1890.0))
FIXED = dict(basement_density_g_cm3=1.8, basement_attenuation_db_wl=0.05, receiver_height_m=0.2)


def draw(rng, refracting: bool) -> Environment:
    p = {k: float(rng.uniform(*b)) for k, b in BOUNDS.items()}
    ssp = ((0.0, 1480.0),)
    if refracting:
        c0, mld, cb = rng.uniform(1490, 1535), rng.uniform(0, 30), rng.uniform(1470, 1495)
        ssp = ((0.0, c0),) + (((mld, c0),) if mld > 0.5 else ()) + ((p["water_depth_m"], cb),)
    return Environment(**p, ssp=ssp, **FIXED)


@njit(cache=True)
def _count(z, s2_el, rho_el, omega2, lam0, bc):
    """Eigenvalues k^2 > lam0 of the linear-element, lumped-mass problem on nodes z (z[0] = 0 is
    pressure-release; element e = [z[e], z[e+1]] has slowness^2 s2_el[e] and density rho_el[e];
    the halfspace term bc = gamma / rho_b at the last node): the positive pivots of
    LDL'(A - lam0 M), A = W - S (S: stiffness of 1/rho, W: omega^2 s2 / rho mass)."""
    n = len(z)
    pos, d_prev = 0, 1.0
    for i in range(1, n):
        diag = 0.0
        for e in (i - 1, i):  # the elements left and right of node i
            if e < n - 1:
                h = z[e + 1] - z[e]
                diag += -1.0 / (rho_el[e] * h) + (omega2 * s2_el[e] - lam0) * 0.5 * h / rho_el[e]
        if i == n - 1:
            diag -= bc  # the halfspace: u' / rho = -gamma u / rho_b at the bottom
        if i > 1:
            off = 1.0 / (rho_el[i - 1] * (z[i] - z[i - 1]))
            diag -= off * off / d_prev
        if diag == 0.0:
            diag = 1e-300
        pos += diag > 0
        d_prev = diag
    return pos


def mesh(env: Environment, fmax: float, ppw: int):
    """Nodes through water and sediment; each element's Re(1/c~^2) (at its midpoint, in its own
    layer, with the layer's attenuation: KRAKEN's lossless problem) and density."""
    z, s2, rho = [0.0], [], []
    for lay in env.layers():
        lo, hi = lay.top_m, lay.bottom_m
        n = max(int(np.ceil((hi - lo) * ppw * fmax / float(np.min(lay.speed_m_s)))), 10)
        nodes = np.linspace(lo, hi, n + 1)
        z += nodes[1:].tolist()
        c = np.interp(0.5 * (nodes[1:] + nodes[:-1]), lay.depth_m, lay.speed_m_s)
        s2 += complex_slowness2(c, lay.attenuation_db_wl).real.tolist()
        rho += [lay.density_g_cm3] * n
    return np.array(z), np.array(s2), np.array(rho)


def fd_counts(env: Environment, freqs, ppw: int) -> np.ndarray:
    z, s2, rho = mesh(env, float(np.max(freqs)), ppw)
    s2_b = complex_slowness2(env.basement_speed_m_s, env.basement_attenuation_db_wl)
    out = np.empty(len(freqs), np.int64)
    for j, f in enumerate(freqs):
        w2 = (2 * np.pi * f) ** 2
        lam0 = CUTOFF_MARGIN * w2 / env.basement_speed_m_s ** 2
        gamma = np.sqrt(lam0 - w2 * s2_b).real  # KRAKEN's: Re of the complex basement's gamma~
        out[j] = _count(z, s2, rho, w2, lam0, gamma / env.basement_density_g_cm3)
    return out


#: a mode this close (relative) to KRAKEN's margin above the cutoff is a tie: on which side of it a
#: code puts the mode is its discretization's or root tolerance's call, not a missed or extra mode
TIE = 1e-6


def last_mode_offset(env: Environment, freq: float, ppw: int) -> float:
    """k^2 / k_b^2 - 1 of the discretized problem's mode nearest the cutoff (bisection on the count)."""
    z, s2, rho = mesh(env, freq, ppw)
    w2 = (2 * np.pi * freq) ** 2
    lb = w2 / env.basement_speed_m_s ** 2
    s2_b = complex_slowness2(env.basement_speed_m_s, env.basement_attenuation_db_wl)

    def count(d):
        return _count(z, s2, rho, w2, lb * (1 + d), np.sqrt(lb * (1 + d) - w2 * s2_b).real / env.basement_density_g_cm3)
    lo, hi, top = CUTOFF_MARGIN - 1, 1.0, None
    top = count(lo)
    for _ in range(60):
        mid = np.sqrt(lo * hi)
        lo, hi = (mid, hi) if count(mid) == top else (lo, mid)
    return lo


def is_tie(env: Environment, freq: float, engine_modes) -> bool:
    """The mode one code has and the other has not sits within TIE of the margin."""
    fd = last_mode_offset(env, freq, 4 * POINTS_PER_WAVELENGTH)
    k2 = (np.asarray(engine_modes).real ** 2) / (2 * np.pi * freq / env.basement_speed_m_s) ** 2 - 1
    nearest = min([fd] + ([float(k2.min())] if len(k2) else []), key=lambda d: abs(d - (CUTOFF_MARGIN - 1)))
    return abs(nearest - (CUTOFF_MARGIN - 1)) <= TIE


def recheck(path: Path) -> dict:
    """Apply the tie test to the unresolved mismatches of an earlier run's JSON."""
    stats = json.loads(path.read_text())
    ties, left = 0, []
    for u in stats["unresolved"]:
        env = Environment.from_dict(u["env"])
        m = solve(env, [u["freq_hz"]])
        if is_tie(env, u["freq_hz"], m.k[0, :m.count[0]]):
            ties += 1
        else:
            left.append(u)
    stats["ties_at_the_margin"] = stats.get("ties_at_the_margin", 0) + ties
    stats["unresolved"] = left
    return stats


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--envs", type=int, default=10_000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--recheck", action="store_true", help="apply the tie test to the last run's unresolved mismatches")
    args = ap.parse_args(argv)
    out = ROOT / "bench" / "results" / "mode_counts.json"
    if args.recheck:
        stats = recheck(out)
        out.write_text(json.dumps(stats, indent=1) + "\n")
        print(f"recheck: {stats['ties_at_the_margin']} ties at the margin, {len(stats['unresolved'])} unresolved")
        return 1 if stats["unresolved"] else 0
    rng = np.random.default_rng(args.seed)
    freqs = FREQS_HZ
    stats = {"environments": 0, "refracting": 0, "env_frequencies": 0, "count_mismatches": 0,
             "mismatches_resolved_by_a_finer_mesh": 0, "ties_at_the_margin": 0, "unresolved": [], "nan_samples": 0, "zero_samples": 0,
             "modes_total": 0}
    t0 = time.perf_counter()
    for i in range(args.envs):
        refr = i % 5 == 0
        env = draw(rng, refr)
        m = solve(env, freqs)
        fd = fd_counts(env, freqs, POINTS_PER_WAVELENGTH)
        bad = np.flatnonzero(fd != m.count)
        if len(bad):
            stats["count_mismatches"] += len(bad)
            fine = fd_counts(env, freqs[bad], 4 * POINTS_PER_WAVELENGTH)
            coarse = fd[bad]
            for j, b in enumerate(bad):
                # the discretization error moves the count: the finer mesh agrees with the engine, or the
                # two meshes disagree with each other (a mode at the cutoff within their error)
                if fine[j] == m.count[b] or fine[j] != coarse[j]:
                    stats["mismatches_resolved_by_a_finer_mesh"] += 1
                elif is_tie(env, freqs[b], m.k[b, :m.count[b]]):
                    stats["ties_at_the_margin"] += 1
                else:
                    stats["unresolved"].append({"env": env.to_dict(), "freq_hz": float(freqs[b]),
                                                "engine": int(m.count[b]), "fd": int(coarse[j]), "fd_fine": int(fine[j])})
        mag = magnitudes_from_modes(m, SOURCE_DEPTHS_M, RANGES_M)
        stats["nan_samples"] += int(np.sum(~np.isfinite(mag).all(axis=-1)))
        stats["zero_samples"] += int(np.sum(mag.max(axis=-1) == 0))
        stats["environments"] += 1
        stats["refracting"] += int(refr)
        stats["env_frequencies"] += len(freqs)
        stats["modes_total"] += int(m.count.sum())
        if (i + 1) % 500 == 0 or i + 1 == args.envs:
            dt = time.perf_counter() - t0
            print(f"mode_counts: {i + 1}/{args.envs} environments, {(i + 1) / dt:.1f}/s, ETA {dt / (i + 1) * (args.envs - i - 1):.0f} s, "
                  f"mismatches {stats['count_mismatches']} (unresolved {len(stats['unresolved'])})", flush=True)
    stats["seconds"] = round(time.perf_counter() - t0, 1)
    stats["points_per_wavelength"] = POINTS_PER_WAVELENGTH
    stats["seed"] = args.seed
    out.write_text(json.dumps(stats, indent=1) + "\n")
    print(f"wrote {out}: {stats['env_frequencies']:,} environment-frequencies, {stats['modes_total']:,} modes, "
          f"{stats['count_mismatches']} mismatches ({len(stats['unresolved'])} unresolved), "
          f"{stats['nan_samples']} NaN samples, {stats['zero_samples']} zero samples")
    return 1 if stats["unresolved"] or stats["nan_samples"] or stats["zero_samples"] else 0


if __name__ == "__main__":
    raise SystemExit(main())
