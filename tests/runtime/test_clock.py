"""The wall clock's schedule: on time it sleeps to the period grid; late, it skips the
periods it missed instead of running the late ticks back to back."""

from __future__ import annotations

from carve.runtime.clock import WallClock


class FakeTime:
    """A monotonic clock [s] that moves only when slept on or told to."""

    def __init__(self) -> None:
        self.now_s = 100.0
        self.slept: list[float] = []

    def monotonic(self) -> float:
        return self.now_s

    def sleep(self, seconds: float) -> None:
        self.slept.append(round(seconds, 6))
        self.now_s += seconds


def test_an_on_time_tick_sleeps_until_its_period_is_due_and_skips_nothing() -> None:
    fake = FakeTime()
    clock = WallClock(fake.monotonic, fake.sleep)
    assert clock.wait_for_tick(0, 10) == 0
    fake.now_s += 0.004  # the tick took 4 ms
    assert clock.wait_for_tick(1, 10) == 0
    assert fake.slept == [0.006] and clock.now_ms() == 10


def test_a_tick_less_than_a_period_late_runs_at_once_and_counts_no_missed_period() -> None:
    fake = FakeTime()
    clock = WallClock(fake.monotonic, fake.sleep)
    clock.wait_for_tick(0, 10)
    fake.now_s += 0.015  # the tick overran by 5 ms
    assert clock.wait_for_tick(1, 10) == 0
    assert fake.slept == [] and clock.now_ms() == 15


def test_a_tick_that_overran_several_periods_skips_them_and_the_next_ticks_keep_the_period_grid() -> None:
    fake = FakeTime()
    clock = WallClock(fake.monotonic, fake.sleep)
    clock.wait_for_tick(0, 10)
    fake.now_s += 0.035  # tick 0 took 35 ms: the periods due at 10 and 20 ms passed with no tick
    assert clock.wait_for_tick(1, 10) == 2
    assert fake.slept == []
    fake.now_s += 0.001
    assert clock.wait_for_tick(2, 10) == 0  # due at 40 ms, not at 20 ms: no burst of late ticks
    assert fake.slept == [0.004] and clock.now_ms() == 40
    assert clock.wait_for_tick(3, 10) == 0 and clock.now_ms() == 50


def test_the_run_time_starts_at_the_first_tick_so_what_comes_before_it_does_not_make_it_late() -> None:
    fake = FakeTime()
    clock = WallClock(fake.monotonic, fake.sleep)
    fake.now_s += 0.250  # the executor connects to its skills, 25 periods
    assert clock.now_ms() == 0
    assert clock.wait_for_tick(0, 10) == 0 and clock.now_ms() == 0
    fake.now_s += 0.004
    assert clock.wait_for_tick(1, 10) == 0
    assert fake.slept == [0.006] and clock.now_ms() == 10
