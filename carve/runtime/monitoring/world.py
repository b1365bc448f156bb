"""The ``world`` monitor: is the observed world one the contracts can speak of?

- the run starts in a state the contracts allow: every variable's observed initial value
  is one of its declared ``initial`` values;
- every observed value is in its variable's domain;
- nothing changes unexplained: between two ticks a world variable may only change when
  an outcome (or a halt) of a leaf of the tick may assign it, or an environment update
  may (the contracts' *frame*). The base arriving at a place while a GoTo runs is
  explained by that GoTo's SUCCESS; a bottle slipping out of a gripper is not;
- the observers can observe it (e.g. the blackboard service is up): when they cannot,
  the last observed values of what they could not read are kept (stale, and not
  checked by the contract monitors), and the monitor is violated.

``WorldObserver`` is what a run needs of the world's side: ``observe()`` the variables.
"""

from __future__ import annotations

from typing import Mapping, Protocol

from carve.model.contracts import BoundModel
from carve.model.world import Domain, Kind, Variable
from carve.runtime.monitoring.verdicts import Board
from carve.runtime.state import Value

NAME = "world"


class ObservationError(Exception):
    """Part of the world could not be observed; ``partial`` holds what could be."""

    def __init__(self, message: str, partial: Mapping[str, Value] | None = None) -> None:
        super().__init__(message)
        self.partial: dict[str, Value] = dict(partial or {})


class WorldObserver(Protocol):
    """The world variables as observed now (:class:`ObservationError` when part of it cannot be)."""

    def observe(self) -> Mapping[str, Value]: ...


def _show(value: Value) -> str:
    return ("true" if value else "false") if isinstance(value, bool) else str(value)


def _contains(domain: Domain, value: Value) -> bool:
    if domain.kind is Kind.INT and isinstance(value, float) and value.is_integer():
        value = int(value)
    return domain.contains(value)


class WorldMonitor:
    """The ``world`` monitor of ``bound``'s variables (see the module's docstring)."""

    def __init__(self, bound: BoundModel | None, board: Board) -> None:
        self.board = board
        self.variables: dict[str, Variable] = {v.name: v for v in bound.world.variables if not v.blackboard} \
            if bound is not None else {}
        self.environment: frozenset[str] = frozenset(
            a.target for update in bound.world.updates for a in update.assignments) if bound is not None else frozenset()
        board.add(NAME)

    def unobserved(self, world: Mapping[str, Value]) -> list[str]:
        """The declared world variables the observers do not report."""
        return [name for name in self.variables if name not in world]

    def initial(self, world: Mapping[str, Value], error: str | None = None) -> None:
        if error is not None:
            self.board.violate(NAME, 0, f"cannot observe the world: {error}")
        for name, variable in self.variables.items():
            if name not in world:
                continue
            value = world[name]
            if not _contains(variable.domain, value):
                self._outside(0, variable, value)
            elif not any(_equal(value, allowed) for allowed in variable.initial):
                allowed = " or ".join(_show(v) for v in variable.initial)
                self.board.violate(NAME, 0, f"the run starts with {name}={_show(value)}; the contracts start it at "
                                            f"{allowed}", line=str(variable.location))

    def on_tick(self, tick: int, previous: Mapping[str, Value], world: Mapping[str, Value], assigned: set[str],
                error: str | None = None, stale: frozenset[str] = frozenset()) -> None:
        """``stale``: the variables the observers could not read (``error`` says why); not checked."""
        if error is not None:
            kept = f" (the last {', '.join(sorted(stale))} kept)" if stale else ""
            self.board.violate(NAME, tick, f"cannot observe the world{kept}: {error}")
        for name, variable in self.variables.items():
            if name not in world or name in stale:
                continue
            value = world[name]
            if not _contains(variable.domain, value):
                self._outside(tick, variable, value)
            elif name in previous and not _equal(previous[name], value) and name not in assigned \
                    and name not in self.environment:
                self.board.violate(NAME, tick, f"{name} changed from {_show(previous[name])} to {_show(value)}, and "
                                               "no outcome of this tick's leaves nor an environment update sets it",
                                   line=str(variable.location))

    def _outside(self, tick: int, variable: Variable, value: Value) -> None:
        self.board.violate(NAME, tick, f"{variable.name} is {_show(value)}, outside its domain {variable.domain}",
                           line=str(variable.location))


def _equal(a: Value, b: Value) -> bool:
    if isinstance(a, bool) or isinstance(b, bool):
        return isinstance(a, bool) and isinstance(b, bool) and a == b
    return a == b
