"""What concrete runs establish about properties, read with the runtime's own monitors.

The monitors of :mod:`carve.runtime.property_monitors` read a run's states through a
:class:`ConcreteView` (the fuzzer's own, over :class:`~tests.check.fuzz.expressions.Snapshot`;
not carve's ``StateView``, which needs the closed system). A run establishes:

- ``violated``: a safety property's monitor is violated at tick k (a finite prefix
  is enough, whatever comes after);
- ``reached``: a ``reachable`` formula holds at tick k;
- ``endless``: a tickOnce that never returns starts while a liveness property without
  ``within`` is pending (the run never gets past that tick), or while a bounded
  obligation is open, which the monitors count as violated (``Monitor.never_returns``).
  Fairness: an ``eventually_succeeds`` leaf must not be ticked without succeeding in the
  passes that repeat; an ``infinitely_often`` assumption is never taken as met there (no
  state is reached to read it), so such a property gets no fact from an endless tick;
- ``loop``: a liveness property is pending on every state of a loop that repeats
  forever (the state after tick j equals the state after tick i, the monitor's memory
  too) and the loop meets every fairness assumption. Not for a formula that reads
  ``tick`` (the tick count tells the loop's rounds apart).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

from carve.model.expr import Expr, Name
from carve.model.expr.ast import children
from carve.model.observables import TICK, resolve_node
from carve.model.properties import Property, PropertyKind
from carve.runtime.property_monitors import MonitorStatus, monitor_for
from tests.check.fuzz.concrete import ConcreteRun, ConcreteSystem
from carve.runtime.trace import LeafChoice
from tests.check.fuzz.expressions import NotEvaluable, ScopeEnv, Snapshot

VIOLATED, REACHED, ENDLESS, LOOP = "violated", "reached", "endless", "loop"


class ConcreteView:
    """One state of a run as a monitor reads it (:class:`carve.runtime.property_monitors.View`)."""

    def __init__(self, system: ConcreteSystem, snapshot: Snapshot) -> None:
        self.system = system
        self.snapshot = snapshot
        self._env = ScopeEnv(system.names, snapshot.world, snapshot.board, snapshot)

    def holds(self, expr: Expr) -> bool:
        return self.system.evaluator.truth(expr, self._env)

    @property
    def root(self) -> int:
        return self.snapshot.root

    @property
    def precondition_violations(self) -> tuple[int, ...]:
        return self.snapshot.violations

    @property
    def resource_conflicts(self) -> tuple[tuple[str, int, int], ...]:
        return self.snapshot.conflicts

    @property
    def diverged(self) -> bool:
        return False  # a state after a tick that returned (an endless tick has no state)

    def ticked(self, uid: int) -> bool:
        return uid in self.snapshot.ticked

    def succeeded(self, uid: int) -> bool:
        return uid in self.snapshot.succeeded


@dataclass(frozen=True)
class Fact:
    """What one run showed about one property: ``kind`` at ``tick`` (see the module docstring)."""

    prop: str
    kind: str
    tick: int
    seed: int  # the run's seed
    loop_start: int | None = None

    def __str__(self) -> str:
        if self.kind == LOOP:
            return f"pending forever on the loop of ticks {self.loop_start}..{self.tick} (run seed {self.seed})"
        if self.kind == ENDLESS:
            return f"pending when tick {self.tick} never returns (run seed {self.seed})"
        return f"{self.kind} at tick {self.tick} (run seed {self.seed})"


def is_liveness(prop: Property) -> bool:
    return prop.kind in (PropertyKind.EVENTUALLY, PropertyKind.RESPONSE, PropertyKind.TERMINATION) and \
        prop.within is None


def _mentions(expr: Expr | None, name: str) -> bool:
    if expr is None:
        return False
    if isinstance(expr, Name) and expr.key == name:
        return True
    return any(_mentions(child, name) for child in children(expr))


def reads_tick(prop: Property) -> bool:
    return any(_mentions(e, TICK) for e in (prop.formula, prop.trigger, prop.response,
                                            *(f.formula for f in prop.fairness)))


def _fair(system: ConcreteSystem, prop: Property, loop: Sequence[ConcreteView]) -> bool:
    """Whether a loop (the views of the states its ticks enter) meets every fairness assumption."""
    for fairness in prop.fairness:
        if fairness.kind == "infinitely_often":
            assert fairness.formula is not None
            if not any(view.holds(fairness.formula) for view in loop):
                return False
        else:
            assert fairness.leaf is not None
            uid = resolve_node(system.tree, fairness.leaf)
            if any(view.ticked(uid) for view in loop) and not any(view.succeeded(uid) for view in loop):
                return False
    return True


def _fair_forever(system: ConcreteSystem, prop: Property, loop: Sequence[LeafChoice] | None) -> bool:
    """Whether repeating the passes of an endless tick (their leaf choices ``loop``) is fair."""
    if not prop.fairness:
        return True
    if loop is None:
        return False
    for fairness in prop.fairness:
        if fairness.kind != "eventually_succeeds" or fairness.leaf is None:
            return False
        uid = resolve_node(system.tree, fairness.leaf)
        if not system.tree.node(uid).external:
            return False  # its ticks are not leaf events: cannot tell
        ticked = any(choice.uid == uid and choice.outcome != "H" for choice in loop)
        if ticked and not any(choice.uid == uid and choice.outcome == "S" for choice in loop):
            return False
    return True


def facts(system: ConcreteSystem, run: ConcreteRun, props: Sequence[Property]) -> list[Fact]:
    """Every property's earliest fact in ``run`` (properties it establishes nothing about are left out)."""
    views = [ConcreteView(system, snapshot) for snapshot in run.snapshots]
    found = []
    for prop in props:
        try:
            fact = _fact(system, run, prop, views)
        except NotEvaluable:
            fact = None
        if fact is not None:
            found.append(fact)
    return found


def _fact(system: ConcreteSystem, run: ConcreteRun, prop: Property, views: Sequence[ConcreteView]) -> Fact | None:
    monitor = monitor_for(prop)
    memories: list[object] = []
    statuses: list[MonitorStatus] = []
    final = MonitorStatus.SATISFIED if prop.kind is PropertyKind.REACHABLE else MonitorStatus.VIOLATED
    for i, view in enumerate(views):
        memory = monitor.initial(view) if i == 0 else monitor.step(memories[-1], view)
        memories.append(memory)
        statuses.append(monitor.status(memory))
        if statuses[-1] is final and not is_liveness(prop):
            break  # nothing later is earlier
    if prop.kind is PropertyKind.REACHABLE:
        first = next((i for i, s in enumerate(statuses) if s is MonitorStatus.SATISFIED), None)
        return Fact(prop.name, REACHED, first, run.seed) if first is not None else None
    candidates: list[Fact] = []
    first = next((i for i, s in enumerate(statuses) if s is MonitorStatus.VIOLATED), None)
    if first is not None:
        candidates.append(Fact(prop.name, VIOLATED, first, run.seed))
    never_returns = getattr(monitor, "never_returns", None)
    for tick in run.endless:
        if tick - 1 >= len(statuses):
            break
        before = statuses[tick - 1]
        after = monitor.status(never_returns(memories[tick - 1])) if never_returns is not None else before
        if after is MonitorStatus.VIOLATED and before is not MonitorStatus.VIOLATED:
            candidates.append(Fact(prop.name, ENDLESS, tick, run.seed))  # a bounded obligation never met
            break
        if is_liveness(prop) and after is MonitorStatus.PENDING and \
                _fair_forever(system, prop, run.endless_loops.get(tick)):
            candidates.append(Fact(prop.name, ENDLESS, tick, run.seed))
            break
    if is_liveness(prop) and not reads_tick(prop):
        for start, end in run.loops:
            if memories[start] == memories[end] and \
                    all(s is MonitorStatus.PENDING for s in statuses[start:end + 1]) and \
                    _fair(system, prop, views[start + 1:end + 1]):
                candidates.append(Fact(prop.name, LOOP, end, run.seed, start))
                break
    return min(candidates, key=lambda fact: fact.tick) if candidates else None
