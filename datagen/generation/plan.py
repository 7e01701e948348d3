"""What a generation job writes, decided before any work: settings, range blocks, shard groups, sizes.

The `generate:` section of a config (all keys optional)::

    generate:
      seed: 0                    # shuffles environments into shards; seeds the evaluation noise and spectrum
      envs_per_shard: 512        # environments per shard group (one tar per range block per group)
      snr_db: [5, 10, 15, 20]    # SNR evaluation sets (Eq. 13), dB
      noise_realizations: 1      # noisy copies per SNR evaluation set

Each shard group is a seeded random subset of the environments (the groups partition the grid), so
any subset of shards is a uniform sample of it. Group g writes train/b{block}/{g:05d}.tar for every
range block, records in the group's random order.

`python -m datagen plan --config configs/paper.yaml` prints the plan without generating anything.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields

import numpy as np

from datagen.common.errors import ConfigError
from datagen.dataset.format import (
    FORMAT,
    archive_bytes,
    member_size,
    range_blocks,
    record_members,
)
from datagen.generation.evalsets import eval_sets
from datagen.generation.provenance import engine, engine_id
from datagen.problem.features import N_F
from datagen.problem.labels import in_interval

#: Core-milliseconds per environment, as bench/replicas.py (the engine alone) and bench/generate.py
#: (through Ray, with shard writing) last measured them (bench/results/*.json; tests/test_plan.py
#: keeps these equal to those files). `plan` prints from them and runs nothing; --ms-per-env takes
#: a figure measured on the machine at hand instead.
ENGINE_MS_PER_ENV = 5.07  # the last run, on a 2-core Zen 3 EPYC (bench/results/replicas.json names the CPU)
RAY_CORE_MS_PER_ENV = 7.11
RAY_ENGINE_MS_PER_ENV = 3.415  # the engine's share of it, measured in the same run (bench/generate.py)
#: the engine's time on a drawn profile over its time on the same seabed in isovelocity water (the
#: profile arm of bench/replicas.py: a varying column takes Magnus sublayers where isovelocity takes one)
PROFILE_COST = 1.91
PAPER_SAMPLES = (2e8, 8e8)  # training samples per model, Sec. III C


@dataclass(frozen=True)
class Settings:
    seed: int = 0
    envs_per_shard: int = 512
    snr_db: tuple[float, ...] = (5.0, 10.0, 15.0, 20.0)
    noise_realizations: int = 1

    @classmethod
    def from_config(cls, raw: dict) -> "Settings":
        allowed = [f.name for f in fields(cls)]
        for k in raw:
            if k not in allowed:
                raise ConfigError(f"generate.{k}", "unknown key", f"one of {allowed}")
        s = {**{f.name: f.default for f in fields(cls)}, **raw}
        for name, lo in (("seed", 0), ("envs_per_shard", 1), ("noise_realizations", 1)):
            v = s[name]
            if isinstance(v, bool) or not isinstance(v, int) or v < lo:
                raise ConfigError(f"generate.{name}", v, f"an integer >= {lo}")
        snr = s["snr_db"]
        if not isinstance(snr, (list, tuple)) or not all(
                isinstance(v, (int, float)) and not isinstance(v, bool) and -50 <= v <= 100 for v in snr) \
                or len(set(snr)) != len(snr):
            raise ConfigError("generate.snr_db", snr, "a list of distinct SNRs in [-50, 100] dB")
        return cls(seed=s["seed"], envs_per_shard=s["envs_per_shard"],
                   snr_db=tuple(float(v) for v in snr), noise_realizations=s["noise_realizations"])


@dataclass(frozen=True, eq=False)
class Plan:
    config: object  # datagen.problem.grids.Config
    settings: Settings
    blocks: tuple[tuple[int, int], ...]  # (start, stop) range indices
    groups: tuple[np.ndarray, ...]  # environment indices of each shard group, in write order

    @property
    def n_envs(self) -> int:
        return len(self.config.grid)

    @staticmethod
    def shard_path(group: int, block: int) -> str:
        return f"train/b{block}/{group:05d}.tar"

    def block_ranges_m(self, block: int) -> np.ndarray:
        start, stop = self.blocks[block]
        return self.config.ranges_m[start:stop]

    def model_blocks(self, spec) -> tuple[int, ...]:
        """The blocks a model reads: its interval is exactly their union (see shards.range_blocks)."""
        return tuple(b for b in range(len(self.blocks)) if in_interval(spec, self.block_ranges_m(b)).all())

    def samples(self, spec) -> int:
        """Training samples a model sees: environments x depths x ranges in its interval."""
        n_ranges = sum(len(self.block_ranges_m(b)) for b in self.model_blocks(spec))
        return self.n_envs * len(self.config.source_depths_m) * n_ranges

    def header(self, env: int, block: int) -> dict:
        """The JSON header of a training record: its labels and provenance."""
        return {"env": int(env), "block": block, "engine": engine_id(), "params": self.config.grid.parameters(int(env)),
                "depths_m": self.config.source_depths_m.tolist(), "ranges_m": self.block_ranges_m(block).tolist()}

    def record_sizes(self, block: int) -> list[int]:
        """Sizes of the tar members of one training record of this block (header of environment 0)."""
        z, r, f = len(self.config.source_depths_m), len(self.block_ranges_m(block)), len(self.config.freqs_hz)
        members = record_members(np.zeros((z, r, f), np.float16), np.zeros((z, r), np.float32), self.header(0, block))
        return [member_size(b) for b in members.values()]

    def shard_bytes(self, group: int, block: int) -> int:
        return archive_bytes(self.record_sizes(block) * len(self.groups[group]))

    def dataset_info(self) -> dict:
        """dataset.json: what a reader needs without the config."""
        c = self.config
        return {
            "format": FORMAT, "engine": engine(), "config": str(c.path), "n_environments": self.n_envs,
            "settings": asdict(self.settings), "groups": len(self.groups),
            "freqs_hz": c.freqs_hz.tolist(), "source_depths_m": c.source_depths_m.tolist(),
            "ranges_m": c.ranges_m.tolist(), "blocks": [list(b) for b in self.blocks],
            "models": [{**m.to_dict(), "blocks": list(self.model_blocks(m))} for m in c.models],
            "grid_axes": {k: v.tolist() for k, v in c.grid.axes.items()},
            # the shared water column and the evaluation environments: a resume must not mix physics
            "fixed": {k: ([list(p) for p in v] if k == "ssp" else v) for k, v in c.grid.fixed.items()},
            # a drawn profile per environment: the prior and its seed make every draw again
            **({"ssp_prior": c.grid.profiles.to_dict()} if c.grid.profiles else {}),
            "eval_environments": {"validation": c.validation.to_dict(),
                                  **{name: e.to_dict() for name, e in c.test_cases.items()}},
            "eval_sets": [s.layout(len(c.freqs_hz)) for s in eval_sets(c, self.settings)],
        }


def make_plan(config) -> Plan:
    """Check the generate settings and lay out the job; no work, nothing written."""
    settings = Settings.from_config(config.generate)
    f = config.freqs_hz
    if len(f) < N_F:  # Eq. 4 needs one whole segment of n_f frequencies
        raise ConfigError("positions.freqs_hz", [float(f[0]), float(f[-1]), len(f)],
                          f"a band of at least n_f = {N_F} frequencies, so that Eq. 4 can segment it")
    n = len(config.grid)
    order = np.random.default_rng(settings.seed).permutation(n)
    groups = tuple(np.array_split(order, math.ceil(n / settings.envs_per_shard)))
    return Plan(config, settings, range_blocks(config.ranges_m, config.models), groups)


#: what the plan assumes a store takes (writes, all nodes together) where --store-gbps is not given:
#: one 10 Gbit/s NIC, what a single node reaches to a bucket or an NFS server
STORE_GBPS = 10.0


def report(plan: Plan, ms_per_env: float | None = None, concurrency: int | None = None,
           store_gbps: float | None = None) -> str:
    """What the plan takes; core-hours at ms_per_env, or at the last benchmark's figures; the write
    bandwidth at `concurrency` workers and the concurrency a store of `store_gbps` keeps busy."""
    c = plan.config
    blocks = [plan.block_ranges_m(b) for b in range(len(plan.blocks))]
    lines = [f"config        {c.path}",
             f"environments  {plan.n_envs:,}",
             f"positions     {len(c.source_depths_m)} depths x {len(c.ranges_m)} ranges "
             f"x {len(c.freqs_hz)} frequencies",
             "range blocks  " + ", ".join(f"[{r[0] / 1e3:g}, {r[-1] / 1e3:g}] km" for r in blocks),
             "samples per model (paper: 2e8 to 8e8):"]
    for m in c.models:
        n = plan.samples(m)
        flag = "" if PAPER_SAMPLES[0] <= n <= PAPER_SAMPLES[1] else "   (outside the paper's span)"
        interval = f"[{m.interval_m[0] / 1e3:g}, {m.interval_m[1] / 1e3:g}] km"
        lines.append(f"  {m.name:<16} {interval:<12} {n:>14,}  {n:.2e}{flag}")
    shard_bytes = [plan.shard_bytes(g, b) for g in range(len(plan.groups)) for b in range(len(plan.blocks))]
    total = sum(shard_bytes)
    n_samples = plan.n_envs * len(c.source_depths_m) * len(c.ranges_m)
    lines += [f"shards        {len(shard_bytes):,} ({len(plan.groups):,} groups of <= {plan.settings.envs_per_shard} "
              f"environments x {len(plan.blocks)} blocks), "
              f"{min(shard_bytes) / 1e6:.1f} to {max(shard_bytes) / 1e6:.1f} MB each",
              f"bytes on disk {total / 1e9:,.2f} GB for {n_samples:,} samples: "
              f"{total / n_samples:.1f} bytes per sample"]
    cost = 1.0
    if c.grid.profiles is not None:
        cost = PROFILE_COST
        spans = ", ".join(f"{k} {lo:g} to {hi:g}" for k, (lo, hi) in c.grid.profiles.spans.items())
        lines.append(f"profiles      one drawn per environment (thermocline family, seed {c.grid.profiles.seed}: {spans}); "
                     f"the engine takes {PROFILE_COST:g}x its isovelocity time on them (bench/replicas.py, "
                     f"profile arm), counted below")
    if ms_per_env is not None:
        lines.append(f"core-hours    {plan.n_envs * ms_per_env / 3.6e6:,.2f} at {ms_per_env:g} core-ms per environment (--ms-per-env)")
        ray_ms = ms_per_env
    else:
        engine_ms = ENGINE_MS_PER_ENV * cost
        ray_ms = RAY_CORE_MS_PER_ENV + (cost - 1) * RAY_ENGINE_MS_PER_ENV  # the engine's share grows, Ray's and the writer's stay
        lines += [f"core-hours    {plan.n_envs * engine_ms / 3.6e6:,.2f} for the engine at {engine_ms:.2f} ms "
                  f"per environment (bench/replicas.py)",
                  f"              {plan.n_envs * ray_ms / 3.6e6:,.2f} end to end through Ray with shard writing, "
                  f"at {ray_ms:.2f} core-ms per environment (bench/generate.py)"]
    lines += storage_lines(total / plan.n_envs, ray_ms, concurrency, store_gbps)
    return "\n".join(lines)


def storage_lines(bytes_per_env: float, ms_per_env: float, concurrency: int | None, store_gbps: float | None) -> list[str]:
    """The write bandwidth the job needs into its store, and the concurrency a store keeps busy."""
    from datagen.generation.generate import CONCURRENCY
    per_worker = bytes_per_env / (ms_per_env / 1e3)  # bytes/s one busy worker writes
    n = concurrency or CONCURRENCY
    gbps = store_gbps or STORE_GBPS
    keeps_busy = max(1, int(gbps * 1.25e8 // per_worker))
    said = "--store-gbps" if store_gbps else "assumed: one NIC; --store-gbps"
    return [f"storage       {bytes_per_env / 1e6:.2f} MB per environment = {per_worker / 1e6:,.0f} MB/s per busy worker; "
            f"{n * per_worker * 8 / 1e9:,.1f} Gbit/s at --concurrency {n}; a {gbps:g} Gbit/s store ({said}) keeps "
            f"--concurrency {keeps_busy} busy"]


