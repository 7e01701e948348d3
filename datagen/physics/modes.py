"""Trapped normal modes of a layered fluid waveguide, for a whole band at once.

The model is KRAKEN's: pressure-release surface, fluid layers with sound speed linear between
SSP nodes, a fluid basement halfspace, trapped modes only (phase speed below the basement
speed, KRAKEN's cHigh), lossless modes first and attenuation added by first-order perturbation.

Method (not KRAKEN's finite differences, but the same continuous problem solved to ~1e-11):
the depth equation (u'/rho)' + (omega^2/c^2 - k^2) u / rho = 0 is integrated as the 2-vector
y = (u, u'/rho) through sublayers. In an isovelocity sublayer the propagator is exact (cos/sin or
cosh/sinh). Where c varies, sublayers use the 6th-order Magnus propagator (three Gauss points),
which stays exact for constant c. The Pruefer angle theta, with tan(theta) = u / (u'/rho), counts
the zeros of u exactly (phase advance in oscillatory sublayers, sign changes in evanescent ones).
Two sweeps, down from the surface and up from the basement condition, meet at the slowest sound
speed; Theta(k^2), the sum of their angles there minus pi, is continuous and strictly decreasing,
and mode m (m = 0, 1, ...) is its root Theta = m*pi. The mode count is read from Theta at the
cutoff, so no mode can be missed or doubled. The whole band is solved in one compiled pass: each
root is polished by a safeguarded Newton iteration (slope from the Pruefer identity) on the bracket
that the previous mode's root opens, started from the same mode's roots at the previous three
frequencies, so a root costs about two shootings.

Conventions (KRAKEN's): time dependence such that the field goes as exp(-i k r), so Im k < 0;
modes normalized to integral(phi^2 / rho dz) = 1 including the basement tail; rho in g/cm3.
Like KRAKEN, modes with k^2 within 1e-5 (relative) of the cutoff omega^2/c_basement^2 are not
kept: their normalization diverges there and their amplitude in the water vanishes.
"""
from __future__ import annotations

import cmath
import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from datagen.physics.environment import Environment

#: attenuation in dB/wavelength -> loss tangent delta of c(1 + i delta): 40 pi log10(e)
DB_WL_PER_LOSS_TANGENT = 40.0 * np.pi * np.log10(np.e)
#: KRAKEN's margin above the cutoff: XMin = 1.00001 omega^2 / cHigh^2
CUTOFF_MARGIN = 1.00001
#: Magnus sublayers per wavelength where the sound speed varies: at 6 the 6th-order step's k is
#: within 1e-9 of a 16x finer solve on drawn profiles (the 4th-order step needed 12 for 2e-9)
MAGNUS_PER_WAVELENGTH = 6
#: largest evanescent growth exponent per sublayer (keeps cosh far from overflow)
MAX_GROWTH_PER_SUBLAYER = 40.0
#: Newton stops when its step in x = sqrt(k_top^2 - k^2) is below this fraction of the span of x
#: searched; the root is then the point last shot (its states give the shapes), within about one
#: such step of the polished root: k within 1e-12 (relative)
NEWTON_RTOL = 1e-12
#: the three Gauss-Legendre points of a sublayer, as fractions of its thickness
_GAUSS = np.array([0.5 - np.sqrt(15) / 10, 0.5, 0.5 + np.sqrt(15) / 10])
_SQRT15_3 = math.sqrt(15.0) / 3.0


def complex_slowness2(speed_m_s, attenuation_db_wl):
    """1 / c~^2 (s^2/m^2) with KRAKEN's complex speed c~ = c (1 + i alpha / (40 pi log10 e))."""
    c = np.asarray(speed_m_s, float) * (1.0 + 1j * np.asarray(attenuation_db_wl, float) / DB_WL_PER_LOSS_TANGENT)
    return 1.0 / c**2


@dataclass(frozen=True)
class Sublayers:
    """The water column and sediment cut into sublayers, each with two Gauss points."""

    top_m: np.ndarray  # (J,)
    thickness_m: np.ndarray  # (J,)
    density_g_cm3: np.ndarray  # (J,)
    slowness2_gauss: np.ndarray  # (J, 3) Re(1/c~^2) at the Gauss points, s^2/m^2 (KRAKEN's lossless problem)
    slowness2_mid: np.ndarray  # (J,) complex 1/c~^2 at the midpoint, for the attenuation
    nodes: tuple  # per layer (depth_m, speed_m_s, attenuation_db_wl), to evaluate c anywhere
    match: int  # boundary where the sweeps meet: the deepest node of slowest sound

    @classmethod
    def of(cls, env: Environment, fmax_hz: float) -> "Sublayers":
        layers = env.layers()
        cmin = min(float(lay.speed_m_s.min()) for lay in layers)
        tops, hs, rhos, s2g, s2m = [], [], [], [], []
        for lay in layers:
            z, c = lay.depth_m.tolist(), lay.speed_m_s.tolist()
            for z0, z1, c0, c1 in zip(z[:-1], z[1:], c[:-1], c[1:]):
                h = z1 - z0
                if h <= 0:
                    continue
                n = 1
                if c0 != c1:
                    n = math.ceil(h * MAGNUS_PER_WAVELENGTH * fmax_hz / min(c0, c1))
                growth = h * 2 * math.pi * fmax_hz * math.sqrt(max(0.0, 1 / cmin**2 - 1 / max(c0, c1) ** 2))
                n = max(n, math.ceil(growth / MAX_GROWTH_PER_SUBLAYER))
                edges = z0 + h * np.arange(n + 1) / n  # a segment's n sublayers at once
                a, b = edges[:-1], edges[1:]
                zg = a[:, None] + (b - a)[:, None] * _GAUSS
                tops.append(a)
                hs.append(b - a)
                rhos.append(np.full(n, lay.density_g_cm3))
                s2g.append(complex_slowness2(c0 + (c1 - c0) * (zg - z0) / h, lay.attenuation_db_wl).real)
                s2m.append(complex_slowness2(c0 + (c1 - c0) * (0.5 * (a + b) - z0) / h, lay.attenuation_db_wl))
        nodes = tuple((lay.depth_m, lay.speed_m_s, lay.attenuation_db_wl) for lay in layers)
        tops, hs, rhos, s2g, s2m = (np.concatenate(v) for v in (tops, hs, rhos, s2g, s2m))
        bounds = np.append(tops, tops[-1] + hs[-1])
        slow = np.concatenate([complex_slowness2(c, a).real for _, c, a in nodes])
        node_z = np.concatenate([z for z, _, _ in nodes])
        deepest = node_z[slow == slow.max()].max()
        match = int(np.argmin(np.abs(bounds - deepest)))
        return cls(tops, hs, rhos, s2g, s2m, nodes, match)

    @property
    def max_slowness2(self) -> float:
        """Largest Re(1/c~^2) anywhere in the water and sediment (at a speed node)."""
        return max(float(complex_slowness2(c, a).real.max()) for _, c, a in self.nodes)

    @property
    def bottom_m(self) -> float:
        return float(self.top_m[-1] + self.thickness_m[-1])

    def slowness2(self, depth_m):
        """Re(1/c~^2) (s^2/m^2) at depth_m (in the water or sediment)."""
        depth_m = np.asarray(depth_m, float)
        out = np.empty_like(depth_m)
        for i, (z, c, alpha) in enumerate(self.nodes):
            sel = (depth_m >= z[0]) & ((depth_m <= z[-1]) if i == len(self.nodes) - 1 else (depth_m < z[-1]))
            out[sel] = complex_slowness2(np.interp(depth_m[sel], z, c), alpha).real
        return out


def basement_decay(lam, omega2, slowness2_b):
    """Decay rate (1/m) of a mode in the basement: Re sqrt(k^2 - omega^2/c~_b^2), as KRAKEN's
    lossless halfspace condition (the complex basement speed enters before the real part)."""
    return np.sqrt(lam - omega2 * slowness2_b + 0j).real


@njit(cache=True)
def _propagator(h, rho, q1, q2, q3):
    """exp(Omega) = C I + S Omega over one sublayer of thickness h (m), Omega = [[a, b], [c, -a]] the
    6th-order Magnus exponent (Blanes, Casas, Oteo and Ros, Phys. Rep. 470, 2009) of y = (u, u'/rho),
    from A = [[0, rho], [-q/rho, 0]] at the three Gauss points (q = omega^2/c^2 - k^2, 1/m^2).
    Omega stays traceless, and reduces to h A exactly for constant c, where the step is exact.
    Returns (a, b, c, sigma = a^2 + b c, r = sqrt|sigma|, C, S)."""
    # alpha1 = h A(q2), alpha2 = sqrt(15) h / 3 (A3 - A1), alpha3 = 10 h / 3 (A3 - 2 A2 + A1); the last
    # two have only a lower-left entry, so every commutator is a few products of these scalars
    B, hr = h * rho, h / rho  # one division: the constants' are multiplications by reciprocals
    c1 = -hr * q2
    c2 = -_SQRT15_3 * hr * (q3 - q1)
    c3 = -(10.0 / 3.0) * hr * (q3 - 2.0 * q2 + q1)
    # X = -20 alpha1 - alpha3 + [alpha1, alpha2], Y = alpha2 - [alpha1, 2 alpha3 + [alpha1, alpha2]] / 60
    ax, bx, cx = B * c2, -20.0 * B, -20.0 * c1 - c3
    ay, by, cy = -B * c3 * (1.0 / 30.0), B * B * c2 * (1.0 / 30.0), c2 - c1 * B * c2 * (1.0 / 30.0)
    # Omega = alpha1 + alpha3 / 12 + [X, Y] / 240
    a = (bx * cy - by * cx) * (1.0 / 240.0)
    b = B + (ax * by - ay * bx) * (1.0 / 120.0)
    c = c1 + c3 * (1.0 / 12.0) + (cx * ay - cy * ax) * (1.0 / 120.0)
    sigma = a * a + b * c  # eigenvalue^2 of Omega: > 0 evanescent, < 0 oscillatory
    r = math.sqrt(abs(sigma))
    if sigma < 0.0:
        C = math.cos(r)
        S = math.sin(r) / r if r > 1e-150 else 1.0
    else:
        C = math.cosh(r)
        S = math.sinh(r) / r if r > 1e-150 else 1.0
    return a, b, c, sigma, r, C, S


@njit(cache=True)
def _step(u0, v0, h, rho, q1, q2, q3):
    """Propagate y = (u, u'/rho) down one sublayer of thickness h (m) by `_propagator`.

    q1, q2, q3: omega^2/c^2 - k^2 (1/m^2) at the three Gauss points. Returns (u1, v1, zeros of u in
    (0, h], integral of u^2 dz over the sublayer)."""
    a, b, c, sigma, r, C, S = _propagator(h, rho, q1, q2, q3)
    beta = a * u0 + b * v0  # (Omega y0)_u
    u1 = C * u0 + S * beta
    v1 = C * v0 + S * (c * u0 - a * v0)
    # zeros: oscillatory u = R sin(r t + phi0) has floor((phi0 + r) / pi) of them, which is its sign
    # change when r < pi (0 or 1 zero: the Magnus sublayers), and phi0 = 0 where u0 = 0 (a sweep's
    # start at the surface); evanescent u has at most one, at a sign change
    if sigma < 0.0 and r >= math.pi:
        zeros = math.floor(((_angle(u0 * r, beta) if u0 != 0.0 else 0.0) + r) / math.pi)
    else:
        zeros = 1.0 if u0 * u1 < 0.0 else 0.0
    # integral of u(t)^2, t in [0, 1]: u0^2 int C^2 + beta^2 int S^2 + 2 u0 beta int C S, with
    # sinh(2r)/(2r) = C S and a series where (C S - 1) / (2 sigma) cancels
    cs = C * S
    if abs(sigma) < 1e-3:
        g1 = 1.0 / 3.0 + sigma * (2.0 / 15.0 + sigma * (4.0 / 315.0))
    else:
        g1 = (cs - 1.0) / (2.0 * sigma)
    integral = h * (u0 * u0 * 0.5 * (1.0 + cs) + beta * beta * g1 + u0 * beta * S * S)
    return u1, v1, zeros, integral


@njit(cache=True)
def _angle(u, v):
    """Pruefer angle of (u, v) modulo pi, in [0, pi)."""
    t = math.atan2(u, v)
    if t < 0.0:
        t += math.pi
    return 0.0 if t >= math.pi else t


@njit(cache=True)
def _shapes_kernel(count, omega2, lam, u0, w0, amp, j_of, dz, rho, s2, chain, below, tail, out):
    """out[f, m, z] = phi_m(z) at frequency f: u after the partial step dz from the start of the
    sublayer j_of[z] (Gauss-point slownesses s2[z] of that partial step), times the start's
    amplitude; below the sediment (below[z] > 0) the basement tail times exp(-gamma below[z])
    (tail = (amplitude, gamma) per mode). Padding (m >= count[f]) is 0.

    Where the speed is constant (s2[z] equal at its Gauss points) and the mode oscillates, u =
    u0 cos(kappa dz) + rho w0 sin(kappa dz) / kappa, the step's own exact form; at a depth chained
    to the previous one (chain[z]: the same constant sublayer) its (cos, sin) follow from the
    previous depth's by angle addition, one sine and cosine per spacing instead of per depth."""
    F, M, Z = out.shape
    for f in range(F):
        for m in range(M):
            if m >= count[f]:
                out[f, m, :] = 0.0
                continue
            L = lam[f, m]
            have, kappa, co, si, d_prev, cd, sd = False, 0.0, 1.0, 0.0, -1.0, 1.0, 0.0
            for z in range(Z):
                if below[z] > 0.0:
                    out[f, m, z] = tail[f, m, 0] * math.exp(-tail[f, m, 1] * below[z])
                    have = False
                    continue
                j = j_of[z]
                q1 = omega2[f] * s2[z, 0] - L
                if s2[z, 0] == s2[z, 1] == s2[z, 2] and q1 > 0.0:
                    if chain[z] and have:
                        d = dz[z] - dz[z - 1]
                        if d != d_prev:
                            cd, sd, d_prev = math.cos(kappa * d), math.sin(kappa * d), d
                        co, si = co * cd - si * sd, si * cd + co * sd
                    else:
                        kappa = math.sqrt(q1)
                        co, si, have, d_prev = math.cos(kappa * dz[z]), math.sin(kappa * dz[z]), True, -1.0
                    out[f, m, z] = amp[f, m, j] * (co * u0[f, m, j] + rho[j] * w0[f, m, j] * si / kappa)
                    continue
                have = False
                a, b, c, sigma, r, C, S = _propagator(dz[z], rho[j], q1, omega2[f] * s2[z, 1] - L,
                                                      omega2[f] * s2[z, 2] - L)
                out[f, m, z] = amp[f, m, j] * (C * u0[f, m, j] + S * (a * u0[f, m, j] + b * w0[f, m, j]))


@njit(cache=True)
def _shoot_pair(w2, L, slow_g, thick, rho, match, rho_b, sb_re, sb_im, keep, starts, integrals, ends):
    """Shoot one (omega2, lam) pair down from the surface and up from the basement to the matching
    boundary; returns (Theta, dTheta/d(k^2)). Each sweep grows into its direction of integration
    (the matching boundary sits at the slowest speed, so evanescent regions lie beyond it), which
    keeps Theta smooth. Going up, (u, -u'/rho) obeys the same equations in the flipped depth, so
    `_step` serves both ways. The slope follows from the Pruefer identity
    d(theta)/d(k^2) = -integral(u^2/rho) / |y|^2. If keep, writes each sublayer's starting state
    (u, w, log scale) and integral, and the two end states."""
    J = len(thick)
    root = cmath.sqrt(complex(L - w2 * sb_re, -w2 * sb_im))
    gamma, dgamma = root.real, (0.5 / root).real
    total, angles, rate = 0.0, 0.0, 0.0
    for down in (True, False):
        if down:
            u, w, acc, lo, hi, step, g1, g3 = 0.0, 1.0, 0.0, 0, match, 1, 0, 2
        else:  # upward the Gauss points are met in the other order
            u, w, acc, lo, hi, step, g1, g3 = 1.0, gamma / rho_b, dgamma / rho_b, J - 1, match - 1, -1, 2, 0
        logscale = 0.0
        for j in range(lo, hi, step):
            u1, w1, nz, integral = _step(u, w, thick[j], rho[j], w2 * slow_g[j, g1] - L, w2 * slow_g[j, 1] - L,
                                         w2 * slow_g[j, g3] - L)
            if keep:
                starts[j, 0], starts[j, 1], starts[j, 2] = u, w, logscale
                integrals[j] = integral
            total += nz
            acc += integral / rho[j]  # int u^2/rho, at the running scale
            n2 = u1 * u1 + w1 * w1
            if n2 > 1e100 or n2 < 1e-100:  # rescaled only far from overflow: a step grows by e^40 at most
                n = math.sqrt(n2)
                u1, w1, acc, logscale = u1 / n, w1 / n, acc / n2, logscale + math.log(n)
            u, w = u1, w1
        angles += _angle(u, w)
        rate += acc / (u * u + w * w)
        if keep:
            k0 = 0 if down else 3
            ends[k0], ends[k0 + 1], ends[k0 + 2] = u, w, logscale
    return (total - 1.0) * math.pi + angles, -rate


@njit(cache=True)
def _theta_kernel(omega2, lam, slow_g, thick, rho, match, rho_b, sb_re, sb_im, theta):
    """Theta at every (omega2, lam) pair (the count's shooting at the cutoff)."""
    dummy3, dummy1, dummy6 = np.empty((1, 3)), np.empty(1), np.empty(6)
    for p in range(len(lam)):
        theta[p] = _shoot_pair(omega2[p], lam[p], slow_g, thick, rho, match, rho_b, sb_re, sb_im,
                               False, dummy3, dummy1, dummy6)[0]


@njit(cache=True, error_model="numpy")
def _roots_kernel(omega, lam_top, span, count, scan_points, slow_g, thick, rho, match, rho_b, sb_re, sb_im,
                  rtol, x, starts, integrals, ends):
    """x = sqrt(lam_top - k^2) of every mode m < count[i] at every frequency i, the root of
    Theta(x) = m pi, polished by Newton on the bracket [root of mode m - 1, span] (Theta increases in
    x, so the bracket holds exactly one root, and a step leaving it is replaced by bisection).

    Roots are tracked across frequency: the first frequency's start from a scan of `scan_points`
    cells (regula falsi in the root's cell), a later frequency's from the same mode's roots at up to
    three previous frequencies extrapolated in omega (a quadratic: its error, about 1e-9 of the span
    at 1 Hz steps, leaves one Newton step and the shooting that confirms it), and a mode that appears
    there from the middle of its bracket. The count comes from Theta at the cutoff, so a start can move the work, never the modes.
    The root is the last point shot, whose step was below rtol * span: its sublayer states, kept in
    starts, integrals and ends, give the shapes from the very integration that found the root."""
    dummy3, dummy1, dummy6 = np.empty((1, 3)), np.empty(1), np.empty(6)
    scan_x, scan_t = np.empty(scan_points), np.empty(scan_points)
    for i in range(len(omega)):
        s, n = span[i], count[i]
        if n == 0:
            continue
        w2, top, tol = omega[i] * omega[i], lam_top[i], rtol * span[i]
        if i == 0:
            for c in range(scan_points):
                scan_x[c] = s * c / (scan_points - 1)
                scan_t[c] = _shoot_pair(w2, top - scan_x[c] ** 2, slow_g, thick, rho, match, rho_b, sb_re, sb_im,
                                        False, dummy3, dummy1, dummy6)[0]
        lo_m = 0.0
        for m in range(n):
            target, lo, hi = m * math.pi, lo_m, s
            if i == 0:
                c = 0
                while c < scan_points - 2 and scan_t[c + 1] <= target:
                    c += 1
                t_lo, t_hi = scan_t[c] - target, scan_t[c + 1] - target
                xv = (scan_x[c] * t_hi - scan_x[c + 1] * t_lo) / (t_hi - t_lo)
            elif i >= 3 and m < min(count[i - 1], count[i - 2], count[i - 3]):  # the quadratic through the mode's last three roots
                o, o1, o2, o3 = omega[i], omega[i - 1], omega[i - 2], omega[i - 3]
                xv = (x[i - 1, m] * (o - o2) * (o - o3) / ((o1 - o2) * (o1 - o3))
                      + x[i - 2, m] * (o - o1) * (o - o3) / ((o2 - o1) * (o2 - o3))
                      + x[i - 3, m] * (o - o1) * (o - o2) / ((o3 - o1) * (o3 - o2)))
            elif i >= 2 and m < min(count[i - 1], count[i - 2]):
                xv = x[i - 1, m] + (x[i - 1, m] - x[i - 2, m]) * (omega[i] - omega[i - 1]) / (omega[i - 1] - omega[i - 2])
            elif m < count[i - 1]:
                xv = x[i - 1, m] * omega[i] / omega[i - 1]
            else:
                xv = 0.5 * (lo + hi)
            if not (lo <= xv <= hi):
                xv = 0.5 * (lo + hi)
            for _ in range(50):
                t, dt = _shoot_pair(w2, top - xv * xv, slow_g, thick, rho, match, rho_b, sb_re, sb_im,
                                    True, starts[i, m], integrals[i, m], ends[i, m])
                f, df = t - target, -2.0 * xv * dt
                if f <= 0:
                    lo = xv
                else:
                    hi = xv
                step = f / df
                if abs(step) <= tol or hi - lo <= tol:
                    break
                new = xv - step
                xv = new if lo <= new <= hi else 0.5 * (lo + hi)
            x[i, m] = xv
            lo_m = xv


@njit(cache=True)
def _normalize_kernel(count, omega2, lam, starts, integrals, ends, match, rho, slow_mid_im, rho_b, sb_re, sb_im,
                      k, amp, tail):
    """Each mode's normalization and attenuation from its root's shooting (`_roots_kernel`'s states):
    the upward solution scaled onto the downward one at the matching boundary, integral(phi^2/rho)
    = 1 including the basement tail, and first-order attenuation. Writes k (complex, Im k < 0), the
    amplitude of each sublayer's starting state, and (log amplitude, sign) of u at the basement top.

    KRAKEN's basement terms, with gt = sqrt(k^2 - omega^2/c~_b^2) complex: the norm takes the slope
    of the halfspace condition, d Re(gt)/d(k^2) = Re(1/(2 gt)) (the exponential tail's integral
    when lossless), and the perturbation takes the condition's imaginary part."""
    F, M, J = integrals.shape
    logs = np.empty(J)
    for f in range(F):
        w2 = omega2[f]
        for m in range(count[f]):
            ud, vd, ld, uu, wu, lu = ends[f, m]
            c = (ud * uu - vd * wu) / (uu * uu + wu * wu)  # scale of the upward solution onto the downward one
            up_log = ld - lu + math.log(abs(c))
            sign = 1.0 if c > 0 else (-1.0 if c < 0 else 0.0)
            ref = up_log
            for j in range(J):
                logs[j] = starts[f, m, j, 2] + (up_log if j >= match else 0.0)
                ref = max(ref, logs[j])
            u2_b = math.exp(2 * (up_log - ref)) / rho_b  # u^2/rho at the basement top, common scale
            norm, loss = 0.0, 0.0
            for j in range(J):
                integ = integrals[f, m, j] * math.exp(2 * (logs[j] - ref)) / rho[j]  # int u^2/rho dz, common scale
                norm += integ
                loss += integ * slow_mid_im[j]
            gt = cmath.sqrt(complex(lam[f, m] - w2 * sb_re, -w2 * sb_im))
            norm2 = norm + u2_b * (0.5 / gt).real
            k[f, m] = cmath.sqrt(complex(lam[f, m], (w2 * loss - u2_b * gt.imag) / norm2))
            lognorm = ref + 0.5 * math.log(norm2)
            for j in range(J):
                amp[f, m, j] = (sign if j >= match else 1.0) * math.exp(logs[j] - lognorm)
            tail[f, m, 0], tail[f, m, 1] = up_log - lognorm, sign


@dataclass(frozen=True)
class Modes:
    """Modes of one environment at F frequencies; M = the largest mode count (padding is 0)."""

    env: Environment
    freqs_hz: np.ndarray  # (F,)
    k: np.ndarray  # (F, M) complex128 horizontal wavenumbers (1/m), Im k < 0
    count: np.ndarray  # (F,) number of trapped modes
    _sub: Sublayers
    _lam: np.ndarray  # (F, M) lossless k^2
    _starts: tuple  # (u, w, log amplitude) (F, M, J) where each sublayer's integration starts
    _tail: np.ndarray  # (F, M) log amplitude (signed by _tail_sign) of u at the basement top
    _tail_sign: np.ndarray

    @property
    def phase_speed_m_s(self) -> np.ndarray:
        w = 2 * np.pi * self.freqs_hz[:, None]
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(self.valid, w / self.k.real, np.nan)

    @property
    def valid(self) -> np.ndarray:
        """(F, M) True where a mode exists."""
        return np.arange(self.k.shape[1])[None, :] < self.count[:, None]

    def shapes(self, depths_m) -> np.ndarray:
        """Mode shapes phi (F, M, Z) at depths_m (m, from the surface into the basement)."""
        z = np.atleast_1d(np.asarray(depths_m, float))
        sub = self._sub
        omega2 = (2 * np.pi * self.freqs_hz)[:, None, None] ** 2
        j = np.clip(np.searchsorted(sub.top_m, z, side="right") - 1, 0, len(sub.top_m) - 1)
        down = j < sub.match
        origin = np.where(down, sub.top_m[j], sub.top_m[j] + sub.thickness_m[j])
        dz = np.clip(np.where(down, z - origin, origin - z), 0.0, sub.thickness_m[j])
        zg = origin[:, None] + np.where(down, 1.0, -1.0)[:, None] * dz[:, None] * _GAUSS
        s2 = sub.slowness2(zg.ravel()).reshape(zg.shape)
        slow2_b = complex_slowness2(self.env.basement_speed_m_s, self.env.basement_attenuation_db_wl)
        gamma = basement_decay(self._lam, omega2[:, :, 0], slow2_b)
        tail = np.stack([self._tail_sign * np.exp(self._tail), gamma], -1)
        below = np.where(z > sub.bottom_m, z - sub.bottom_m, 0.0)
        constant = (s2[:, 0] == s2[:, 1]) & (s2[:, 1] == s2[:, 2]) & (below == 0)
        chain = np.r_[False, constant[1:] & constant[:-1] & (j[1:] == j[:-1])]
        u0, w0, amp = self._starts
        out = np.empty(self.k.shape + z.shape)
        _shapes_kernel(self.count, omega2[:, 0, 0], self._lam, u0, w0, amp, j, dz, sub.density_g_cm3, s2, chain,
                       below, tail, out)
        return out


def solve(env: Environment, freqs_hz, scan_points: int = 24) -> Modes:
    """Trapped modes of env at every frequency of freqs_hz (Hz)."""
    freqs_hz = np.atleast_1d(np.asarray(freqs_hz, float))
    sub = Sublayers.of(env, float(freqs_hz.max()))
    omega2 = (2 * np.pi * freqs_hz) ** 2
    slow2_b = complex_slowness2(env.basement_speed_m_s, env.basement_attenuation_db_wl)
    rho_b = env.basement_density_g_cm3
    lam_top = omega2 * sub.max_slowness2  # no trapped mode above: u cannot oscillate anywhere
    lam_cut = CUTOFF_MARGIN * omega2 / env.basement_speed_m_s**2  # KRAKEN: cHigh = basement speed
    span = np.sqrt(np.maximum(lam_top - lam_cut, 0.0))  # x = sqrt(lam_top - lam) in [0, span]

    th = np.empty(len(freqs_hz))  # Theta at the cutoff: the count
    _theta_kernel(omega2, lam_top - span**2, sub.slowness2_gauss, sub.thickness_m, sub.density_g_cm3, sub.match,
                  rho_b, slow2_b.real, slow2_b.imag, th)
    count = np.where(span > 0, np.ceil(th / np.pi), 0).astype(int).clip(min=0)
    M = int(count.max(initial=0))
    F, J = len(freqs_hz), len(sub.top_m)
    x, starts, integrals, ends = np.zeros((F, M)), np.zeros((F, M, J, 3)), np.zeros((F, M, J)), np.zeros((F, M, 6))
    _roots_kernel(2 * np.pi * freqs_hz, lam_top, span, count, scan_points, sub.slowness2_gauss, sub.thickness_m,
                  sub.density_g_cm3, sub.match, rho_b, slow2_b.real, slow2_b.imag, NEWTON_RTOL, x,
                  starts, integrals, ends)
    lam = np.where(np.arange(M)[None, :] < count[:, None], lam_top[:, None] - x * x, lam_top[:, None])
    k, amp, tail = np.zeros((F, M), complex), np.zeros((F, M, J)), np.zeros((F, M, 2))
    _normalize_kernel(count, omega2, lam, starts, integrals, ends, sub.match, sub.density_g_cm3,
                      sub.slowness2_mid.imag, rho_b, slow2_b.real, slow2_b.imag, k, amp, tail)
    return Modes(env, freqs_hz, k, count, sub, lam, (starts[..., 0], starts[..., 1], amp), tail[..., 0], tail[..., 1])
