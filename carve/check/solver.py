"""The one place that configures z3: solvers, Spacer, timeouts, seeds, unknown answers.

Every engine asks :func:`new_solver` / :func:`new_fixedpoint` for a configured z3
object and :func:`check` for an answer. z3's ``unknown`` (a timeout, a resource limit,
an incomplete tactic) is its own :class:`Answer` with z3's ``reason_unknown``: never
read as "no counterexample". Seeds are fixed so that two runs give the same answers.

z3's ``timeout`` option is not always honoured (a query on a large unrolling was seen
to run ten times past it, using gigabytes), so every query with a deadline also has a
watchdog that interrupts z3 once the deadline has passed by :data:`GRACE_S`. Spacer
does not always heed an interrupt either (it was seen to run on for more than a second
after one), so it runs in a process of its own (:mod:`carve.check.spacer_child`) that
is killed at the deadline.
"""

from __future__ import annotations

import contextlib
import enum
import threading
import time
from dataclasses import dataclass
from typing import Iterator

import z3  # type: ignore[import-untyped]

#: Fixed seeds: z3's answers (and the counterexamples chosen) are deterministic.
SEED = 0
#: Spacer options. The inlining transformations are off because Spacer's counterexample
#: extraction has been broken with them in some releases; ``push_pob`` makes deep
#: counterexamples (1,000+ steps on a counter) tractable in this z3.
SPACER_OPTIONS: dict[str, object] = {
    "engine": "spacer",
    "xform.inline_linear": False,
    "xform.inline_eager": False,
    "xform.slice": True,
    "spacer.push_pob": True,
    "spacer.random_seed": SEED,
    "generate_proof_trace": False,
}


#: How long past its deadline a query runs before the watchdog interrupts z3, in [s].
GRACE_S = 0.05
#: How long past its deadline a solver's own process may take to answer (its own
#: queries time out at the deadline) before it is killed, in [s].
CHILD_GRACE_S = 0.05


class Answer(enum.Enum):
    SAT = "sat"
    UNSAT = "unsat"
    UNKNOWN = "unknown"


@dataclass(frozen=True, slots=True)
class Result:
    answer: Answer
    reason: str = ""  # z3's reason_unknown for UNKNOWN

    @property
    def sat(self) -> bool:
        return self.answer is Answer.SAT

    @property
    def unsat(self) -> bool:
        return self.answer is Answer.UNSAT


class Deadline:
    """A wall-clock budget shared by the queries of one check."""

    def __init__(self, seconds: float | None) -> None:
        self.seconds = seconds
        self.end = None if seconds is None else time.monotonic() + seconds

    def remaining(self) -> float | None:
        if self.end is None:
            return None
        return max(self.end - time.monotonic(), 0.0)

    def expired(self) -> bool:
        remaining = self.remaining()
        return remaining is not None and remaining <= 0.0

    def ms(self, cap_s: float | None = None) -> int | None:
        """The remaining time in [ms] for one query (at most ``cap_s`` seconds)."""
        remaining = self.remaining()
        if cap_s is not None:
            remaining = cap_s if remaining is None else min(remaining, cap_s)
        if remaining is None:
            return None
        return max(int(remaining * 1000), 1)


def new_solver(deadline: Deadline | None = None, *, cap_s: float | None = None) -> z3.Solver:
    """A plain incremental solver with the fixed seed and the remaining time as timeout."""
    solver = z3.Solver()
    solver.set("random_seed", SEED)
    set_timeout(solver, deadline, cap_s)
    return solver


def set_timeout(solver: z3.Solver | z3.Fixedpoint, deadline: Deadline | None, cap_s: float | None = None) -> None:
    ms = deadline.ms(cap_s) if deadline is not None else (int(cap_s * 1000) if cap_s is not None else None)
    if ms is not None:
        solver.set("timeout", ms)


def check(solver: z3.Solver, *assumptions: z3.BoolRef, deadline: Deadline | None = None) -> Result:
    """``solver.check``, with ``unknown`` (and a spent budget) as an answer of its own."""
    if deadline is not None:
        if deadline.expired():
            return Result(Answer.UNKNOWN, "timeout")
        set_timeout(solver, deadline)
    try:
        with _watchdog(deadline):
            answer = solver.check(*assumptions)
    except z3.Z3Exception as exc:  # e.g. canceled
        return Result(Answer.UNKNOWN, "timeout" if deadline is not None and deadline.expired() else f"z3: {exc}")
    if answer == z3.unknown and deadline is not None and deadline.expired():
        return Result(Answer.UNKNOWN, "timeout")  # z3 says "canceled" or "interrupted"
    return _result(answer, solver)


@contextlib.contextmanager
def _watchdog(deadline: Deadline | None, context: z3.Context | None = None) -> Iterator[None]:
    """Interrupts z3 (``context``, default the main one) if the query is still running
    :data:`GRACE_S` after ``deadline``.

    z3 forgets an interrupt that finds nothing running, so a watchdog that fires just
    after its query returned does not cancel the next one."""
    remaining = deadline.remaining() if deadline is not None else None
    if remaining is None:
        yield
        return
    timer = threading.Timer(remaining + GRACE_S, (context or z3.main_ctx()).interrupt)
    timer.daemon = True
    timer.start()
    try:
        yield
    finally:
        timer.cancel()


def _result(answer: z3.CheckSatResult, engine: z3.Solver | z3.Fixedpoint) -> Result:
    if answer == z3.sat:
        return Result(Answer.SAT)
    if answer == z3.unsat:
        return Result(Answer.UNSAT)
    return Result(Answer.UNKNOWN, engine.reason_unknown() or "unknown")


def new_fixedpoint(deadline: Deadline | None = None, context: z3.Context | None = None) -> z3.Fixedpoint:
    """A Horn-clause engine (Spacer) configured as :data:`SPACER_OPTIONS` says, in
    ``context`` (default: the main one)."""
    fp = z3.Fixedpoint(ctx=context)
    for key, value in SPACER_OPTIONS.items():
        fp.set(key, value)
    set_timeout(fp, deadline)
    return fp


def query(fp: z3.Fixedpoint, goal: z3.ExprRef, deadline: Deadline | None = None) -> Result:
    """Spacer's answer to ``goal``: SAT = derivable (a counterexample), UNSAT = not (an invariant)."""
    if deadline is not None and deadline.expired():
        return Result(Answer.UNKNOWN, "timeout")
    try:
        with _watchdog(deadline, fp.ctx):
            answer = fp.query(goal)
    except z3.Z3Exception as exc:
        return Result(Answer.UNKNOWN, "timeout" if deadline is not None and deadline.expired() else f"z3: {exc}")
    if answer == z3.unknown and deadline is not None and deadline.expired():
        return Result(Answer.UNKNOWN, "timeout")
    return _result(answer, fp)


def is_valid(formula: z3.BoolRef, deadline: Deadline | None = None, *, cap_s: float | None = None) -> Result:
    """UNSAT when ``formula`` is valid (its negation has no model), by a fresh solver."""
    budget = deadline.remaining() if deadline is not None else None
    if cap_s is not None:
        budget = cap_s if budget is None else min(budget, cap_s)
    solver = new_solver()
    solver.add(z3.Not(formula))
    return check(solver, deadline=Deadline(budget))


class ChildFailed(Exception):
    """A solver's own process (:mod:`carve.check.spacer_child`) failed; the message says how."""
