"""``carve verify``: every property of a tree decided by the chosen engine.

``auto`` runs the explicit engine first, on one graph shared by every property, within a
state limit and a share of each property's time; the properties it cannot decide there
(the graph is too big) go to the symbolic portfolio (:func:`carve.check.portfolio.check`).
Every other engine decides each property on its own.
"""

from __future__ import annotations

from typing import Sequence

from carve.check.explicit import check_all
from carve.check.portfolio import AUTO_EXPLICIT_SHARE, AUTO_EXPLICIT_STATES, ENGINES, check, renamed
from carve.check.system import System
from carve.check.verdict import CheckResult, Verdict
from carve.errors import CarveError
from carve.model.contracts import BoundModel
from carve.model.ir import Tree
from carve.model.properties import Property
from carve.runtime.machine import TickMode


def verify(tree: Tree, bound: BoundModel, props: Sequence[Property], *, engine: str = "auto",
           timeout_s: float = 30.0, mode: TickMode = TickMode.ONCE, period_ms: int = 100) -> list[CheckResult]:
    """One result per property, in order; ``timeout_s`` [s] applies to each property."""
    if engine not in ENGINES:
        raise CarveError(f"unknown engine '{engine}'", found=engine, choices=ENGINES)
    system = System(tree, bound, mode, period_ms)
    if engine == "explicit":
        return check_all(system, props, timeout_s=timeout_s)
    if engine != "auto":
        return [check(tree, bound, prop, engine, timeout_s, mode, period_ms=period_ms) for prop in props]
    first = check_all(system, props, timeout_s=timeout_s * AUTO_EXPLICIT_SHARE, max_states=AUTO_EXPLICIT_STATES,
                      give_up=True)
    results = []
    for prop, result in zip(props, first):
        if result.verdict is Verdict.UNKNOWN:
            later = check(tree, bound, prop, "auto", timeout_s * (1 - AUTO_EXPLICIT_SHARE), mode,
                          period_ms=period_ms, explicit=False)
            results.append(renamed(later, later.engine, f"{later.reason} (explicit engine: {result.reason})",
                                   seconds=later.seconds + result.seconds))
        else:
            results.append(renamed(result, "auto:explicit"))
    return results
