"""Independent reference for the normal-mode engine: pykrak 3.0.1 (a Python port of KRAKEN).

pykrak is GPL-3, so it is a test oracle only: imported here and in bench/, never by `datagen`.

Conventions (read from its source, then checked in tests/test_oracle.py: test_oracle_ideal_waveguide
against the closed-form ideal waveguide and its image sum, test_oracle_basement_terms):
- time dependence exp(+i omega t): modes travel as exp(-i k r), attenuation gives Im k < 0;
- attenuation in dB/wavelength becomes the complex speed c (1 + i alpha / (40 pi log10 e)), KRAKEN's;
- mode shapes phi on pykrak's own mesh (water and sediment), normalized as KRAKEN does:
  integral phi^2 / rho dz over the layers + phi(bottom)^2 / rho_b * d Re(gamma~) / d k^2 = 1, with
  gamma~ = sqrt(k^2 - omega^2 / c~_b^2) of the complex basement speed (its lossless problem uses
  Re gamma~); the basement adds -i Im(gamma~) phi(bottom)^2 / rho_b to k^2 (first-order perturbation
  in the layers). Near the cutoff, where Im gamma~ ~ Re gamma~, these differ from the integral of the
  exponential tail and from omega^2 Im(1/c~_b^2) times it by up to 2e-4 in k (measured);
- k: real part Richardson-extrapolated over two meshes (160 vs 320 points per wavelength agree to
  5e-10), imaginary part from the first mesh's shapes (the 160 vs 320 difference, <= 1.6e-6 of |k|
  over 800 random Table 2 environment-frequencies, is the oracle's error);
- pykrak's field is the point-source Green's function G (free space: exp(-i k R) / (4 pi R)) in the
  far-field Hankel form with sqrt(Re k) (KRAKEN: sqrt(k); the two differ by Im k / (2 Re k) per
  mode, < 1e-3 here). KRAKEN FIELD's factor i sqrt(2 pi) exp(i pi/4) over pykrak's
  conj(i exp(-i pi/4) / sqrt(8 pi)) is exactly -4 pi: p = -4 pi G, TL = -20 log10 |p| dB re 1 m.
  `oracle_field` returns that KRAKEN normalization, as datagen.physics.field.pressure does.

Pitfalls of pykrak 3.0.1 handled here (each measured):
- it calls np.trapz, which numpy 2.4 removed;
- it calls plt.show() when it finds no mode, so matplotlib must be headless before it is imported;
- `Env.get_modes(Ng_list=[])` is a mutable default that it appends to, so the first call's mesh
  is silently reused by every later call: always pass a fresh explicit list;
- `rmax` (the range that sets its Richardson-extrapolation stop, error * rmax < 1) is in metres;
- its numba functions compile on first use, about 20-40 s per process (keep one process), and again
  for read-only arrays or for its later-mesh solver (`warm_up` compiles every path before timings);
- it drops modes whose k^2 lies within 1e-5 (relative) of omega^2 / c_basement^2
  (x_min = 1.00001 * omega2 / c_high**2 in krak_routines.solve1): `near_cutoff` flags them.
"""
from __future__ import annotations

from typing import NamedTuple

import matplotlib
import numpy as np

matplotlib.use("Agg")  # before pykrak imports pyplot: its plt.show() must not block or fail
if not hasattr(np, "trapz"):  # numpy >= 2.4; pykrak.krak_routines.get_phi calls np.trapz
    np.trapz = np.trapezoid

from pykrak import field as pk_field  # noqa: E402
from pykrak.pykrak_env import FluidEnv  # noqa: E402

#: Mesh density at which the oracle is converged (k within 1.6e-6 relative of 320's, see above).
CONVERGED_PPW = 160
#: KRAKEN's automatic mesh (20 points per wavelength), the mesh the paper's KRAKEN ran.
KRAKEN_DEFAULT_PPW = 20
#: Longest range of the replicas (m); pykrak refines its mesh until the KEY mode's k^2 error * rmax < 1.
RMAX_M = 20e3
#: pykrak's cutoff margin: modes need k^2 > CUTOFF_MARGIN * omega^2 / c_basement^2.
CUTOFF_MARGIN = 1.00001


class OracleModes(NamedTuple):
    k: np.ndarray  # (M,) complex128, rad/m, descending real part, Im k < 0
    depth_m: np.ndarray  # (N,) pykrak's mesh in water and sediment
    phi: np.ndarray  # (N, M) mode shapes on depth_m, integral phi^2 / rho dz = 1


def mesh_points(layers, freq_hz: float, points_per_wavelength: float) -> list[int]:
    """Mesh points per layer: ceil(ppw * thickness / lambda_min) intervals, lambda_min = c_min / f.

    KRAKEN's "points per wavelength" counts intervals of the shortest wavelength in the layer;
    pykrak's Ng is the number of points, one more than the intervals. KRAKEN's minimum of 10 is kept.
    """
    return [max(int(np.ceil(points_per_wavelength * (lay.bottom_m - lay.top_m) * freq_hz
                            / np.min(lay.speed_m_s))), 10) + 1
            for lay in layers]


def pykrak_env(layers, basement_speed_m_s, basement_density_g_cm3, basement_attenuation_db_wl,
               top_density_g_cm3=0.0) -> FluidEnv:
    """pykrak FluidEnv for fluid `layers` (datagen.physics.environment.Layer-like), pressure-release top.

    A basement density of 0 makes the bottom pressure-release too (pykrak's convention).
    """
    return FluidEnv(
        [np.array(lay.depth_m, float) for lay in layers],
        [np.array(lay.speed_m_s, float) for lay in layers],
        [np.full(len(lay.depth_m), float(lay.density_g_cm3)) for lay in layers],
        [np.full(len(lay.depth_m), float(lay.attenuation_db_wl)) for lay in layers],
        0.0, top_density_g_cm3, 0.0,
        float(basement_speed_m_s), float(basement_density_g_cm3), float(basement_attenuation_db_wl),
        "dbplam",
    )


def modes_of(penv: FluidEnv, layers, freq_hz: float, points_per_wavelength: float,
             rmax_m: float = RMAX_M) -> OracleModes:
    ng = mesh_points(layers, freq_hz, points_per_wavelength)  # fresh list: see the Ng_list pitfall
    k, z, phi, _ = penv.get_modes(float(freq_hz), ng, rmax=rmax_m)
    k = np.asarray(k, np.complex128)
    order = np.argsort(-k.real, kind="stable")
    return OracleModes(k[order], np.asarray(z, float), np.asarray(phi, float)[:, order])


def warm_up(env) -> None:
    """Compile every numba path a run can take, so that timings exclude it: the first two meshes
    (Sturm bisection), the later ones (secant solver, reached only when the error test fails, which
    a huge rmax forces) and the field."""
    layers = env.layers()
    modes = modes_of(environment_env(env), layers, 150.0, KRAKEN_DEFAULT_PPW, rmax_m=1e30)
    field_of(modes, 150.0, [10.0], env.receiver_depth_m, [1e3, 2e3])


def environment_env(env) -> FluidEnv:
    """pykrak FluidEnv of a datagen Environment: env.layers() (water SSP cut/extended to the
    water depth, sediment), fluid halfspace basement, attenuation in dB/wavelength."""
    return pykrak_env(env.layers(), env.basement_speed_m_s, env.basement_density_g_cm3,
                      env.basement_attenuation_db_wl)


def oracle_modes(env, freq_hz: float, points_per_wavelength: float = CONVERGED_PPW) -> OracleModes:
    """Modes of `env` at `freq_hz` from pykrak; k sorted by descending real part."""
    return modes_of(environment_env(env), env.layers(), freq_hz, points_per_wavelength)


def near_cutoff(env, freq_hz: float, k, margin: float = CUTOFF_MARGIN) -> np.ndarray:
    """True where Re(k)^2 lies in (1, margin] x omega^2 / c_basement^2 (default: pykrak's excluded band)."""
    cut2 = (2 * np.pi * freq_hz / env.basement_speed_m_s) ** 2
    k2 = np.real(np.asarray(k)) ** 2
    return (k2 > cut2) & (k2 <= margin * cut2)


def field_of(modes: OracleModes, freq_hz, source_depths_m, receiver_depth_m, ranges_m) -> np.ndarray:
    """KRAKEN-normalized pressure (Z, R) = -4 pi x pykrak's field, source depths x ranges."""
    # writable copies: numba compiles read-only arrays (e.g. datagen.problem.grids') as another type, ~2 s each
    zs = np.array(source_depths_m, float)
    r = np.array(ranges_m, float)
    if modes.k.size == 0:
        return np.zeros((zs.size, r.size), np.complex128)
    # pykrak: (sources, receivers, ranges); one receiver here. rr_offset 0: no array tilt.
    p = pk_field.get_pressure(modes.k, modes.depth_m, modes.phi, zs, np.array([float(receiver_depth_m)]),
                              r, np.zeros(1), float(freq_hz))
    return -4 * np.pi * p[:, 0, :]


def oracle_field(env, freqs_hz, source_depths_m, ranges_m,
                 points_per_wavelength: float = CONVERGED_PPW) -> np.ndarray:
    """Complex pressure (F, Z, R) in KRAKEN normalization at the receiver env.receiver_depth_m."""
    penv, layers = environment_env(env), env.layers()
    return np.stack([field_of(modes_of(penv, layers, f, points_per_wavelength), f, source_depths_m,
                              env.receiver_depth_m, ranges_m)
                     for f in np.atleast_1d(np.asarray(freqs_hz, float))])


def coupled_field(envs, node_ranges_m, freq_hz: float, source_depth_m: float, receiver_depths_m, ranges_m,
                  points_per_wavelength: float = CONVERGED_PPW) -> np.ndarray:
    """pykrak's one-way coupled-mode field (coupled_modes.compute_arr_cm_pressure: stair-step segments
    centred on the nodes, pressure and radial velocity matched at each step) of a source at
    source_depth_m at node 0, at receivers (Z,) x ranges (R,) -> (Z, R), KRAKEN-normalized up to one
    constant phase factor (compare magnitudes, or fit it). Node 0 is where the source is; by
    reciprocity that is datagen.physics.track's receiver end.

    pykrak 3.0.1's adiabatic module does not import (it names a package `pykark` and a missing
    `pressure_calc`), so coupled modes are the oracle; in its grid merge the branch for a segment
    shallower than the one before indexes by the mode count (`new_phi1[phi1.shape[1]:]`), so only
    tracks whose water deepens away from node 0 are fed to it."""
    from pykrak.coupled_modes import compute_arr_cm_pressure, get_seg_interface_grid
    depths = [e.bottom_depth_m for e in envs]
    if np.any(np.diff(depths) < 0):
        raise ValueError("coupled_field: the bottom must deepen away from node 0 (see the docstring)")
    krs, phis, zs, rhos = [], [], [], []
    for env in envs:
        m = oracle_modes(env, freq_hz, points_per_wavelength)
        z = m.depth_m
        first = np.r_[True, np.diff(z) > 0]  # an interface point appears twice: water above, sediment below
        rho = np.where(z < env.water_depth_m, env.water_density_g_cm3, env.sediment_density_g_cm3)
        rho = np.where((z == env.water_depth_m) & first, env.water_density_g_cm3, rho)
        krs.append(np.ascontiguousarray(m.k))
        phis.append(np.ascontiguousarray(m.phi))
        zs.append(np.ascontiguousarray(z))
        rhos.append(np.ascontiguousarray(rho, float))
    p = compute_arr_cm_pressure(2 * np.pi * freq_hz, krs, phis, zs, rhos, [e.basement_density_g_cm3 for e in envs],
                                [complex(e.basement_speed_m_s) for e in envs],
                                get_seg_interface_grid(np.asarray(node_ranges_m, float)), float(source_depth_m),
                                np.array(receiver_depths_m, float), np.array(ranges_m, float), False)
    return -4 * np.pi * p
