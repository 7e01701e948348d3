"""The matched-field baselines the paper compares with (Sec. IV): the Bartlett objective of Eq. 14 on
piecewise-normalized magnitudes,

    phi(Theta) = 1 - (sum_f p(f) q(f, Theta))^2 / (sum_f p(f)^2 sum_f q(f, Theta)^2),

p and q the features (Eqs. 2-4, real and >= 0) of the measured and the replica field. phi is 0 for a
replica proportional to the measurement, 1 for an orthogonal one.

- `exhaustive`: the replica database is a dataset's training shards (every environment of its grid at
  every stored range and depth). With unit-norm rows, Eq. 14 of every (sample, replica) pair is one
  matrix product, 1 - (P Q^T)^2, done shard record by record; the best replica per sample is kept
  as a running maximum, so memory stays at one record's replicas. `ReplicaBank` holds the features
  of every replica instead (computed once, 4 F bytes each), so one sample costs one matrix-vector
  product: what its one-sample latency is measured on.
- `focalize`: focalized MFP as SAGA runs it, over the ten parameters it searched (the eight
  environment parameters of Table 2 plus source range and depth), with
  scipy.optimize.differential_evolution driving the normal-mode engine (datagen.physics.modes, datagen.physics.field):
  every candidate is one mode solve at the measurement's frequencies. `x0` may start it from the
  exhaustive search's best replica (Space.start). Bounds (Space.bounds): the training prior alone, the
  grid's span of each parameter, so one the grid fixes (basement density and attenuation) is held at
  its value, as the replicas and the networks hold it; range and depth over the grid's positions.
  Nothing of the validation or test environments enters.
"""
from __future__ import annotations

import sys
import time
from dataclasses import dataclass

import numpy as np

from datagen.common.errors import ConfigError
from datagen.common.progress import Throttle
from datagen.problem.features import N_F, features, features_frequency_major
from datagen.problem.grids import GRID_PARAMETERS, EnvironmentGrid
from datagen.problem.profiles import ProfilePrior

ENV_FIELDS = tuple(name for _, _, name in GRID_PARAMETERS)
#: the ten parameters SAGA searched (Sec. IV), in the order of the search vector
PARAMETERS = ENV_FIELDS + ("range_m", "source_depth_m")


def unit_rows(q: np.ndarray) -> np.ndarray:
    """Rows scaled to unit 2-norm (float32); an all-zero row stays zero."""
    q = np.asarray(q, np.float32)
    n = np.linalg.norm(q, axis=-1, keepdims=True)
    return q / np.where(n > 0, n, 1)


def bartlett(p_feat, q_feat) -> np.ndarray:
    """Eq. 14 between feature vectors (..., F) broadcasting against each other."""
    return 1.0 - np.sum(unit_rows(p_feat) * unit_rows(q_feat), axis=-1) ** 2


@dataclass
class Matches:
    """The best replica per sample: range (m), depth (m), grid environment index, phi (Eq. 14)."""

    range_m: np.ndarray
    depth_m: np.ndarray
    env: np.ndarray
    phi: np.ndarray
    seconds: float = 0.0
    replicas: int = 0


def exhaustive(dataset, mags, n_f: int = N_F, progress: bool = True) -> Matches:
    """Eq. 14 of every sample (magnitudes (N, F) at the dataset's frequencies) against every replica
    of the dataset's training shards; the best replica of each sample."""
    paths = dataset.shards()

    def replicas():
        for i, rel in enumerate(paths):
            for rec in dataset.read_shard(rel):
                yield rec.mag, rec.ranges_m, rec.depths_m, rec.env
            yield i + 1, len(paths)  # a shard done: a progress mark

    found = best_matches(mags, replicas(), n_f, progress)
    if found.replicas == 0:
        raise ConfigError("replicas", str(dataset.root), "a dataset with training shards (the replica database)")
    return found


def best_matches(mags, replicas, n_f: int = N_F, progress: bool = True) -> Matches:
    """The best of `replicas` for each sample: an iterable of (magnitudes (Z, R, F), ranges_m (R,),
    depths_m (Z,), environment index) blocks, with (done, total) progress marks between them."""
    t0 = time.perf_counter()
    throttle = Throttle()
    p = unit_rows(features(np.asarray(mags), n_f))
    best = _Best(len(p))
    for block in replicas:
        if len(block) == 2:
            if progress and throttle.due(final=block[0] == block[1]):
                (done, total), dt = block, time.perf_counter() - t0
                print(f"mfp exhaustive: {done}/{total}, {best.seen:,} replicas x {len(p)} samples, "
                      f"{best.seen * len(p) / max(dt, 1e-9):,.0f} pairs/s, ETA {dt / done * (total - done):.0f} s",
                      file=sys.stderr, flush=True)
            continue
        mag, ranges_m, depths_m, e = block
        best.update(p @ unit_rows(features(mag.reshape(-1, mag.shape[-1]), n_f)).T, *_positions(ranges_m, depths_m), e)
    return best.matches(time.perf_counter() - t0)


def _positions(ranges_m, depths_m) -> tuple[np.ndarray, np.ndarray]:
    """(range, depth) of each replica of a (Z, R) record, in its row-major order."""
    z, r = np.meshgrid(np.asarray(depths_m, float), np.asarray(ranges_m, float), indexing="ij")
    return r.ravel(), z.ravel()


class _Best:
    """The running best replica of each of n samples over blocks of replicas."""

    def __init__(self, n: int):
        self.c = np.full(n, -1.0, np.float32)
        self.r, self.z, self.env = np.zeros(n), np.zeros(n), np.full(n, -1, np.int64)
        self.seen = 0

    def update(self, c: np.ndarray, ranges_m, depths_m, env):
        """c (n, M): each sample's correlation with M replicas at ranges_m, depths_m (M,) of env
        (an index, or (M,) indices)."""
        c *= c
        j = c.argmax(axis=1)
        top = c[np.arange(len(c)), j]
        better = top > self.c
        if better.any():
            jb = j[better]
            self.c[better] = top[better]
            self.env[better] = env[jb] if np.ndim(env) else env
            self.r[better], self.z[better] = ranges_m[jb], depths_m[jb]
        self.seen += c.shape[1]

    def matches(self, seconds: float) -> Matches:
        return Matches(self.r, self.z, self.env, 1.0 - self.c.astype(np.float64), seconds, self.seen)


class ReplicaBank:
    """The replica database held as features: every replica's Eqs. 2-4 as a unit-norm float32 row,
    computed once, so a sample's exhaustive search is one matrix-vector product over the bank and an
    argmax (what a one-sample latency is measured on: bench/baselines.py). Memory: 4 F bytes a
    replica (the paper grid's 798.7 M: 323 GB), against `best_matches`, which recomputes the features
    on every pass and holds one record."""

    CHUNK = 1 << 18  # replicas per product: bounds the (samples, chunk) correlations

    def __init__(self, blocks, n_f: int = N_F):
        q, r, z, env = [], [], [], []
        for block in blocks:
            if len(block) == 2:
                continue
            mag, ranges_m, depths_m, e = block
            q.append(unit_rows(features(mag.reshape(-1, mag.shape[-1]), n_f)))
            rr, zz = _positions(ranges_m, depths_m)
            r.append(rr.astype(np.float32)), z.append(zz.astype(np.float32)), env.append(np.full(len(rr), e, np.int32))
        if not q:
            raise ConfigError("replicas", 0, "at least one block of replicas")
        self.q, self.range_m, self.depth_m, self.env = (np.concatenate(a) for a in (q, r, z, env))
        self.n_f = n_f

    @classmethod
    def of_dataset(cls, dataset, n_f: int = N_F) -> "ReplicaBank":
        return cls(((rec.mag, rec.ranges_m, rec.depths_m, rec.env) for rel in dataset.shards()
                    for rec in dataset.read_shard(rel)), n_f)

    def __len__(self) -> int:
        return len(self.q)

    def best(self, mags) -> Matches:
        """The best replica of each sample (magnitudes (N, F) or (F,)): the same answer as best_matches."""
        t0 = time.perf_counter()
        p = unit_rows(features(np.atleast_2d(np.asarray(mags)), self.n_f))
        best = _Best(len(p))
        for i in range(0, len(self.q), self.CHUNK):
            s = slice(i, i + self.CHUNK)
            best.update(p @ self.q[s].T, self.range_m[s], self.depth_m[s], self.env[s])
        return best.matches(time.perf_counter() - t0)


@dataclass(frozen=True)
class Space:
    """What focalization searches: the grid (its axes and the shared fixed fields: the training
    prior), the positions and the frequencies. Nothing of the validation or test environments."""

    grid: EnvironmentGrid
    freqs_hz: np.ndarray
    ranges_m: np.ndarray
    depths_m: np.ndarray

    @classmethod
    def of_config(cls, config) -> "Space":
        return cls(config.grid, config.freqs_hz, config.ranges_m, config.source_depths_m)

    @classmethod
    def of_dataset(cls, info: dict) -> "Space":
        """From a dataset's dataset.json (datagen.dataset.manifest.read_dataset)."""
        prior = info.get("ssp_prior")
        grid = EnvironmentGrid(info["grid_axes"], info["fixed"], prior and ProfilePrior.from_dict(prior, "ssp_prior"))
        return cls(grid, np.asarray(info["freqs_hz"]), np.asarray(info["ranges_m"]), np.asarray(info["source_depths_m"]))

    def bounds(self) -> list[tuple[float, float]]:
        """(lo, hi) of each of PARAMETERS (m, m/s, g/cm3, dB/wavelength): the grid's span, so a
        parameter the grid fixes is held at its value (lo == hi), as the replicas hold it."""
        out = [(float(self.grid.axes[name].min()), float(self.grid.axes[name].max())) for name in ENV_FIELDS]
        return out + [(float(self.ranges_m[0]), float(self.ranges_m[-1])),
                      (float(self.depths_m[0]), float(self.depths_m[-1]))]

    def start(self, matches: Matches, i: int) -> np.ndarray:
        """The search vector of sample i's best exhaustive replica (a start for `focalize`)."""
        params = self.grid.parameters(int(matches.env[i]))
        return np.array([params[n] for n in ENV_FIELDS] + [matches.range_m[i], matches.depth_m[i]])

    def start_ssp(self, matches: Matches, i: int) -> tuple:
        """The water column of sample i's best exhaustive replica: what focalization holds fixed
        (the grid's shared profile, or that replica's own draw where the grid varies profiles)."""
        return self.grid.environment(int(matches.env[i])).ssp


def replica(theta, fixed: dict, freqs_hz, n_f: int = N_F) -> np.ndarray | None:
    """Features (F,) of the field for one parameter vector (PARAMETERS order), or None where the
    vector is no valid waveguide (a source below the water, say)."""
    from datagen.physics.environment import Environment
    from datagen.physics.field import modal_sum
    from datagen.physics.modes import solve
    env_params = dict(zip(ENV_FIELDS, map(float, theta[:len(ENV_FIELDS)])))
    r, z = float(theta[-2]), float(theta[-1])
    if not 0 < z < env_params["water_depth_m"] or r <= 0:
        return None
    env = Environment(**env_params, **fixed)
    return features_frequency_major(modal_sum(solve(env, freqs_hz), [z], [r]), n_f)[0, 0]


@dataclass(frozen=True)
class Focalization:
    params: dict  # PARAMETERS -> value
    phi: float
    evaluations: int
    seconds: float

    @property
    def range_m(self) -> float:
        return self.params["range_m"]

    @property
    def depth_m(self) -> float:
        return self.params["source_depth_m"]


def focalize(mag, space: Space, bounds=None, x0=None, seed: int = 0, popsize: int = 15, maxiter: int = 60,
             tol: float = 0.01, n_f: int = N_F, ssp=None) -> Focalization:
    """Focalized MFP of one sample (magnitudes (F,) at space.freqs_hz): minimize Eq. 14 over PARAMETERS
    within `bounds` (default space.bounds()), starting from x0 (a PARAMETERS vector) if given, with
    the water column `ssp` (default the grid's shared one; Space.start_ssp: the start's own)."""
    from scipy.optimize import differential_evolution
    p = unit_rows(features(np.asarray(mag), n_f))
    if p.shape != (len(space.freqs_hz),):
        raise ConfigError("sample shape", p.shape, f"({len(space.freqs_hz)},): one spectrum at the search's frequencies")
    bounds = space.bounds() if bounds is None else list(bounds)
    fixed, freqs = space.grid.fixed if ssp is None else {**space.grid.fixed, "ssp": ssp}, space.freqs_hz

    def objective(theta):
        q = replica(theta, fixed, freqs, n_f)
        return 1.0 if q is None else float(bartlett(p, q))

    t0 = time.perf_counter()
    if x0 is not None:  # inside by a hair: scipy rescales x0 to [0, 1], and a value at a bound can round outside
        lo, hi = np.array(bounds, float).T
        x0 = np.clip(np.asarray(x0, float), lo + 1e-9 * (hi - lo), hi - 1e-9 * (hi - lo))
    res = differential_evolution(objective, bounds, seed=seed, popsize=popsize, maxiter=maxiter, tol=tol,
                                 x0=x0, polish=True, init="latinhypercube")
    return Focalization(dict(zip(PARAMETERS, map(float, res.x))), float(res.fun), int(res.nfev),
                        time.perf_counter() - t0)
