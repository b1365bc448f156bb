"""Verdicts: what an engine concluded about one property.

- ``PROVED``: the property holds on every (fair) path. For a ``reachable`` property it
  means *reachable*: the result carries a witness trace reaching the formula (shown as
  REACHABLE, see :attr:`CheckResult.label`).
- ``VIOLATED``: a counterexample exists; the result carries it (a finite trace for a
  safety property, a lasso for a liveness one). For ``reachable`` it means that no
  reachable state satisfies the formula (no trace: there is nothing to show; shown as
  UNREACHABLE).
- ``HOLDS_UP_TO``: no violation within ``bound`` root ticks, and no proof beyond.
- ``UNKNOWN``: the engine could not decide (a limit, a timeout, a solver's unknown);
  ``reason`` says why. An UNKNOWN is never a pass.
"""

from __future__ import annotations

import builtins
import enum
from dataclasses import dataclass

from carve.model.properties import Property, PropertyKind
from carve.runtime.trace import Trace


#: The engines of ``carve verify --engine`` (see :mod:`carve.check.portfolio`).
ENGINES = ("auto", "explicit", "bmc", "kind", "pdr")

class Verdict(enum.Enum):
    PROVED = "proved"
    VIOLATED = "violated"
    HOLDS_UP_TO = "holds_up_to"
    UNKNOWN = "unknown"


@dataclass(frozen=True)
class CheckResult:
    """One property's verdict, with the counterexample or witness and the effort spent.

    ``bound`` is the number of root ticks that were checked completely when the result
    is bounded (HOLDS_UP_TO, or UNKNOWN after a limit); ``states`` the number of
    distinct system states the engine explored (None when it does not count states).
    """

    property: Property
    verdict: Verdict
    engine: str
    trace: Trace | None = None
    bound: int | None = None
    reason: str = ""
    seconds: float = 0.0
    states: int | None = None

    @builtins.property
    def label(self) -> str:
        """The verdict as reports show it: REACHABLE or UNREACHABLE for a ``reachable``
        property (its PROVED and VIOLATED), else the verdict's name (``HOLDS_UP_TO``...)."""
        if self.property.kind is PropertyKind.REACHABLE:
            if self.verdict is Verdict.PROVED:
                return "REACHABLE"
            if self.verdict is Verdict.VIOLATED:
                return "UNREACHABLE"
        return self.verdict.name

    @builtins.property
    def passed(self) -> bool:
        """True only for PROVED: bounded results, unknowns and timeouts never pass."""
        return self.verdict is Verdict.PROVED
