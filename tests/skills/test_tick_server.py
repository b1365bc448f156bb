"""TickServer and AsyncTickServer, called directly (as the Thrift server's threads do)."""

from __future__ import annotations

import threading
import time

import pytest

from carve.runtime.status import Status
from carve.skills.interface import (BT_ERROR, BT_FAILURE, BT_HALTED, BT_IDLE, BT_RUNNING, BT_SUCCESS, Action,
                                    SkillError, error_message, thrift)
from carve.skills.tick_server import AsyncTickServer, Params
from tests.skills.example_skills import Countdown, Explode, Garbage, GoTo, Stubborn, Walk


def action_id(uid: int = 1, target: str = "kitchen", resources: str = "base") -> object:
    return thrift.ActionID(target, resources, uid)


def tick_until_done(server: AsyncTickServer, target: object, params: dict[str, str] | None = None,
                    limit_s: float = 5.0) -> tuple[int, int]:
    """(ticks answered RUNNING, final answer)."""
    running = 0
    deadline = time.monotonic() + limit_s
    while time.monotonic() < deadline:
        code = server.request_tick(target, params or {})
        if code != BT_RUNNING:
            return running, code
        running += 1
        time.sleep(0.01)
    raise AssertionError("the routine never finished")


def test_a_synchronous_skill_answers_within_the_tick() -> None:
    skill = GoTo()
    assert skill.request_tick(action_id(), {"reachable": "true"}) == BT_SUCCESS
    assert skill.request_tick(action_id(), {"reachable": "false"}) == BT_FAILURE
    assert skill.request_status(action_id()) == BT_FAILURE
    assert skill.request_status(action_id(uid=9)) == BT_IDLE


def test_the_timed_tick_carries_the_server_clock_around_the_handler() -> None:
    before = time.time_ns()
    reply = GoTo().request_tick_timed(action_id(), {})
    assert reply.status == BT_SUCCESS
    assert before <= reply.received_ns <= reply.answered_ns <= time.time_ns()


def test_a_polled_skill_is_running_until_done_and_a_halt_calls_on_halt() -> None:
    skill = Countdown(n=3)
    assert [skill.request_tick(action_id(), {}) for _ in range(3)] == [BT_RUNNING, BT_RUNNING, BT_SUCCESS]
    assert skill.request_tick(action_id(), {}) == BT_RUNNING
    assert skill.request_halt(action_id(), {}) == BT_HALTED
    assert skill.request_status(action_id()) == BT_HALTED
    assert skill.halted == [Action("kitchen", "base", 1)]


def test_halting_an_action_that_is_not_running_is_acknowledged_without_calling_on_halt() -> None:
    skill = Countdown(n=1)
    assert skill.request_tick(action_id(), {}) == BT_SUCCESS
    assert skill.request_halt(action_id(), {}) == BT_HALTED
    assert skill.halted == []
    assert skill.request_status(action_id()) == BT_SUCCESS


def test_an_async_skill_runs_until_its_routine_returns_then_answers_once_and_restarts() -> None:
    skill = Walk(duration_s=0.05)
    running, final = tick_until_done(skill, action_id())
    assert running >= 1 and final == BT_SUCCESS
    assert skill.request_status(action_id()) == BT_SUCCESS
    assert skill.request_tick(action_id(), {}) == BT_RUNNING  # a tick after SUCCESS starts again
    assert len(skill.started) == 2
    assert tick_until_done(skill, action_id())[1] == BT_SUCCESS
    assert tick_until_done(skill, action_id(), {"fail": "true"})[1] == BT_FAILURE


def test_a_halt_stops_the_worker_and_is_acknowledged_as_halted() -> None:
    skill = Walk(duration_s=10.0)
    assert skill.request_tick(action_id(), {}) == BT_RUNNING
    start = time.monotonic()
    assert skill.request_halt(action_id(), {}) == BT_HALTED
    assert time.monotonic() - start < 1.0  # the routine of 10 s was interrupted
    assert skill.stopped == skill.halted == [Action("kitchen", "base", 1)]
    assert skill.request_status(action_id()) == BT_HALTED
    assert skill.request_tick(action_id(), {}) == BT_RUNNING  # and a new run starts
    assert len(skill.started) == 2
    skill.request_terminate()


def test_a_halt_after_the_routine_finished_discards_its_unreported_result() -> None:
    skill = Walk(duration_s=0.0)
    assert skill.request_tick(action_id(), {}) == BT_RUNNING
    time.sleep(0.05)
    assert skill.request_status(action_id()) == BT_SUCCESS
    assert skill.request_halt(action_id(), {}) == BT_HALTED
    assert skill.request_tick(action_id(), {}) == BT_RUNNING  # not the old SUCCESS
    assert len(skill.started) == 2


def test_a_routine_that_ignores_its_stop_flag_turns_the_halt_and_the_next_tick_into_skill_errors() -> None:
    skill = Stubborn(duration_s=0.3)
    assert skill.request_tick(action_id(), {}) == BT_RUNNING
    with pytest.raises(SkillError) as halt:
        skill.request_halt(action_id(), {})
    assert "did not stop within 0.05 s" in error_message(halt.value)
    assert skill.request_status(action_id()) == BT_ERROR
    with pytest.raises(SkillError) as tick:
        skill.request_tick(action_id(), {})
    assert "has not stopped yet" in error_message(tick.value)
    time.sleep(0.35)
    assert skill.request_tick(action_id(), {}) == BT_RUNNING  # stopped at last: a fresh run


def test_state_is_kept_per_action_so_two_leaves_of_one_server_run_at_once() -> None:
    skill = Countdown(n=2)
    first, second = action_id(uid=2), action_id(uid=5)
    assert skill.request_tick(first, {}) == BT_RUNNING
    assert skill.request_tick(second, {}) == BT_RUNNING
    assert skill.request_halt(second, {}) == BT_HALTED
    assert skill.request_tick(first, {}) == BT_SUCCESS
    assert skill.request_status(second) == BT_HALTED
    assert skill.request_status(action_id(uid=2, target="bedroom")) == BT_IDLE  # another target, another action


@pytest.mark.parametrize("skill, expected", [
    (Explode(), "Explode: on_tick raised RuntimeError: motor driver on fire"),
    (Garbage(), "Garbage: on_tick returned 'banana', expected SUCCESS, FAILURE or RUNNING"),
])
def test_a_hook_that_raises_or_returns_garbage_answers_a_skill_error(skill: object, expected: str) -> None:
    with pytest.raises(SkillError) as error:
        skill.request_tick(action_id(), {})  # type: ignore[attr-defined]
    assert error_message(error.value) == expected
    assert skill.request_status(action_id()) == BT_ERROR  # type: ignore[attr-defined]


class _Failing(AsyncTickServer):
    def __init__(self, where: str) -> None:
        super().__init__()
        self.where = where

    def on_start(self, action: Action, params: Params) -> None:
        if self.where == "start":
            raise ValueError("no map loaded")

    def on_running(self, action: Action, params: Params, stop: threading.Event) -> Status:
        if self.where == "running":
            raise ValueError("lost localisation")
        return None  # type: ignore[return-value]


@pytest.mark.parametrize("where, expected", [
    ("start", "_Failing: on_start raised ValueError: no map loaded"),
    ("running", "_Failing: on_running raised ValueError: lost localisation"),
    ("result", "_Failing: on_running returned None, expected SUCCESS or FAILURE"),
])
def test_an_async_skill_whose_hooks_fail_answers_a_skill_error_once_then_starts_again(where: str,
                                                                                      expected: str) -> None:
    skill = _Failing(where)
    if where != "start":
        assert skill.request_tick(action_id(), {}) == BT_RUNNING
        time.sleep(0.05)
    with pytest.raises(SkillError) as error:
        skill.request_tick(action_id(), {})
    assert error_message(error.value) == expected
    assert skill.request_status(action_id()) == BT_ERROR
    if where != "start":
        assert skill.request_tick(action_id(), {}) == BT_RUNNING


def test_many_threads_ticking_their_own_actions_get_their_own_answers() -> None:
    skill = Countdown(n=5)
    answers: dict[int, list[int]] = {}

    def leaf(uid: int) -> None:
        answers[uid] = [skill.request_tick(action_id(uid), {}) for _ in range(50)]

    threads = [threading.Thread(target=leaf, args=(uid,)) for uid in range(16)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join(5.0)
    assert all(answers[uid] == ([BT_RUNNING] * 4 + [BT_SUCCESS]) * 10 for uid in range(16))


def test_request_terminate_halts_every_running_action() -> None:
    skill = Walk(duration_s=10.0)
    for uid in (1, 2, 3):
        skill.request_tick(action_id(uid), {})
    assert skill.request_terminate() is True
    assert [skill.request_status(action_id(uid)) for uid in (1, 2, 3)] == [BT_HALTED] * 3
    assert skill.request_initialize() is True
