"""Parallel and ParallelAll (SEMANTICS.md, "Control nodes")."""

import pytest

from carve.runtime.machine import TickError
from tests.runtime.trees import trace


def test_parallel_stops_ticking_the_remaining_children_once_it_has_decided() -> None:
    body = '<Parallel success_count="1"><A name="a"/><A name="b"/><A name="c"/></Parallel>'
    assert trace(body, "a: R\nb: S\nc: S", 1) == ["1 SUCCESS a:R b:S a:H"]


def test_parallel_does_not_retick_completed_children() -> None:
    body = '<Parallel success_count="-1"><A name="a"/><A name="b"/></Parallel>'
    assert trace(body, "a: S\nb: R, S", 2) == [
        "1 RUNNING a:S b:R",
        "2 SUCCESS b:S",
    ]


def test_parallel_fails_when_the_failure_count_is_reached() -> None:
    body = '<Parallel success_count="2" failure_count="1"><A name="a"/><A name="b"/></Parallel>'
    assert trace(body, "a: R\nb: F", 1) == ["1 FAILURE a:R b:F a:H"]


def test_parallel_fails_as_soon_as_success_becomes_impossible() -> None:
    body = '<Parallel success_count="2" failure_count="3"><A name="a"/><A name="b"/><A name="c"/></Parallel>'
    assert trace(body, "a: F\nb: F\nc: R", 1) == ["1 FAILURE a:F b:F"]


def test_parallel_threshold_larger_than_its_children_is_an_error() -> None:
    body = '<Parallel success_count="3"><A name="a"/><A name="b"/></Parallel>'
    with pytest.raises(TickError, match="threshold is larger"):
        trace(body, "default: S", 1)


def test_parallel_all_ticks_every_child_and_counts_failures_at_the_end() -> None:
    body = '<ParallelAll max_failures="2"><A name="a"/><A name="b"/><A name="c"/></ParallelAll>'
    assert trace(body, "a: F\nb: R, S\nc: S", 2) == [
        "1 RUNNING a:F b:R c:S",
        "2 SUCCESS b:S",
    ]


def test_parallel_all_fails_when_max_failures_is_reached() -> None:
    body = '<ParallelAll max_failures="1"><A name="a"/><A name="b"/></ParallelAll>'
    assert trace(body, "a: F\nb: S", 1) == ["1 FAILURE a:F b:S"]
