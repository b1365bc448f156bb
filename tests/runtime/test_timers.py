"""Timeout, Delay and Sleep on carve's simulated clock (100 ms per tick by default)."""

from tests.runtime.trees import trace


def test_timeout_halts_its_running_child_and_fails_when_the_time_is_up() -> None:
    body = '<Timeout msec="250"><A name="a"/></Timeout>'
    # Started at t=0 ms; at t=300 ms (tick 4) the timer has fired: child halted, FAILURE.
    assert trace(body, "a: R", 4) == ["1 RUNNING a:R", "2 RUNNING a:R", "3 RUNNING a:R", "4 FAILURE a:H"]


def test_timeout_lets_a_child_that_finishes_in_time_succeed() -> None:
    body = '<Timeout msec="1000"><A name="a"/></Timeout>'
    assert trace(body, "a: R, S", 2) == ["1 RUNNING a:R", "2 SUCCESS a:S"]


def test_delay_ticks_its_child_only_after_the_delay() -> None:
    body = '<Delay delay_msec="200"><A name="a"/></Delay>'
    assert trace(body, "default: S", 3) == ["1 RUNNING", "2 RUNNING", "3 SUCCESS a:S"]


def test_delay_of_zero_ticks_its_child_after_a_wake_up_pass_under_tick_once() -> None:
    body = '<Delay delay_msec="0"><A name="a"/></Delay>'
    assert trace(body, "default: S", 1) == ["1 SUCCESS / a:S"]


def test_sleep_runs_until_its_time_has_passed() -> None:
    body = '<Sequence><Sleep msec="150"/><A name="a"/></Sequence>'
    assert trace(body, "default: S", 3) == ["1 RUNNING", "2 RUNNING", "3 SUCCESS a:S"]


def test_timers_follow_the_tick_period() -> None:
    body = '<Sequence><Sleep msec="150"/><A name="a"/></Sequence>'
    assert trace(body, "default: S", 2, period_ms=200) == ["1 RUNNING", "2 SUCCESS a:S"]
