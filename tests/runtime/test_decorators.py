"""Decorators (SEMANTICS.md, "Decorators")."""

from tests.runtime.trees import trace


def test_inverter_swaps_success_and_failure_and_passes_running_through() -> None:
    body = '<Sequence><Inverter><A name="a"/></Inverter><Inverter><A name="b"/></Inverter></Sequence>'
    assert trace(body, "a: F\nb: R, S", 2) == ["1 RUNNING a:F b:R", "2 FAILURE b:S"]


def test_force_success_and_force_failure_override_any_completed_result() -> None:
    body = '<Sequence><ForceSuccess><A name="a"/></ForceSuccess><ForceFailure><A name="b"/></ForceFailure></Sequence>'
    assert trace(body, "a: F\nb: S", 1) == ["1 FAILURE a:F b:S"]


def test_repeat_runs_one_cycle_per_pass_under_tick_once() -> None:
    body = '<Repeat num_cycles="3"><A name="a"/></Repeat>'
    assert trace(body, "default: S", 1) == ["1 SUCCESS a:S / a:S / a:S"]


def test_repeat_runs_one_cycle_per_tick_under_tick_exactly_once() -> None:
    body = '<Repeat num_cycles="3"><A name="a"/></Repeat>'
    assert trace(body, "default: S", 3, "exactly") == ["1 RUNNING a:S", "2 RUNNING a:S", "3 SUCCESS a:S"]


def test_repeat_of_zero_cycles_succeeds_without_ticking_its_child() -> None:
    assert trace('<Repeat num_cycles="0"><A name="a"/></Repeat>', "default: S", 1) == ["1 SUCCESS"]


def test_repeat_fails_and_resets_its_count_when_the_child_fails() -> None:
    body = '<Repeat num_cycles="2"><A name="a"/></Repeat>'
    assert trace(body, "a: S, F, S, S", 3, "exactly") == ["1 RUNNING a:S", "2 FAILURE a:F", "3 RUNNING a:S"]


def test_retry_retries_in_the_same_pass_when_the_child_was_running() -> None:
    body = '<RetryUntilSuccessful num_attempts="3"><A name="a"/></RetryUntilSuccessful>'
    assert trace(body, "a: R, F, S", 2) == ["1 RUNNING a:R", "2 SUCCESS a:F a:S"]


def test_retry_yields_between_attempts_that_fail_synchronously() -> None:
    body = '<RetryUntilSuccessful num_attempts="3"><A name="a"/></RetryUntilSuccessful>'
    assert trace(body, "a: F, F, F", 1) == ["1 FAILURE a:F / a:F / a:F"]


def test_retry_of_zero_attempts_fails_without_ticking_its_child() -> None:
    body = '<RetryUntilSuccessful num_attempts="0"><A name="a"/></RetryUntilSuccessful>'
    assert trace(body, "default: S", 1) == ["1 FAILURE"]


def test_misspelled_v3_retry_name_loads_as_retry_until_successful() -> None:
    body = '<RetryUntilSuccesful num_attempts="2"><A name="a"/></RetryUntilSuccesful>'
    assert trace(body, "a: F, S", 1) == ["1 SUCCESS a:F / a:S"]


def test_keep_running_until_failure_turns_success_into_running() -> None:
    body = '<KeepRunningUntilFailure><A name="a"/></KeepRunningUntilFailure>'
    assert trace(body, "a: S, S, F", 3) == ["1 RUNNING a:S", "2 RUNNING a:S", "3 FAILURE a:F"]


def test_run_once_never_ticks_its_child_again_and_then_skips() -> None:
    body = '<Sequence><RunOnce><A name="a"/></RunOnce><A name="b"/></Sequence>'
    assert trace(body, "default: S", 2) == ["1 SUCCESS a:S b:S", "2 SUCCESS b:S"]


def test_run_once_with_then_skip_false_returns_its_stored_status_forever() -> None:
    body = '<RunOnce then_skip="false"><A name="a"/></RunOnce>'
    assert trace(body, "a: F, S", 2) == ["1 FAILURE a:F", "2 FAILURE"]


def test_run_once_is_not_reset_by_a_halt_of_the_tree() -> None:
    body = '<Sequence><RunOnce then_skip="false"><A name="a"/></RunOnce><A name="b"/></Sequence>'
    assert trace(body, "a: S\nb: R\n@halt 1", 2) == ["1 RUNNING a:S b:R", "HALT b:H", "2 RUNNING b:R"]


def test_precondition_evaluates_its_script_only_while_the_child_is_not_running() -> None:
    body = '<Precondition if="go" else="FAILURE"><A name="a"/></Precondition>'
    script = "@set 1 go = bool:true\n@set 2 go = bool:false\n@set 4 go = bool:false\na: R, S, S"
    assert trace(body, script, 3) == ["1 RUNNING a:R", "2 SUCCESS a:S", "3 FAILURE"]


def test_precondition_returns_its_else_status_when_the_script_is_false() -> None:
    body = '<Precondition if="false" else="SKIPPED"><A name="a"/></Precondition>'
    assert trace(f"<Sequence>{body}<A name='b'/></Sequence>", "default: S", 1) == ["1 SUCCESS b:S"]


def test_repeat_forever_over_a_synchronous_child_is_reported_instead_of_hanging() -> None:
    import pytest

    from carve.runtime.machine import EndlessTick

    with pytest.raises(EndlessTick, match="this tick does not return: tickOnce re-ticked the tree 10000 times"):
        trace('<Repeat num_cycles="-1"><A name="a"/></Repeat>', "default: S", 1)


def test_repeat_forever_advances_one_cycle_per_tick_under_tick_exactly_once() -> None:
    body = '<Repeat num_cycles="-1"><A name="a"/></Repeat>'
    assert trace(body, "default: S", 2, "exactly") == ["1 RUNNING a:S", "2 RUNNING a:S"]
