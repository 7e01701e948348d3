"""The physics checks' figures, recorded: what tests/test_oracle.py, tests/test_modes.py and
tests/test_track.py bound, measured by the same functions (tests/physics_checks.py) and written to
bench/results/physics_checks.json, from which docs/concepts/physics.md renders its check tables.

    python bench/physics_checks.py     # about a minute on a 2-core EPYC, most of it pykrak's numba compile

- the engine against pykrak 3.0.1 run converged (KRAKEN's model; GPL-3, an oracle here only):
  mode counts, k and TL over 128 environments, and the oracle's own 160 against 320 points per wavelength;
- against a closed-form three-medium dispersion relation (lossless isovelocity Table 2 seabeds);
- against its own solve with 4x the Magnus sublayers (the tests' refracting columns) and with 16x
  (drawn profiles of configs/paper-ssp.yaml, the whole band);
- the adiabatic track: a range-independent track against today's field, one point written out by
  hand, the node rule against nodes 4x as dense, and the node spacing's convergence.
"""
from __future__ import annotations

import importlib.metadata
import json
import sys
import time
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))
import physics_checks as pc  # noqa: E402  (tests/physics_checks.py: the tests' own measurements)
from machine import cpu_model, git  # noqa: E402  (bench/machine.py)

from datagen.generation.provenance import engine_id  # noqa: E402
from datagen.problem.grids import FREQS_HZ  # noqa: E402

#: drawn profiles of configs/paper-ssp.yaml for the 16x sublayer check, and their seed
DRAWN_PROFILES, DRAWN_SEED = 20, 7


def step(what: str, t0: float) -> None:
    print(f"physics_checks: {what} ({time.perf_counter() - t0:.0f} s)", flush=True)


def kraken() -> dict:
    t0 = time.perf_counter()
    envs = pc.oracle_environments()
    comparison = pc.against_oracle(envs)[0]  # its times are no benchmark: bench/replicas.py times the two codes
    modes, mode_failures = pc.mode_agreement(comparison)
    tl, tl_failures = pc.tl_agreement(comparison)
    kinds = {"random": sum(n.startswith("random") for n in envs), "drawn": sum(n.startswith("ssp-prior-") for n in envs),
             "baseline": int("baseline" in envs)}
    kinds["other_ssp"] = len(envs) - sum(kinds.values())
    out = {"pykrak": importlib.metadata.version("pykrak"), "environments": kinds,
           "mode_freqs_hz": [*pc.MODE_FREQS_HZ, "one random"], "modes": modes, "tl": tl,
           "failures": mode_failures + tl_failures, "oracle_160_vs_320_max_rel_k": pc.oracle_convergence(envs)}
    step(f"pykrak: {modes['modes']:,} modes over {modes['environments']} environments, max |dk|/|k| "
         f"{modes['max_rel_k']:.2e}, |dTL| p99 {tl['p99_db']:.4f} dB, {len(out['failures'])} failures", t0)
    return out


def dispersion() -> dict:
    t0 = time.perf_counter()
    rows = [r for env in pc.dispersion_environments() for r in pc.dispersion_agreement(env)]
    out = {"environments": len(rows) // len(pc.DISPERSION_FREQS_HZ), "freqs_hz": pc.DISPERSION_FREQS_HZ.tolist(),
           "counts": len(rows), "counts_equal": sum(c == ref for c, ref, _, _ in rows),
           "modes": sum(c for c, _, _, _ in rows),
           "max_rel_k": float(np.nanmax([rel for _, _, rel, _ in rows])),  # over the counts that agree
           "all_real": all(real for _, _, _, real in rows), "rel_k_bound": pc.DISPERSION_K_RTOL}
    step(f"dispersion relation: {out['counts_equal']}/{out['counts']} counts equal, max |dk|/k {out['max_rel_k']:.1e}", t0)
    return out


def sublayers() -> dict:
    t0 = time.perf_counter()
    gradient = np.concatenate([pc.sublayer_refinement(env, 4) for env in pc.GRADIENT_ENVS.values()])
    drawn = np.concatenate([pc.sublayer_refinement(env, 16, FREQS_HZ)
                            for env in pc.prior_environments(DRAWN_PROFILES, DRAWN_SEED).values()])
    out = {"per_wavelength": pc.modes.MAGNUS_PER_WAVELENGTH,
           "gradient_4x": {"columns": list(pc.GRADIENT_ENVS), "freqs_hz": pc.SUBLAYER_FREQS_HZ.tolist(),
                           "modes": int(gradient.size), "max_rel_k": float(gradient.max()), "rel_k_bound": pc.SUBLAYER_4X_RTOL},
           "drawn_16x": {"profiles": DRAWN_PROFILES, "seed": DRAWN_SEED, "freqs": int(FREQS_HZ.size),
                         "modes": int(drawn.size), "max_rel_k": float(drawn.max()), "median_rel_k": float(np.median(drawn))}}
    step(f"sublayers: 4x {out['gradient_4x']['max_rel_k']:.1e}, 16x on drawn profiles {out['drawn_16x']['max_rel_k']:.1e}", t0)
    return out


def track() -> dict:
    t0 = time.perf_counter()
    out = {"freqs": int(pc.TRACK_FREQS_HZ.size), "depths": int(pc.TRACK_DEPTHS_M.size), "ranges": int(pc.TRACK_RANGES_M.size),
           "uniform": [{"nodes": len(n), "max_relative_difference": pc.uniform_track_difference(n)}
                       for n in ((0.0,), (0.0, 3000.0, 3100.0, 15000.0))],
           "hand_written_relative_difference": pc.hand_written_difference(),
           "wedge_m": list(pc.RULE_WEDGE), "node_rule": pc.node_rule(),
           "convergence_reference_m": pc.CONVERGENCE_REFERENCE_M, "convergence": pc.node_convergence(),
           "bounds": {"uniform_relative": pc.UNIFORM_TRACK_RTOL, "hand_written_relative": pc.HAND_WRITTEN_RTOL,
                      "node_rule_relative": pc.NODE_RULE_RTOL, "node_rule_p99_db": pc.NODE_RULE_P99_DB}}
    step(f"track: node rule {out['node_rule']['relative_difference']:.1e}", t0)
    return out


def main() -> int:
    out = ROOT / "bench" / "results" / "physics_checks.json"
    result = {"date": datetime.now(timezone.utc).isoformat(timespec="seconds"), "cpu": cpu_model(),
              "commit": git("rev-parse", "--short", "HEAD"), "engine": engine_id(),
              "kraken": kraken(), "dispersion": dispersion(), "sublayers": sublayers(), "track": track()}
    tmp = out.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(result, indent=1) + "\n")
    tmp.replace(out)
    print(f"wrote {out}")
    return 1 if result["kraken"]["failures"] else 0


if __name__ == "__main__":
    raise SystemExit(main())
