"""Reading a solver's model back as observations, named as ``System.observe`` names them."""

from __future__ import annotations

import z3  # type: ignore[import-untyped]

from carve.model.world import Domain
from carve.translate.exprs import concrete
from carve.translate.ts import TransitionSystem, Vars


def decode_observations(ts: TransitionSystem, model: z3.ModelRef, v: Vars) -> dict[str, object]:
    out: dict[str, object] = {}
    names = list(ts.observables)
    for name, value in zip(names, ts.evaluate_all([ts.observables[name] for name in names], model, v)):
        kind = ts.observable_kinds.get(name)
        if isinstance(kind, Domain):
            out[name] = concrete(kind, value)
        elif kind == "bool":
            out[name] = bool(z3.is_true(value))
        else:
            out[name] = int(value.as_long())
    return out
