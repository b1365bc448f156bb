"""Reading a solver's model back as observations, named as ``System.observe`` names them."""

from __future__ import annotations

import z3  # type: ignore[import-untyped]

from carve.model.world import Domain
from carve.translate.exprs import concrete
from carve.translate.ts import TransitionSystem, Vars


def decode_observations(ts: TransitionSystem, model: z3.ModelRef, v: Vars) -> dict[str, object]:
    out: dict[str, object] = {}
    for name, term in ts.observables.items():
        value = model.eval(ts.at(term, v), model_completion=True)
        kind = ts.observable_kinds.get(name)
        if isinstance(kind, Domain):
            out[name] = concrete(kind, value)
        elif kind == "bool":
            out[name] = bool(z3.is_true(value))
        else:
            out[name] = int(value.as_long())
    return out
