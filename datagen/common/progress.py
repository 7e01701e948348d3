"""Progress lines at a readable rate: every long loop of the project prints count, rate and ETA,
at most once every few seconds and always at the end (the main job's screen stays a screen)."""
from __future__ import annotations

import time
from collections import deque

RATE_WINDOW_S = 120.0  # `Throttle.rate` looks back this far


class Throttle:
    """`due(final)` is True at most once every `seconds` (the first call included), and whenever
    final is True; `elapsed` is the time since the throttle was made; `rate(count)` the pace of a
    count that was `start` when it was made."""

    def __init__(self, seconds: float = 5.0, start: float = 0):
        self.seconds = seconds
        self.t0 = time.monotonic()
        self._last = None
        self._marks = deque([(self.t0, start)])

    def rate(self, count: float) -> float:
        """count's growth per second over about the last RATE_WINDOW_S (since the throttle was made,
        while it is younger): a pause, or a stretch slower or faster than the rest, shows in the rate
        and the ETA within minutes, where the average since the start would carry it to the end."""
        now = time.monotonic()
        self._marks.append((now, count))
        while len(self._marks) > 1 and now - self._marks[1][0] >= RATE_WINDOW_S:  # the oldest mark kept a window old
            self._marks.popleft()
        t, c = self._marks[0]
        return (count - c) / max(now - t, 1e-9)

    @property
    def elapsed(self) -> float:
        return time.monotonic() - self.t0

    def due(self, final: bool = False) -> bool:
        now = time.monotonic()
        if final or self._last is None or now - self._last >= self.seconds:
            self._last = now
            return True
        return False
