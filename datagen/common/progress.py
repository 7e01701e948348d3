"""Progress lines at a readable rate: every long loop of the project prints count, rate and ETA,
at most once every few seconds and always at the end (the main job's screen stays a screen)."""
from __future__ import annotations

import time


class Throttle:
    """`due(final)` is True at most once every `seconds` (the first call included), and whenever
    final is True; `elapsed` is the time since the throttle was made."""

    def __init__(self, seconds: float = 5.0):
        self.seconds = seconds
        self.t0 = time.monotonic()
        self._last = None

    @property
    def elapsed(self) -> float:
        return time.monotonic() - self.t0

    def due(self, final: bool = False) -> bool:
        now = time.monotonic()
        if final or self._last is None or now - self._last >= self.seconds:
            self._last = now
            return True
        return False
