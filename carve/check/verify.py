"""``carve verify``: every property of a tree decided by the chosen engine."""

from __future__ import annotations

from typing import Sequence

from carve.check.explicit import check_all
from carve.check.system import System
from carve.check.verdict import CheckResult
from carve.model.contracts import BoundModel
from carve.model.ir import Tree
from carve.model.properties import Property
from carve.runtime.machine import TickMode


def verify(tree: Tree, bound: BoundModel, props: Sequence[Property], *, engine: str = "auto",
           timeout_s: float = 30.0, mode: TickMode = TickMode.ONCE, period_ms: int = 100) -> list[CheckResult]:
    """One result per property, in order; ``timeout_s`` [s] applies to each property."""
    return check_all(System(tree, bound, mode, period_ms), props, timeout_s=timeout_s)
