"""Concrete property monitors: small deterministic automata over the observed states.

A monitor reads one state at a time (the initial state, then the state after each root
tick) through a :class:`View` and keeps a small hashable memory. The explicit-state
engine runs it in product with the system (so a safety property becomes reachability of
a ``violated`` memory, and a liveness property a fair loop of ``pending`` memories); the
runtime runs the same monitor live and writes its status into the trace.

Statuses: ``VIOLATED`` is final. ``PENDING`` means an obligation is open (``eventually``,
an unanswered ``response``, a root that has not terminated): an infinite run that stays
pending violates the property. ``SATISFIED`` means nothing is owed: for a safety
property, "not violated so far"; for ``eventually``/``reachable``, achieved.

Timing (the decisions every engine follows):

- ``invariant f`` / ``never f``: checked in every state, the initial one included.
- ``precedence`` (no P before Q): violated at the first state where P holds while Q has
  not held in any earlier state *nor in this one* (P and Q together is allowed).
- ``response`` (whenever P, eventually Q): Q in the same state as P answers it. With
  ``within N``: Q must hold in one of the states at ticks t..t+N when P held at tick t;
  violated at tick t+N otherwise (N = 0: Q in the same state).
- ``termination``: the root returns SUCCESS or FAILURE at some tick (``within N``: at
  a tick <= N; violated at tick N otherwise).
- ``eventually f`` / ``reachable f``: f holds in some state (the initial one counts).
- A root tick that never returns (a ``tickOnce`` whose passes repeat forever) is a
  state with ``view.diverged``: no formula is evaluated there, since no tick ended;
  what was satisfied or violated stays so, and what was owed is owed forever: an
  unbounded obligation stays pending (the engines see a loop that never ends), a bounded
  one (``within``) is violated.
"""

from __future__ import annotations

import enum
from typing import Callable, Hashable, Protocol

from carve.model.expr import Expr
from carve.model.properties import Property, PropertyKind
from carve.runtime.status import FAILURE, SUCCESS


class MonitorStatus(enum.Enum):
    SATISFIED = "satisfied"
    VIOLATED = "violated"
    PENDING = "pending"


class View(Protocol):
    """One observed state, as a monitor reads it."""

    def holds(self, expr: Expr) -> bool: ...

    @property
    def root(self) -> int: ...

    @property
    def precondition_violations(self) -> tuple[int, ...]: ...

    @property
    def resource_conflicts(self) -> tuple[tuple[str, int, int], ...]: ...

    @property
    def diverged(self) -> bool:
        """The root tick that led here never returns (no formula can be read)."""
        ...


Memory = Hashable


class Monitor:
    """Base class: ``initial`` reads the first state, ``step`` every later one."""

    #: True when staying PENDING forever is a violation (checked on fair loops).
    liveness = False

    def __init__(self, prop: Property) -> None:
        self.prop = prop

    def initial(self, view: View) -> Memory:
        raise NotImplementedError

    def step(self, memory: Memory, view: View) -> Memory:
        """The memory after the state ``view`` (a later one than the first)."""
        return self.never_returns(memory) if view.diverged else self.advance(memory, view)

    def advance(self, memory: Memory, view: View) -> Memory:
        """``step`` for a state after a root tick that returned."""
        raise NotImplementedError

    def never_returns(self, memory: Memory) -> Memory:
        """``step`` for a root tick that never returns: what is owed stays owed forever."""
        return memory

    def status(self, memory: Memory) -> MonitorStatus:
        raise NotImplementedError

    def culprits(self, view: View) -> tuple[int, ...]:
        """The nodes (uids) a violation in this state is about; () when it is not about nodes."""
        return ()


_OK, _BAD = 0, 1


class SafetyMonitor(Monitor):
    """Violated (for good) at the first state where ``bad`` holds."""

    def __init__(self, prop: Property, bad: Callable[[View], bool],
                 culprits: Callable[[View], tuple[int, ...]] | None = None) -> None:
        super().__init__(prop)
        self.bad = bad
        self._culprits = culprits

    def initial(self, view: View) -> Memory:
        return _BAD if self.bad(view) else _OK

    def advance(self, memory: Memory, view: View) -> Memory:
        return _BAD if memory == _BAD or self.bad(view) else _OK

    def status(self, memory: Memory) -> MonitorStatus:
        return MonitorStatus.VIOLATED if memory == _BAD else MonitorStatus.SATISFIED

    def culprits(self, view: View) -> tuple[int, ...]:
        return self._culprits(view) if self._culprits is not None else ()


class PrecedenceMonitor(Monitor):
    """No ``trigger`` before ``response``: 0 = response not seen yet, 1 = seen, 2 = violated."""

    def __init__(self, prop: Property, trigger: Expr, response: Expr) -> None:
        super().__init__(prop)
        self.trigger = trigger
        self.response = response

    def initial(self, view: View) -> Memory:
        return self.advance(0, view)

    def advance(self, memory: Memory, view: View) -> Memory:
        if memory != 0:
            return memory
        if view.holds(self.response):
            return 1
        return 2 if view.holds(self.trigger) else 0

    def status(self, memory: Memory) -> MonitorStatus:
        return MonitorStatus.VIOLATED if memory == 2 else MonitorStatus.SATISFIED


class ReachMonitor(Monitor):
    """``goal`` holds in some state: 0 = not yet (pending), 1 = reached (satisfied)."""

    def __init__(self, prop: Property, goal: Callable[[View], bool], liveness: bool) -> None:
        super().__init__(prop)
        self.goal = goal
        self.liveness = liveness

    def initial(self, view: View) -> Memory:
        return 1 if self.goal(view) else 0

    def advance(self, memory: Memory, view: View) -> Memory:
        return 1 if memory == 1 or self.goal(view) else 0

    def status(self, memory: Memory) -> MonitorStatus:
        return MonitorStatus.SATISFIED if memory == 1 else MonitorStatus.PENDING


class BoundedReachMonitor(Monitor):
    """``goal`` by tick ``within``: memory = ticks so far without it, -1 reached, -2 violated."""

    def __init__(self, prop: Property, goal: Callable[[View], bool], within: int) -> None:
        super().__init__(prop)
        self.goal = goal
        self.within = within

    def _at(self, tick: int, view: View) -> Memory:
        if self.goal(view):
            return -1
        return -2 if tick >= self.within else tick

    def initial(self, view: View) -> Memory:
        return self._at(0, view)

    def advance(self, memory: Memory, view: View) -> Memory:
        assert isinstance(memory, int)
        return memory if memory < 0 else self._at(memory + 1, view)

    def never_returns(self, memory: Memory) -> Memory:
        return -2 if memory != -1 else memory

    def status(self, memory: Memory) -> MonitorStatus:
        if memory == -1:
            return MonitorStatus.SATISFIED
        return MonitorStatus.VIOLATED if memory == -2 else MonitorStatus.PENDING


class ResponseMonitor(Monitor):
    """Whenever ``trigger``, eventually ``response``: 0 = nothing owed, 1 = owed (pending)."""

    liveness = True

    def __init__(self, prop: Property, trigger: Expr, response: Expr) -> None:
        super().__init__(prop)
        self.trigger = trigger
        self.response = response

    def initial(self, view: View) -> Memory:
        return self.advance(0, view)

    def advance(self, memory: Memory, view: View) -> Memory:
        if view.holds(self.response):
            return 0
        return 1 if memory == 1 or view.holds(self.trigger) else 0

    def status(self, memory: Memory) -> MonitorStatus:
        return MonitorStatus.PENDING if memory == 1 else MonitorStatus.SATISFIED


class BoundedResponseMonitor(Monitor):
    """Whenever ``trigger``, ``response`` within ``within`` ticks.

    Memory: -1 nothing owed; r >= 1 owed, with r more ticks left to answer; -2 violated.
    """

    def __init__(self, prop: Property, trigger: Expr, response: Expr, within: int) -> None:
        super().__init__(prop)
        self.trigger = trigger
        self.response = response
        self.within = within

    def initial(self, view: View) -> Memory:
        return self.advance(-1, view)

    def advance(self, memory: Memory, view: View) -> Memory:
        assert isinstance(memory, int)
        if memory == -2:
            return -2
        if view.holds(self.response):
            return -1
        left = memory - 1 if memory >= 1 else None
        if view.holds(self.trigger):
            left = self.within if left is None else min(left, self.within)
        if left is None:
            return -1
        return -2 if left <= 0 else left

    def never_returns(self, memory: Memory) -> Memory:
        return -2 if memory != -1 else memory

    def status(self, memory: Memory) -> MonitorStatus:
        if memory == -2:
            return MonitorStatus.VIOLATED
        return MonitorStatus.SATISFIED if memory == -1 else MonitorStatus.PENDING


def _terminated(view: View) -> bool:
    return view.root == SUCCESS or view.root == FAILURE


def _formula(prop: Property, attribute: str) -> Expr:
    expr = {"formula": prop.formula, "trigger": prop.trigger, "response": prop.response}[attribute]
    if expr is None:
        raise ValueError(f"property '{prop.name}' ({prop.kind.value}) has no {attribute}")
    return expr


def monitor_for(prop: Property) -> Monitor:
    """The monitor of a property."""
    kind = prop.kind
    if kind is PropertyKind.INVARIANT:
        formula = _formula(prop, "formula")
        return SafetyMonitor(prop, lambda view: not view.holds(formula))
    if kind is PropertyKind.NEVER:
        formula = _formula(prop, "formula")
        return SafetyMonitor(prop, lambda view: view.holds(formula))
    if kind is PropertyKind.RESOURCE_EXCLUSION:
        return SafetyMonitor(prop, lambda view: bool(view.resource_conflicts),
                             lambda view: tuple(sorted({uid for c in view.resource_conflicts for uid in c[1:]})))
    if kind is PropertyKind.PRECONDITIONS:
        return SafetyMonitor(prop, lambda view: bool(view.precondition_violations),
                             lambda view: view.precondition_violations)
    if kind is PropertyKind.PRECEDENCE:
        return PrecedenceMonitor(prop, _formula(prop, "trigger"), _formula(prop, "response"))
    if kind is PropertyKind.REACHABLE:
        formula = _formula(prop, "formula")
        return ReachMonitor(prop, lambda view: view.holds(formula), liveness=False)
    if kind is PropertyKind.EVENTUALLY:
        formula = _formula(prop, "formula")
        return ReachMonitor(prop, lambda view: view.holds(formula), liveness=True)
    if kind is PropertyKind.TERMINATION:
        if prop.within is not None:
            return BoundedReachMonitor(prop, _terminated, prop.within)
        return ReachMonitor(prop, _terminated, liveness=True)
    if kind is PropertyKind.RESPONSE:
        trigger, response = _formula(prop, "trigger"), _formula(prop, "response")
        if prop.within is not None:
            return BoundedResponseMonitor(prop, trigger, response, prop.within)
        return ResponseMonitor(prop, trigger, response)
    raise ValueError(f"no monitor for properties of kind {kind}")
