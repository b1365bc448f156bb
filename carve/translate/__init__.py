"""Tree + contracts + properties -> a finite transition system (one transition per root tick).

Z3 is imported only here and in :mod:`carve.check`.
"""

from carve.translate.build import DEFAULT_PERIOD_MS, pass_estimate, translate
from carve.translate.exprs import Unsupported
from carve.translate.ts import Event, Liveness, TransitionSystem, Var

__all__ = ["translate", "pass_estimate", "DEFAULT_PERIOD_MS", "Unsupported", "TransitionSystem", "Var", "Event",
           "Liveness"]
