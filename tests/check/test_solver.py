"""The one place that asks z3: a spent budget is UNKNOWN, never a pass, and a query that
z3 keeps running past its own timeout is interrupted."""

from __future__ import annotations

import time

import pytest
import z3  # type: ignore[import-untyped]

import carve.check.solver as solver_module
from carve.check.solver import GRACE_S, Answer, Deadline, check, new_solver


def hard_problem(holes: int = 12) -> z3.Solver:
    """The pigeonhole principle (holes + 1 pigeons): unsatisfiable, and exponentially hard for z3."""
    solver = new_solver()
    at = [[z3.Bool(f"p{i}h{j}") for j in range(holes)] for i in range(holes + 1)]
    for pigeon in at:
        solver.add(z3.Or(pigeon))
    for j in range(holes):
        for a in range(holes + 1):
            for b in range(a):
                solver.add(z3.Not(z3.And(at[a][j], at[b][j])))
    return solver


def test_a_query_whose_budget_runs_out_is_unknown_with_the_reason_timeout() -> None:
    result = check(hard_problem(), deadline=Deadline(0.3))
    assert (result.answer, result.reason) == (Answer.UNKNOWN, "timeout")


def test_a_query_that_ignores_its_timeout_is_interrupted_by_the_watchdog(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(solver_module, "set_timeout", lambda *args, **kwargs: None)  # z3's own timeout: gone
    start = time.monotonic()
    result = check(hard_problem(), deadline=Deadline(0.3))
    assert result.answer is Answer.UNKNOWN and result.reason == "timeout"
    assert time.monotonic() - start < 0.3 + GRACE_S + 2.0


def test_an_interrupt_that_finds_no_query_running_does_not_cancel_the_next_one() -> None:
    # what the watchdog relies on when it fires just after its query returned
    z3.main_ctx().interrupt()
    x = z3.Int("x")
    solver = new_solver()
    solver.add(x > 1)
    assert check(solver).answer is Answer.SAT
