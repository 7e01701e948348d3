"""Trapped normal modes of a layered fluid waveguide, for a whole band at once.

The model is KRAKEN's: pressure-release surface, fluid layers with sound speed linear between
SSP nodes, a fluid basement halfspace, trapped modes only (phase speed below the basement
speed, KRAKEN's cHigh), lossless modes first and attenuation added by first-order perturbation.

Method (not KRAKEN's finite differences, but the same continuous problem solved to ~1e-11):
the depth equation (u'/rho)' + (omega^2/c^2 - k^2) u / rho = 0 is integrated as the 2-vector
y = (u, u'/rho) through sublayers. In an isovelocity sublayer the propagator is exact (cos/sin or
cosh/sinh). Where c varies, sublayers use the 4th-order Magnus propagator (two Gauss points),
which stays exact for constant c. The Pruefer angle theta, with tan(theta) = u / (u'/rho), counts
the zeros of u exactly (phase advance in oscillatory sublayers, sign changes in evanescent ones).
Two sweeps, down from the surface and up from the basement condition, meet at the slowest sound
speed; Theta(k^2), the sum of their angles there minus pi, is continuous and strictly decreasing,
and mode m (m = 0, 1, ...) is its root Theta = m*pi. The mode count is read from Theta at the
cutoff, so no mode can be missed or doubled; roots are polished by a safeguarded Newton
iteration (slope from the Pruefer identity) over every (frequency, mode) pair at once.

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
from numba import njit, vectorize

from datagen.physics.environment import Environment

#: attenuation in dB/wavelength -> loss tangent delta of c(1 + i delta): 40 pi log10(e)
DB_WL_PER_LOSS_TANGENT = 40.0 * np.pi * np.log10(np.e)
#: KRAKEN's margin above the cutoff: XMin = 1.00001 omega^2 / cHigh^2
CUTOFF_MARGIN = 1.00001
#: Magnus sublayers per wavelength where the sound speed varies
MAGNUS_PER_WAVELENGTH = 12
#: largest evanescent growth exponent per sublayer (keeps cosh far from overflow)
MAX_GROWTH_PER_SUBLAYER = 40.0
#: Newton stops when its step in x = sqrt(k_top^2 - k^2) is below this fraction of the span of x searched
NEWTON_RTOL = 1e-10
_GAUSS = np.array([0.5 - np.sqrt(3) / 6, 0.5 + np.sqrt(3) / 6])
_SQRT3_12 = math.sqrt(3.0) / 12.0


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
    slowness2_gauss: np.ndarray  # (J, 2) Re(1/c~^2) at the Gauss points, s^2/m^2 (KRAKEN's lossless problem)
    slowness2_mid: np.ndarray  # (J,) complex 1/c~^2 at the midpoint, for the attenuation
    nodes: tuple  # per layer (depth_m, speed_m_s, attenuation_db_wl), to evaluate c anywhere
    match: int  # boundary where the sweeps meet: the deepest node of slowest sound

    @classmethod
    def of(cls, env: Environment, fmax_hz: float) -> "Sublayers":
        cmin = env.min_speed_m_s()
        tops, hs, rhos, s2g, s2m = [], [], [], [], []
        for lay in env.layers():
            for (z0, z1), (c0, c1) in zip(zip(lay.depth_m[:-1], lay.depth_m[1:]),
                                          zip(lay.speed_m_s[:-1], lay.speed_m_s[1:])):
                h = z1 - z0
                if h <= 0:
                    continue
                n = 1
                if c0 != c1:
                    n = int(np.ceil(h * MAGNUS_PER_WAVELENGTH * fmax_hz / min(c0, c1)))
                growth = h * 2 * np.pi * fmax_hz * np.sqrt(max(0.0, 1 / cmin**2 - 1 / max(c0, c1) ** 2))
                n = max(n, int(np.ceil(growth / MAX_GROWTH_PER_SUBLAYER)))
                edges = z0 + h * np.arange(n + 1) / n
                for a, b in zip(edges[:-1], edges[1:]):
                    zg = a + (b - a) * _GAUSS
                    cg = c0 + (c1 - c0) * (zg - z0) / h
                    cm = c0 + (c1 - c0) * (0.5 * (a + b) - z0) / h
                    tops.append(a)
                    hs.append(b - a)
                    rhos.append(lay.density_g_cm3)
                    s2g.append(complex_slowness2(cg, lay.attenuation_db_wl).real)
                    s2m.append(complex_slowness2(cm, lay.attenuation_db_wl))
        nodes = tuple((lay.depth_m, lay.speed_m_s, lay.attenuation_db_wl) for lay in env.layers())
        tops = np.array(tops)
        bounds = np.append(tops, tops[-1] + hs[-1])
        slow = np.concatenate([complex_slowness2(c, a).real for _, c, a in nodes])
        node_z = np.concatenate([z for z, _, _ in nodes])
        deepest = node_z[slow == slow.max()].max()
        match = int(np.argmin(np.abs(bounds - deepest)))
        return cls(tops, np.array(hs), np.array(rhos), np.array(s2g), np.array(s2m), nodes, match)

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
def _step(u0, v0, h, rho, q1, q2):
    """Propagate y = (u, u'/rho) down one sublayer of thickness h (m).

    q1, q2: omega^2/c^2 - k^2 (1/m^2) at the two Gauss points. Returns (u1, v1, zeros of u in
    (0, h], integral of u^2 dz over the sublayer). The propagator is exp(Omega) = C I + S Omega
    with Omega the 4th-order Magnus exponent; its diagonal term a vanishes for constant c,
    where the step is exact.
    """
    a = _SQRT3_12 * h * h * (q2 - q1)
    qbar = 0.5 * (q1 + q2)
    sigma = a * a - h * h * qbar  # eigenvalue^2 of Omega: > 0 evanescent, < 0 oscillatory
    r = math.sqrt(abs(sigma))
    osc = sigma < 0.0
    if osc:
        C = math.cos(r)
        S = math.sin(r) / r if r > 1e-150 else 1.0
    else:
        C = math.cosh(r)
        S = math.sinh(r) / r if r > 1e-150 else 1.0
    beta = a * u0 + h * rho * v0  # (Omega y0)_u
    u1 = C * u0 + S * beta
    v1 = C * v0 + S * (-(h * qbar / rho) * u0 - a * v0)
    # zeros: oscillatory u = R sin(r t + phi0); evanescent u has at most one, at a sign change
    if osc:
        zeros = math.floor((_angle(u0 * r, beta) + r) / math.pi)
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


@vectorize(["float64(float64, float64, float64, float64, float64, float64)"], cache=True)
def _partial_u(u0, v0, h, rho, q1, q2):
    """u after a (partial) step: mode shapes between sublayer boundaries."""
    return _step(u0, v0, h, rho, q1, q2)[0]


@njit(cache=True)
def _shoot_kernel(omega2, lam, slow_g, thick, rho, match, rho_b, sb_re, sb_im, keep,
                  theta, slope, starts, integrals, ends):
    """Shoot every (omega2, lam) pair down from the surface and up from the basement to the
    matching boundary. Each sweep grows into its direction of integration (the matching
    boundary sits at the slowest speed, so evanescent regions lie beyond it), which keeps Theta
    smooth. Going up, (u, -u'/rho) obeys the same equations in the flipped depth, so `_step`
    serves both ways. The slope follows from the Pruefer identity
    d(theta)/d(k^2) = -integral(u^2/rho) / |y|^2. Writes theta, slope and, if keep, each
    sublayer's starting state (u, w, log scale) and integral, and the two end states."""
    J = len(thick)
    for p in range(len(lam)):
        w2, L = omega2[p], lam[p]
        root = cmath.sqrt(complex(L - w2 * sb_re, -w2 * sb_im))
        gamma, dgamma = root.real, (0.5 / root).real
        total, angles, rate = 0.0, 0.0, 0.0
        for down in (True, False):
            if down:
                u, w, acc, lo, hi, step, g1, g2 = 0.0, 1.0, 0.0, 0, match, 1, 0, 1
            else:
                u, w, acc, lo, hi, step, g1, g2 = 1.0, gamma / rho_b, dgamma / rho_b, J - 1, match - 1, -1, 1, 0
            logscale = 0.0
            for j in range(lo, hi, step):
                u1, w1, nz, integral = _step(u, w, thick[j], rho[j], w2 * slow_g[j, g1] - L, w2 * slow_g[j, g2] - L)
                if keep:
                    starts[p, j, 0], starts[p, j, 1], starts[p, j, 2] = u, w, logscale
                    integrals[p, j] = integral
                total += nz
                n2 = u1 * u1 + w1 * w1
                n = math.sqrt(n2)
                acc = (acc + integral / rho[j]) / n2  # int u^2/rho, at the running scale
                u, w, logscale = u1 / n, w1 / n, logscale + math.log(n)
            angles += _angle(u, w)
            rate += acc / (u * u + w * w)
            if keep:
                k0 = 0 if down else 3
                ends[p, k0], ends[p, k0 + 1], ends[p, k0 + 2] = u, w, logscale
        theta[p] = (total - 1.0) * math.pi + angles
        slope[p] = -rate


@dataclass
class _Shooting:
    theta: np.ndarray  # Theta(k^2): root m * pi for mode m
    slope: np.ndarray  # dTheta/d(k^2) (m^2), negative
    starts: np.ndarray  # (..., J, 3): (u, w, log scale) where each sublayer's integration starts
    integrals: np.ndarray  # (..., J): integral of u^2 dz at that start's scale
    ends: np.ndarray  # (..., 6): (u, v, log scale) down and (u, -v, log scale) up, at the match


def _shoot(sub: Sublayers, omega2, lam, rho_b, slow2_b, keep=False) -> _Shooting:
    """Theta and its slope at every k^2 = lam (omega2 broadcasts against lam)."""
    omega2, lam = np.broadcast_arrays(np.asarray(omega2, float), np.asarray(lam, float))
    shape, P, J = lam.shape, lam.size, len(sub.top_m)
    theta, slope = np.empty(P), np.empty(P)
    starts = np.empty((P, J, 3) if keep else (1, 1, 3))
    integrals = np.empty((P, J) if keep else (1, 1))
    ends = np.empty((P, 6) if keep else (1, 6))
    _shoot_kernel(omega2.ravel(), lam.ravel(), sub.slowness2_gauss, sub.thickness_m, sub.density_g_cm3,
                  sub.match, rho_b, slow2_b.real, slow2_b.imag, keep, theta, slope, starts, integrals, ends)
    if not keep:
        return _Shooting(theta.reshape(shape), slope.reshape(shape), starts, integrals, ends)
    return _Shooting(theta.reshape(shape), slope.reshape(shape), starts.reshape(shape + (J, 3)),
                     integrals.reshape(shape + (J,)), ends.reshape(shape + (6,)))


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
        lam = self._lam[:, :, None]
        j = np.clip(np.searchsorted(sub.top_m, z, side="right") - 1, 0, len(sub.top_m) - 1)
        down = j < sub.match
        origin = np.where(down, sub.top_m[j], sub.top_m[j] + sub.thickness_m[j])
        dz = np.clip(np.where(down, z - origin, origin - z), 0.0, sub.thickness_m[j])
        zg = origin[:, None] + np.where(down, 1.0, -1.0)[:, None] * dz[:, None] * _GAUSS
        s2 = sub.slowness2(zg.ravel()).reshape(zg.shape)
        u0, w0, amp = (a[..., j] for a in self._starts)
        u = _partial_u(u0, w0, dz, sub.density_g_cm3[j], omega2 * s2[:, 0] - lam, omega2 * s2[:, 1] - lam)
        phi = u * amp
        slow2_b = complex_slowness2(self.env.basement_speed_m_s, self.env.basement_attenuation_db_wl)
        gamma = basement_decay(self._lam, omega2[:, :, 0], slow2_b)[:, :, None]
        below = z > sub.bottom_m
        tail = (self._tail_sign * np.exp(self._tail))[:, :, None] * np.exp(-gamma * np.where(below, z - sub.bottom_m, 0.0))
        phi = np.where(below, tail, phi)
        return np.where(self.valid[:, :, None], phi, 0.0)


def _newton(f, x, lo, hi, tol, max_iter=50):
    """Vectorized Newton for increasing f on brackets [lo, hi] with f(lo) <= 0 <= f(hi).

    f(x, active) returns (value, slope) for the active entries. A step that leaves the bracket
    is replaced by bisection, so the iteration cannot escape to a neighbouring mode."""
    active = np.arange(len(x))
    for _ in range(max_iter):
        xa, la, ha = x[active], lo[active], hi[active]
        fx, dfx = f(xa, active)
        left = fx <= 0
        la, ha = np.where(left, xa, la), np.where(left, ha, xa)
        with np.errstate(divide="ignore", invalid="ignore"):
            step = fx / dfx
        new = xa - step
        new = np.where((new >= la) & (new <= ha), new, 0.5 * (la + ha))
        x[active], lo[active], hi[active] = new, la, ha
        active = active[~((np.abs(step) <= tol[active]) | (ha - la <= tol[active]))]
        if len(active) == 0:
            break
    return x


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

    def theta(x, w2, top):  # increasing in x, with its slope
        sh = _shoot(sub, w2, top - x * x, rho_b, slow2_b)
        return sh.theta, -2 * x * sh.slope

    xs = span[:, None] * np.linspace(0.0, 1.0, scan_points)[None, :]  # (F, K)
    th, _ = theta(xs, omega2[:, None], lam_top[:, None])
    count = np.where(span > 0, np.ceil(th[:, -1] / np.pi), 0).astype(int).clip(min=0)
    M = int(count.max(initial=0))
    fi, m = np.nonzero(np.arange(M)[None, :] < count[:, None])
    target = m * np.pi
    # bracket each (frequency, mode) root inside its scan cell
    cell = np.clip((th[fi] <= target[:, None]).sum(1) - 1, 0, scan_points - 2)
    lo, hi = xs[fi, cell], xs[fi, cell + 1]
    t_lo, t_hi = th[fi, cell] - target, th[fi, cell + 1] - target
    x0 = (lo * t_hi - hi * t_lo) / (t_hi - t_lo)  # regula falsi start inside the cell

    def residual(x, i):
        t, dt = theta(x, omega2[fi[i]], lam_top[fi[i]])
        return t - target[i], dt

    x = _newton(residual, x0, lo, hi, tol=NEWTON_RTOL * span[fi])
    lam = np.zeros((len(freqs_hz), M))
    lam[fi, m] = lam_top[fi] - x * x

    # shapes, normalization and the attenuation perturbation at the lossless roots
    w2 = omega2[:, None]
    valid = np.arange(M)[None, :] < count[:, None]
    lam = np.where(valid, lam, lam_top[:, None])  # padding: any value above the cutoff
    sh = _shoot(sub, w2, lam, rho_b, slow2_b, keep=True)
    ud, vd, ld, uu, wu, lu = np.moveaxis(sh.ends, -1, 0)
    c = (ud * uu - vd * wu) / (uu**2 + wu**2)  # scale of the upward solution onto the downward one
    up_log = ld - lu + np.log(np.abs(c))
    below = np.arange(len(sub.top_m)) >= sub.match  # sublayers of the upward sweep
    sign = np.where(below, np.sign(c)[..., None], 1.0)
    logs = sh.starts[..., 2] + np.where(below, up_log[..., None], 0.0)
    ref = np.maximum(logs.max(-1), up_log)
    integ = sh.integrals * np.exp(2 * (logs - ref[..., None]))  # int u^2 dz, common scale
    u2_b = np.exp(2 * (up_log - ref)) / rho_b  # u^2/rho at the basement top, common scale
    # KRAKEN's basement terms, with gt = sqrt(k^2 - omega^2/c~_b^2) complex: the norm takes the
    # slope of the halfspace condition, d Re(gt)/d(k^2) = Re(1/(2 gt)) (the exponential tail's
    # integral when lossless), and the perturbation takes the condition's imaginary part
    gt = np.sqrt(lam - w2 * slow2_b + 0j)
    rho = sub.density_g_cm3
    norm2 = (integ / rho).sum(-1) + u2_b * np.real(0.5 / gt)
    dlam = (w2 * (integ / rho * sub.slowness2_mid.imag).sum(-1) - u2_b * gt.imag) / norm2
    k = np.where(valid, np.sqrt(lam + 1j * dlam), 0)
    lognorm = ref + 0.5 * np.log(norm2)
    u0, w0 = sh.starts[..., 0], sh.starts[..., 1]
    amp = sign * np.exp(logs - lognorm[..., None])
    return Modes(env, freqs_hz, k, count, sub, lam, (u0, w0, amp), up_log - lognorm, np.sign(c))
