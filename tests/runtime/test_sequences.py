"""Sequence and Fallback semantics (SEMANTICS.md, "Control nodes")."""

from tests.runtime.trees import trace


def test_sequence_resumes_at_the_running_child_without_reticking_earlier_ones() -> None:
    body = '<Sequence><A name="a"/><A name="b"/><A name="c"/></Sequence>'
    assert trace(body, "b: R, S\ndefault: S", 2) == [
        "1 RUNNING a:S b:R",
        "2 SUCCESS b:S c:S",
    ]


def test_sequence_failure_resets_the_index_to_the_first_child() -> None:
    body = '<Sequence><A name="a"/><A name="b"/></Sequence>'
    assert trace(body, "b: F, S\ndefault: S", 2) == [
        "1 FAILURE a:S b:F",
        "2 SUCCESS a:S b:S",
    ]


def test_memory_sequence_retries_the_failed_child_on_the_next_tick() -> None:
    body = '<SequenceWithMemory><A name="a"/><A name="b"/></SequenceWithMemory>'
    assert trace(body, "b: F, S\ndefault: S", 3, "exactly") == [
        "1 RUNNING a:S",
        "2 FAILURE b:F",
        "3 SUCCESS b:S",
    ]


def test_memory_sequence_keeps_its_index_after_a_halt() -> None:
    body = '<SequenceWithMemory><A name="a"/><A name="b"/><A name="c"/></SequenceWithMemory>'
    assert trace(body, "b: R\n@halt 1\ndefault: S", 2) == [
        "1 RUNNING a:S / b:R",
        "HALT b:H",
        "2 RUNNING b:R",
    ]


def test_memory_sequence_yields_after_each_synchronous_child_under_tick_once() -> None:
    body = '<SequenceWithMemory><A name="a"/><A name="b"/><A name="c"/></SequenceWithMemory>'
    assert trace(body, "default: S", 1) == ["1 SUCCESS a:S / b:S / c:S"]
    assert trace(body, "default: S", 3, "exactly") == ["1 RUNNING a:S", "2 RUNNING b:S", "3 SUCCESS c:S"]


def test_reactive_sequence_halts_a_running_later_child_when_a_condition_fails() -> None:
    body = '<ReactiveSequence><C name="ok"/><A name="act"/></ReactiveSequence>'
    assert trace(body, "ok: S, F\nact: R", 2) == [
        "1 RUNNING ok:S act:R",
        "2 FAILURE ok:F act:H",
    ]


def test_reactive_sequence_reticks_its_conditions_every_tick() -> None:
    body = '<ReactiveSequence><C name="ok"/><A name="act"/></ReactiveSequence>'
    assert trace(body, "ok: S\nact: R, R, S", 3) == [
        "1 RUNNING ok:S act:R",
        "2 RUNNING ok:S act:R",
        "3 SUCCESS ok:S act:S",
    ]


def test_fallback_stops_at_the_first_success() -> None:
    body = '<Fallback><C name="a"/><A name="b"/><A name="c"/></Fallback>'
    assert trace(body, "a: F\nb: S", 1) == ["1 SUCCESS a:F b:S"]


def test_fallback_fails_when_every_child_fails() -> None:
    body = '<Fallback><C name="a"/><A name="b"/></Fallback>'
    assert trace(body, "default: F", 1) == ["1 FAILURE a:F b:F"]


def test_reactive_fallback_halts_the_running_recovery_when_the_goal_condition_succeeds() -> None:
    body = '<ReactiveFallback><C name="done"/><A name="work"/></ReactiveFallback>'
    assert trace(body, "done: F, S\nwork: R", 2) == [
        "1 RUNNING done:F work:R",
        "2 SUCCESS done:S work:H",
    ]


def test_old_sequence_star_name_loads_as_a_memory_sequence() -> None:
    body = '<SequenceStar><A name="a"/><A name="b"/></SequenceStar>'
    assert trace(body, "b: F, S\ndefault: S", 3, "exactly") == [
        "1 RUNNING a:S",
        "2 FAILURE b:F",
        "3 SUCCESS b:S",
    ]
