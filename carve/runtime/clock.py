"""Clocks for the executor: simulated time (lock-step, deterministic) or wall time.

A late wall clock skips the periods it missed instead of catching up. Tick ``k`` is due
at ``k`` periods after the start, plus the periods skipped so far: a tick that could not
start within one period of its due time runs at once, and the ticks after it keep the
period grid (as ROS 2 timers and Nav2's behavior-tree loop do). Catching up would run
the late ticks back to back, so the tree's ticks (its timers and the skills' duration
bounds count them) would no longer be a period apart, and on a loaded machine it never
ends: a tick that takes most of the period leaves no time to catch up.
"""

from __future__ import annotations

import math
import time
from typing import Callable, Protocol


class Clock(Protocol):
    """Where the executor's time comes from, in [ms] since the run started."""

    def now_ms(self) -> int: ...

    def wait_for_tick(self, tick: int, period_ms: int) -> int:
        """Block until tick ``tick`` (from 0) is due; the number of whole periods skipped
        because it was already late (0: on time)."""
        ...


class SimulatedClock:
    """Time moves on by exactly one period per tick and nobody waits (lock-step)."""

    def __init__(self) -> None:
        self._now_ms = 0

    def now_ms(self) -> int:
        return self._now_ms

    def wait_for_tick(self, tick: int, period_ms: int) -> int:
        self._now_ms = tick * period_ms
        return 0


class WallClock:
    """Real time; sleeps until each tick is due, skips missed periods.

    The run's time starts when tick 0 is waited for, not when the clock is made: what
    the executor does before its first tick (building the engine, connecting to the
    skills) must not make that tick late.
    ``monotonic`` and ``sleep`` (in [s]) are where the time comes from and how it is
    waited for: ``time``'s own by default.
    """

    def __init__(self, monotonic: Callable[[], float] = time.monotonic,
                 sleep: Callable[[float], None] = time.sleep) -> None:
        self._monotonic = monotonic
        self._sleep = sleep
        self._start_s: float | None = None  # monotonic() [s] when tick 0 was due
        self._skipped = 0  # periods skipped so far

    def now_ms(self) -> int:
        if self._start_s is None:
            return 0
        return round((self._monotonic() - self._start_s) * 1000)

    def seconds_until(self, tick: int, period_ms: int) -> float:
        """How long until tick ``tick`` (from 0) is due, in [s] (negative: it is late)."""
        if self._start_s is None:
            return 0.0
        return self._start_s + (tick + self._skipped) * period_ms / 1000 - self._monotonic()

    def wait_for_tick(self, tick: int, period_ms: int) -> int:
        if self._start_s is None:
            self._start_s = self._monotonic() - tick * period_ms / 1000
        wait_s = self.seconds_until(tick, period_ms)
        if wait_s > 0:
            self._sleep(wait_s)
            return 0
        skipped = math.floor(-wait_s * 1000 / period_ms)
        self._skipped += skipped
        return skipped
