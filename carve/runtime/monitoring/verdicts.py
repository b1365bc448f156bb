"""Verdicts: the state of every runtime monitor, tick by tick, as the trace records them.

A monitor is ``satisfied`` (nothing is wrong so far, nothing is owed), ``pending`` (an
obligation is open: a skill is running and must answer within its bound, a liveness
property has not been achieved yet) or ``violated``. A violation is final: the monitor
stays violated, with the tick, node, XML line and words of its *first* violation; later
ones are counted and reported as :class:`Violation` events all the same.

Details may quote what a skill or an observer said (an error message, a value): the
board keeps at most :data:`~carve.runtime.elide.TRACED` characters of each, saying how
many more there were (:func:`~carve.runtime.elide.elide`); :meth:`Violation.shown` is
the line to print, at most :data:`~carve.runtime.elide.PRINTED` characters of detail.
"""

from __future__ import annotations

from dataclasses import dataclass

from carve.model.ir import Tree
from carve.runtime.elide import PRINTED, TRACED, elide, printable
from carve.runtime.trace import MonitorRecord

SATISFIED, VIOLATED, PENDING = "satisfied", "violated", "pending"
#: The monitor of the executor's timing: periods missed, ticks that came closer than a period.
PERIOD = "period"


@dataclass(frozen=True, slots=True)
class Violation:
    """One thing that went wrong, at a tick (0: the initial state), about a node or not."""

    monitor: str
    tick: int
    detail: str
    node: str | None = None
    line: str | None = None

    def __str__(self) -> str:
        at = f" ({self.line})" if self.line else ""
        return f"{self.monitor} violated at tick {self.tick}: {self.detail}{at}"

    def shown(self, limit: int = PRINTED) -> str:
        """The violation as a line to print: at most ``limit`` characters of its detail (:func:`printable`)."""
        at = f" ({printable(self.line)})" if self.line else ""
        return f"{self.monitor} violated at tick {self.tick}: {printable(self.detail, limit)}{at}"


class Verdict:
    """One monitor's state; ``since`` is the tick it entered that state."""

    __slots__ = ("name", "state", "since", "node", "line", "detail", "violations")

    def __init__(self, name: str, state: str = SATISFIED, since: int = 0) -> None:
        self.name = name
        self.state = state
        self.since = since
        self.node: str | None = None
        self.line: str | None = None
        self.detail: str | None = None
        self.violations = 0

    def record(self) -> MonitorRecord:
        return MonitorRecord(self.name, self.state, self.since, self.node, self.line, self.detail)

    def summary_line(self, pending_at_end: bool = False) -> str:
        """The verdict's line in a run's summary; ``pending_at_end``: a liveness property
        still waiting when the run ended (what it waits for, not since when)."""
        detail = ""
        if self.state == VIOLATED:
            more = f" (+{self.violations - 1} more)" if self.violations > 1 else ""
            at = f" ({self.line})" if self.line else ""
            detail = f" at tick {self.since}: {printable(self.detail or '')}{at}{more}"
        elif self.state == PENDING:
            detail = f" ({printable(self.detail or '')} when the run ended)" if pending_at_end \
                else f" since tick {self.since}" + (f": {printable(self.detail)}" if self.detail else "")
        return f"  {self.state:<9} {self.name}{detail}"


class Board:
    """The verdicts of every monitor of a run, in the order they were added."""

    def __init__(self, tree: Tree) -> None:
        self.tree = tree
        self.verdicts: dict[str, Verdict] = {}
        self.events: list[Violation] = []  # every violation, in order

    def add(self, name: str, state: str = SATISFIED) -> None:
        if name not in self.verdicts:
            self.verdicts[name] = Verdict(name, state)

    def set(self, name: str, state: str, tick: int, detail: str | None = None) -> None:
        """Satisfied or pending (a violated monitor stays violated)."""
        verdict = self.verdicts[name]
        if verdict.state == VIOLATED:
            return
        if verdict.state != state:
            verdict.state, verdict.since = state, tick
        verdict.detail = elide(detail, TRACED) if detail is not None else None

    def violate(self, name: str, tick: int, detail: str, uid: int | None = None, line: str | None = None) -> Violation:
        """Records a violation about node ``uid`` (its XML line), or at ``line``."""
        node = None
        detail = elide(detail, TRACED)
        if uid is not None:
            found = self.tree.node(uid)
            node, line = found.name, line or str(found.location)
        event = Violation(name, tick, detail, node, line)
        verdict = self.verdicts[name]
        verdict.violations += 1
        if verdict.state != VIOLATED:
            verdict.state, verdict.since = VIOLATED, tick
            verdict.node, verdict.line, verdict.detail = node, line, detail
        self.events.append(event)
        return event

    def records(self) -> tuple[MonitorRecord, ...]:
        return tuple(verdict.record() for verdict in self.verdicts.values())

    def violated(self) -> list[Verdict]:
        return [v for v in self.verdicts.values() if v.state == VIOLATED]
