"""The replica job of one environment: the engine's |p| at every position, in the stored form."""
from __future__ import annotations

import numpy as np

from datagen.dataset.format import unit_spectra


def replica(env, freqs_hz, source_depths_m, ranges_m) -> tuple[np.ndarray, np.ndarray]:
    """The replica job of one environment: modes, |p| at every (depth, range), `unit_spectra`."""
    from datagen.physics.field import (
        magnitudes_from_modes,  # looked up per call (tests replace the engine)
    )
    from datagen.physics.modes import solve

    return unit_spectra(magnitudes_from_modes(solve(env, freqs_hz), source_depths_m, ranges_m))
