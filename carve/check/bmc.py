"""Bounded model checking: the shortest path of the transition system to a goal state.

The unrolling is incremental: one solver, the initial condition, then one copy of the
transition per depth; at depth k the goal (a bad state, or a fault: a state where BT.CPP
would raise or tickOnce needs more passes than unrolled) is checked under an assumption,
so the clauses learned at depth k serve at depth k+1. Depths are tried in order, so the
first path found is a shortest one.

Plain BMC slows down on long paths (hundreds of steps through a deep counter); the
portfolio uses PDR there.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import Mapping

import z3  # type: ignore[import-untyped]

from carve.check.solver import Answer, Deadline, check, new_solver
from carve.translate.ts import TransitionSystem

StateValues = dict[str, bool | int]


class End(enum.Enum):
    """What the last state of a path is."""

    BAD = "bad"  # violates the property (or, for ``reachable``, satisfies it)
    ERROR = "error"  # BT.CPP would raise in the last step
    OVERFLOW = "overflow"  # tickOnce needs more wake-up passes than the TS unrolls
    LOOP = "loop"  # a lasso: the last state equals the state at ``loop_start``


@dataclass
class Path:
    """A path of the TS: ``states[0]`` initial, ``states[i]`` after tick i."""

    states: list[StateValues]
    inputs: list[StateValues]
    end: End
    loop_start: int | None = None
    reason: str = ""
    observations: list[dict[str, object]] = field(default_factory=list)
    #: per tick, the leaf events in order, over all passes: (uid, status code, -1 = halted);
    #: empty when the engine's answer has no inputs (PDR)
    events: list[list[tuple[int, int]]] = field(default_factory=list)

    @property
    def ticks(self) -> int:
        return len(self.states) - 1


@dataclass
class Outcome:
    """A search's result: a path, or none within ``bound`` ticks, or unknown."""

    answer: Answer  # SAT: path found; UNSAT: none up to bound (or none at all with ``complete``)
    path: Path | None = None
    bound: int = 0  # ticks explored completely
    reason: str = ""
    complete: bool = False


class Unroller:
    """Copies of the state and input variables, one per step, with their constraints."""

    def __init__(self, ts: TransitionSystem, tag: str = "") -> None:
        self.ts = ts
        self.tag = tag
        self.states: list[dict[str, z3.ExprRef]] = []
        self.inputs: list[dict[str, z3.ExprRef]] = []

    def state(self, k: int) -> dict[str, z3.ExprRef]:
        while len(self.states) <= k:
            self.states.append(self.ts.copy(f"{self.tag}{len(self.states)}"))
        return self.states[k]

    def input(self, k: int) -> dict[str, z3.ExprRef]:
        while len(self.inputs) <= k:
            self.inputs.append(self.ts.input_copy(f"{self.tag}{len(self.inputs)}"))
        return self.inputs[k]

    def trans(self, k: int) -> z3.BoolRef:
        """The transition from step k to step k+1."""
        return self.ts.trans(self.state(k), self.input(k), self.state(k + 1))

    def path(self, model: z3.ModelRef, length: int, end: End, loop_start: int | None = None) -> Path:
        ts = self.ts
        states = [ts.decode_state(model, self.state(k)) for k in range(length + 1)]
        inputs = []
        for k in range(length):
            values: StateValues = {}
            for var in ts.inputs:
                value = model.eval(self.input(k)[var.name], model_completion=True)
                values[var.name] = int(value.as_long())
            inputs.append(values)
        observations = [ts.decode(model, self.state(k)) for k in range(length + 1)]
        reason = ""
        if end is End.ERROR and length > 0:
            reason = ts.error_reason(model, self.state(length - 1), self.input(length - 1)) or ""
        events = [[event for events in ts.decode_events(model, self.state(k), self.input(k)) for event in events]
                  for k in range(length)]
        return Path(states, inputs, end, loop_start, reason, observations, events)


def goal_of(ts: TransitionSystem, v: Mapping[str, z3.ExprRef], target: bool) -> z3.BoolRef:
    """The property's goal in state ``v``: a bad state (or the target of ``reachable``)."""
    return ts.target(v) if target else ts.bad(v)


def classify(ts: TransitionSystem, model: z3.ModelRef, v: Mapping[str, z3.ExprRef]) -> End:
    if z3.is_true(model.eval(ts.error(v), model_completion=True)):
        return End.ERROR
    if z3.is_true(model.eval(ts.overflow(v), model_completion=True)):
        return End.OVERFLOW
    return End.BAD


def bmc(ts: TransitionSystem, *, max_depth: int, deadline: Deadline | None = None, target: bool = False,
        start: int = 0) -> Outcome:
    """The shortest path (of at most ``max_depth`` ticks) to a bad state or a fault.

    With ``target`` the goal is the property's target (``reachable``).
    """
    solver = new_solver(deadline)
    unroller = Unroller(ts)
    solver.add(ts.init(unroller.state(0)))
    solver.add(ts.domain(unroller.state(0)))
    for k in range(max_depth + 1):
        if deadline is not None and deadline.expired():  # before unrolling more
            return Outcome(Answer.UNKNOWN, None, max(k - 1, 0), "timeout")
        v = unroller.state(k)
        goal = z3.Or(goal_of(ts, v, target), ts.fault(v))
        if k >= start:
            result = check(solver, goal, deadline=deadline)
            if result.answer is Answer.SAT:
                model = solver.model()
                end = classify(ts, model, v)
                return Outcome(Answer.SAT, unroller.path(model, k, end), k)
            if result.answer is Answer.UNKNOWN:
                return Outcome(Answer.UNKNOWN, None, max(k - 1, 0), result.reason)
            solver.add(z3.Not(goal))
        if k < max_depth:
            solver.add(unroller.trans(k))
    return Outcome(Answer.UNSAT, None, max_depth)


def decode_values(ts: TransitionSystem, values: Mapping[str, bool | int]) -> dict[str, object]:
    """The observations of a state given by its variables' values (no model needed)."""
    solver = z3.Solver()
    current = ts.current()
    solver.add(ts.state_formula(values, current))
    assert solver.check() == z3.sat
    return ts.decode(solver.model(), current)
