"""Clocks for the executor: simulated time (lock-step, deterministic) or wall time."""

from __future__ import annotations

import time
from typing import Protocol


class Clock(Protocol):
    """Where the executor's time comes from, in [ms] since the run started."""

    def now_ms(self) -> int: ...

    def wait_for_tick(self, tick: int, period_ms: int) -> bool:
        """Block until tick ``tick`` (from 0) is due; False when it is already late."""
        ...


class SimulatedClock:
    """Time moves on by exactly one period per tick and nobody waits (lock-step)."""

    def __init__(self) -> None:
        self._now_ms = 0

    def now_ms(self) -> int:
        return self._now_ms

    def wait_for_tick(self, tick: int, period_ms: int) -> bool:
        self._now_ms = tick * period_ms
        return True


class WallClock:
    """Real time from ``time.monotonic``; sleeps until each tick is due."""

    def __init__(self) -> None:
        self._start_s = time.monotonic()

    def now_ms(self) -> int:
        return int((time.monotonic() - self._start_s) * 1000)

    def seconds_until(self, tick: int, period_ms: int) -> float:
        """How long until tick ``tick`` (from 0) is due, in [s] (negative: it is late)."""
        return self._start_s + tick * period_ms / 1000 - time.monotonic()

    def wait_for_tick(self, tick: int, period_ms: int) -> bool:
        due_s = self._start_s + tick * period_ms / 1000
        late_s = time.monotonic() - due_s
        if late_s > period_ms / 1000:
            return False  # a whole period behind: this tick was missed
        if late_s < 0:
            time.sleep(-late_s)
        return True
