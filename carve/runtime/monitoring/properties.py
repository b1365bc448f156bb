"""The properties of the properties file, monitored live with the same automata ``carve verify`` uses.

The property monitors (one small deterministic automaton per property: invariant,
never, precedence, bounded response, bounded termination, and carve's resource
exclusion and contract preconditions) read one observed state at a time through a
:class:`RunView`: the initial state, then the state after each root tick. Safety
properties can be violated during the run; liveness ones (``eventually``, unbounded
``response`` and ``termination``) and ``reachable`` are ``pending`` until achieved, and
are reported as pending or satisfied when the run ends. A property that reads what the
run does not observe (a world variable no observer reports) cannot be decided: it stays
``pending``, with the reason, and is not stepped again.

This is the only module of the runtime that imports the property monitors.
"""

from __future__ import annotations

import itertools
from typing import Mapping, Sequence

from carve.runtime.property_monitors import Monitor, MonitorStatus, monitor_for  # moves to carve.runtime.property_monitors
from carve.model.contracts import BoundModel
from carve.model.expr import Expr
from carve.model.ir import Tree
from carve.model.properties import Property, PropertyKind
from carve.runtime.monitoring.expressions import EvaluationError, Evaluator, World, formula_text, show_values
from carve.runtime.monitoring.facts import TickFacts
from carve.runtime.monitoring.verdicts import PENDING, SATISFIED, Board
from carve.runtime.state import Value
from carve.runtime.status import RUNNING

_STATE = {MonitorStatus.SATISFIED: SATISFIED, MonitorStatus.PENDING: PENDING}


def resource_conflicts(bound: BoundModel, facts: TickFacts) -> tuple[tuple[str, int, int], ...]:
    """(resource, uid_a < uid_b) for every resource two RUNNING leaves hold after the tick."""
    holders: dict[str, list[int]] = {}
    for uid, contract in bound.contracts:
        if contract.resources and facts.after.status[uid] == RUNNING:
            for resource in contract.resources:
                holders.setdefault(resource, []).append(uid)
    return tuple((resource, a, b) for resource in sorted(holders)
                 for a, b in itertools.combinations(sorted(holders[resource]), 2))


class RunView:
    """One observed state as a property monitor reads it."""

    __slots__ = ("evaluator", "facts", "world", "board", "precondition_violations", "resource_conflicts", "_cache")

    def __init__(self, evaluator: Evaluator, facts: TickFacts, world: World,
                 precondition_violations: tuple[int, ...] = (),
                 resource_conflicts: tuple[tuple[str, int, int], ...] = ()) -> None:
        self.evaluator = evaluator
        self.facts = facts
        self.world = world
        self.board: Mapping[str, Value] = dict(facts.after.blackboard)
        self.precondition_violations = precondition_violations
        self.resource_conflicts = resource_conflicts
        self._cache: dict[Expr, bool] = {}

    def holds(self, expr: Expr) -> bool:
        cached = self._cache.get(expr)
        if cached is None:
            cached = self._cache[expr] = self.evaluator.holds(expr, self.world, self.board, self.facts)
        return cached

    @property
    def root(self) -> int:
        return self.facts.root

    @property
    def diverged(self) -> bool:
        return False  # a run's tick that never returns stops the run (the engine's pass limit)


class PropertyMonitors:
    """A monitor per property of ``properties``, with its verdict on ``board``."""

    def __init__(self, tree: Tree, bound: BoundModel, properties: Sequence[Property], board: Board) -> None:
        self.tree = tree
        self.bound = bound
        self.board = board
        self.monitors: list[Monitor] = [monitor_for(prop) for prop in properties]
        self._memories: list[object] = []
        self._undecidable: set[int] = set()  # monitors that could not read a state
        for prop in properties:
            board.add(prop.name)

    def step(self, view: RunView) -> None:
        """Reads the next state: the initial one (``view.facts.tick == 0``) first."""
        tick = view.facts.tick
        first = not self._memories
        for i, monitor in enumerate(self.monitors):
            name = monitor.prop.name
            if i in self._undecidable:
                continue
            try:
                memory = monitor.initial(view) if first else monitor.step(self._memories[i], view)
            except EvaluationError as exc:
                self._undecidable.add(i)
                if first:
                    self._memories.append(None)
                self.board.set(name, PENDING, tick, f"cannot be decided: {exc.message}")
                continue
            if first:
                self._memories.append(memory)
            else:
                self._memories[i] = memory
            status = monitor.status(memory)
            if status is MonitorStatus.VIOLATED:
                if self.board.verdicts[name].state != "violated":
                    culprits = monitor.culprits(view)
                    line = None if culprits else str(monitor.prop.location)
                    self.board.violate(name, tick, self._detail(monitor.prop, view),
                                       culprits[0] if culprits else None, line)
            else:
                self.board.set(name, _STATE[status], tick, self._pending(monitor.prop) if status is
                               MonitorStatus.PENDING else None)

    def _pending(self, prop: Property) -> str:
        if prop.kind is PropertyKind.REACHABLE:
            return "not reached yet"
        if monitor_is_liveness(prop):
            return "liveness: not achieved yet"
        if prop.kind is PropertyKind.TERMINATION:
            return f"the root must finish by tick {prop.within}"
        return f"a response is owed (within {prop.within} ticks)"

    def _detail(self, prop: Property, view: RunView) -> str:
        tree = self.tree
        if prop.kind is PropertyKind.RESOURCE_EXCLUSION:
            return "; ".join(f"{tree.node(a).name} and {tree.node(b).name} both hold {resource}"
                             for resource, a, b in view.resource_conflicts)
        if prop.kind is PropertyKind.PRECONDITIONS:
            parts = []
            for uid in view.precondition_violations:
                contract = self.bound.contract(uid)
                requires = f" '{formula_text(contract.requires, tree)}'" if contract is not None and contract.requires else ""
                parts.append(f"{tree.node(uid).name} started while its requires{requires} was false")
            return "; ".join(parts)
        formula = prop.formula or prop.trigger
        shown = show_values(formula, view.world, view.evaluator) if formula is not None else ""
        what = {PropertyKind.INVARIANT: "no longer holds", PropertyKind.NEVER: "holds",
                PropertyKind.PRECEDENCE: "happened first", PropertyKind.RESPONSE: "was not answered in time",
                PropertyKind.TERMINATION: "the root did not finish in time"}.get(prop.kind, "violated")
        text = f"'{formula_text(formula, tree)}' {what}" if formula is not None and prop.kind is not PropertyKind.TERMINATION \
            else what
        if prop.within is not None and prop.kind in (PropertyKind.RESPONSE, PropertyKind.TERMINATION):
            text += f" (within {prop.within} tick{'s' if prop.within != 1 else ''})"
        return text + (f" ({shown})" if shown else "")

    def undecided(self) -> list[str]:
        """The properties that could not read a state of the run (pending for good)."""
        return [self.monitors[i].prop.name for i in sorted(self._undecidable)]

    def liveness(self) -> list[Property]:
        """The properties a finite run can only leave pending (or satisfy)."""
        return [m.prop for m in self.monitors if monitor_is_liveness(m.prop) or m.prop.kind is PropertyKind.REACHABLE]


def monitor_is_liveness(prop: Property) -> bool:
    return not prop.is_safety
