"""Properties: what must hold of a tree running against its contracts.

A properties file names the contracts it uses and lists properties. Formulas are
carve's expression language (BT.CPP script syntax, no assignments) over:

- world variables and typed blackboard entries, by name;
- node observables, the node named by instance name, uid or path, each about the last
  root tick (every engine, the run monitors and replay read them alike):

  - ``ticked(n)``: n's own tick ran (BT.CPP called its ``tick()``): it was executed and
    no pre-condition (``_failureIf _successIf _skipIf _while``) decided its result. For a
    leaf: its skill was asked for an answer.
  - ``started(n)``: n was ticked while IDLE (for a leaf, its contract's ``requires`` is
    checked then); a node a pre-condition decides is neither ticked nor started.
  - ``skipped(n)``: n returned SKIPPED at least once (a ``_skipIf``/``_while``
    pre-condition, or its own tick, e.g. a Sequence whose children were all skipped).
  - ``halted(n)``: n was halted while RUNNING.
  - ``running(n)``: n is RUNNING after the tick.
  - ``status(n)``: the status n returned the last time it was executed in this root
    tick (pre-condition results included), else its stored status: RUNNING stays
    RUNNING, otherwise IDLE.
- ``root`` (the status the root tick returned), ``tick`` (root ticks so far, from 1);
- the status names IDLE, RUNNING, SUCCESS, FAILURE, SKIPPED.

Formulas are evaluated after each root tick (the initial state, before any tick, has
``tick == 0``, ``root == IDLE`` and no node ticked).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

from carve.errors import SourceLocation
from carve.model.expr import Expr


class PropertyKind(enum.Enum):
    INVARIANT = "invariant"  # formula holds in every reachable state
    NEVER = "never"  # formula holds in no reachable state
    REACHABLE = "reachable"  # some reachable state satisfies formula (a witness is printed)
    EVENTUALLY = "eventually"  # on every (fair) path, formula holds at some point
    RESPONSE = "response"  # whenever trigger, eventually response (within N ticks if given)
    PRECEDENCE = "precedence"  # no trigger before response: trigger never holds until response has held
    TERMINATION = "termination"  # on every (fair) path the root returns SUCCESS or FAILURE
    RESOURCE_EXCLUSION = "resource_exclusion"  # added by carve: no resource held by two RUNNING leaves
    PRECONDITIONS = "preconditions"  # added by carve: no leaf starts while its `requires` is false


@dataclass(frozen=True, slots=True)
class Fairness:
    """An assumption that restricts the paths liveness is checked on.

    ``eventually_succeeds: leaf`` - a leaf that is ticked infinitely often returns
    SUCCESS infinitely often (a retried skill eventually succeeds). ``infinitely_often:
    formula`` - the formula holds infinitely often on every path considered.
    """

    kind: str  # "eventually_succeeds" | "infinitely_often"
    leaf: str | None
    formula: Expr | None
    location: SourceLocation


@dataclass(frozen=True, slots=True)
class Property:
    name: str
    kind: PropertyKind
    description: str
    formula: Expr | None  # INVARIANT, NEVER, REACHABLE, EVENTUALLY
    trigger: Expr | None  # RESPONSE ("whenever"), PRECEDENCE ("no ... before")
    response: Expr | None  # RESPONSE ("eventually"), PRECEDENCE ("before")
    within: int | None  # RESPONSE / TERMINATION bound in root ticks
    fairness: tuple[Fairness, ...]
    location: SourceLocation

    @property
    def is_safety(self) -> bool:
        """True when a finite trace can violate it (monitors can check it at run time)."""
        if self.kind in (PropertyKind.RESPONSE, PropertyKind.TERMINATION):
            return self.within is not None
        return self.kind not in (PropertyKind.EVENTUALLY, PropertyKind.REACHABLE)


@dataclass(frozen=True, slots=True)
class PropertySet:
    contracts: tuple[str, ...]  # contract files, relative to the properties file
    properties: tuple[Property, ...]
    file: str
