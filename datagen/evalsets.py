"""Evaluation sets of Sec. III D, written by the generation job next to the training shards.

    DIR/eval/validation.tar        Table 2 validation environment, all 30 depths x 191 ranges
    DIR/eval/case1.tar .. case4    Table 4 environments at the test positions below
    DIR/eval/case3-spectrum.tar    case 3 with the source spectrum of Sec. III D 3
    DIR/eval/case3-snr{X}.tar      case 3 with complex Gaussian noise at SNR X dB (Sec. III D 4, Eq. 16)

Test positions (Sec. III D 2), one record each:
    step1        1-20 km every 0.2 km at 12 m (Fig. 7)
    step2-range  4-11 km every 0.1 km at 12 m (Fig. 8 a-d)
    step2-depth  6, 8 and 10 km at every source depth (Fig. 8 e-h)

Records use the training layout (datagen.shards) and keep the clean complex pressure p (p.npy), so
evaluation can derive other shaped or noisy variants; mag.npy holds the observed magnitudes
|S(f) p + noise| (scaled to unit 2-norm per sample) and the set stores S (spectrum.npy) and the
noise (noise.npy) it used.

Source spectrum (Sec. III D 3): |S(f)| = 2 + sin(2 pi f / 90 Hz) + u_f, u_f uniform in (0, 1), one
draw per frequency, seeded by the generate seed.

Noise (Eq. 16): SNR = 10 log10(||p||_2^2 / sigma^2) with p over the F frequencies. We read sigma^2
as the noise power over the whole band, the same normalization as the signal: each frequency gets
circular complex Gaussian noise of variance sigma^2 / F, so SNR is also the ratio of the mean
signal power per frequency to the noise variance per frequency. (Read as a per-frequency variance,
SNR would be 10 log10(F) = 20 dB lower per frequency.) sigma^2 is set per sample, i.e. per source
position, as the paper does. Because the noise is circular, `observe` works as well on magnitudes
|p| (zero phase) as on complex p: training can draw it on the stored magnitudes.
"""
from __future__ import annotations

import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .shards import ShardWriter, record_members, unit_spectra

TEST_DEPTH_M = 12.0
#: part -> (source depths in m or None for all of the config's, ranges in m)
TEST_POSITIONS = {
    "step1": ((TEST_DEPTH_M,), np.round(np.arange(10, 201, 2) * 100.0, 6)),
    "step2-range": ((TEST_DEPTH_M,), np.round(np.arange(40, 111) * 100.0, 6)),
    "step2-depth": (None, (6000.0, 8000.0, 10000.0)),
}
SNR_CASE = SPECTRUM_CASE = "case3"
NOISE_CONVENTION = "sigma^2 of Eq. 16 is the noise power over the band: variance sigma^2/F per frequency"


@dataclass(frozen=True)
class Part:
    name: str
    depths_m: tuple[float, ...]
    ranges_m: tuple[float, ...]


@dataclass(frozen=True, eq=False)
class EvalSet:
    name: str
    env_name: str
    env: object  # datagen.environment.Environment
    parts: tuple[Part, ...]
    seed: int
    spectrum: bool = False
    snr_db: float | None = None
    realizations: int = 1

    @property
    def path(self) -> str:
        return f"eval/{self.name}.tar"

    def rng(self, *keys) -> np.random.Generator:
        return np.random.default_rng([self.seed, zlib.crc32(self.name.encode()), *keys])


def eval_sets(config, settings) -> list[EvalSet]:
    """The evaluation sets of a config, in the order they are written."""
    test_parts = tuple(Part(name, tuple(config.source_depths_m) if depths is None else depths, tuple(ranges))
                       for name, (depths, ranges) in TEST_POSITIONS.items())
    sets = [EvalSet("validation", "validation", config.validation,
                    (Part("grid", tuple(config.source_depths_m), tuple(config.ranges_m)),), settings.seed)]
    sets += [EvalSet(name, name, env, test_parts, settings.seed) for name, env in config.test_cases.items()]
    if SPECTRUM_CASE in config.test_cases:
        sets.append(EvalSet(f"{SPECTRUM_CASE}-spectrum", SPECTRUM_CASE, config.test_cases[SPECTRUM_CASE],
                            test_parts, settings.seed, spectrum=True))
    if SNR_CASE in config.test_cases:
        sets += [EvalSet(f"{SNR_CASE}-snr{snr:g}".replace(".", "p"), SNR_CASE, config.test_cases[SNR_CASE],
                         test_parts, settings.seed, snr_db=snr, realizations=settings.noise_realizations)
                 for snr in settings.snr_db]
    return sets


def source_spectrum(freqs_hz, rng: np.random.Generator) -> np.ndarray:
    """|S(f)| of Sec. III D 3 (float32)."""
    f = np.asarray(freqs_hz, float)
    return (2 + np.sin(2 * np.pi * f / 90.0) + rng.uniform(0, 1, f.shape)).astype(np.float32)


def noise(p, snr_db: float, rng: np.random.Generator) -> np.ndarray:
    """Circular complex Gaussian noise (complex64, shaped like p, frequency last) at SNR snr_db per
    sample, in the reading of Eq. 16 given in the module docstring."""
    p = np.asarray(p)
    power = np.sum(np.abs(p.astype(np.complex128)) ** 2, axis=-1, keepdims=True)
    std = np.sqrt(power / 10 ** (snr_db / 10) / p.shape[-1] / 2)  # per real component
    return (std * (rng.standard_normal(p.shape) + 1j * rng.standard_normal(p.shape))).astype(np.complex64)


def write_set(es: EvalSet, freqs_hz, root) -> dict:
    """Compute and write one evaluation set; returns its manifest row."""
    from .field import pressure
    spectrum = source_spectrum(freqs_hz, es.rng(0)) if es.spectrum else None
    with ShardWriter(Path(root) / es.path) as w:
        for i, part in enumerate(es.parts):
            p = pressure(es.env, freqs_hz, part.depths_m, part.ranges_m).transpose(1, 2, 0)  # (Z, R, F)
            for k in range(es.realizations if es.snr_db is not None else 1):
                extra = {"p": p}
                observed = p
                if spectrum is not None:
                    observed = observed * spectrum
                    extra["spectrum"] = spectrum
                if es.snr_db is not None:
                    extra["noise"] = noise(observed, es.snr_db, es.rng(1, i, k))
                    observed = observed + extra["noise"]
                mag, norm = unit_spectra(np.abs(observed))
                header = {"set": es.name, "part": part.name, "env_name": es.env_name, "environment": es.env.to_dict(),
                          "depths_m": list(part.depths_m), "ranges_m": list(part.ranges_m),
                          "freqs_hz": np.asarray(freqs_hz).tolist(), "seed": es.seed, "spectrum": spectrum is not None,
                          "snr_db": es.snr_db, "realization": k, "noise_convention": NOISE_CONVENTION}
                key = f"{part.name}-r{k}" if es.snr_db is not None else part.name
                w.add(key, record_members(mag, norm, header, **extra), samples=mag.shape[0] * mag.shape[1])
    info = w.info
    return {"path": es.path, "kind": "eval", "group": -1, "block": -1, "records": info.records,
            "samples": info.samples, "bytes": info.bytes, "sha256": info.sha256, "envs": []}

