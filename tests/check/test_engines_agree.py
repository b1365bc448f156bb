"""On random trees with random contracts every engine agrees with the explicit engine.

The explicit engine (the reference) decides each property; PDR and k-induction must give
the same verdict or UNKNOWN (never the opposite one), BMC the same for violations and
HOLDS_UP_TO for what holds. Every counterexample and witness a symbolic engine reports
replays on the concrete system, and an invariant they prove has no violation in the
explicit graph (that is the agreement on PROVED).
"""

from __future__ import annotations

import os

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from carve.check.explicit import check_explicit
from carve.check.portfolio import check
from carve.check.replay import replay
from carve.check.system import System, tick_cap_for
from carve.check.verdict import Verdict
from carve.model.properties import Property
from tests.check.test_explicit import hangs_allowed, random_property, random_system

#: CARVE_LONG_TESTS=1 runs ten times as many random cases.
SCALE = 10 if os.environ.get("CARVE_LONG_TESTS") else 1
TIMEOUT_S = 20.0
ENGINE = st.sampled_from(("bmc", "kind", "pdr", "auto"))


def _agrees(engine: str, reference: Verdict, verdict: Verdict) -> bool:
    if verdict is Verdict.UNKNOWN:
        return engine != "auto" or reference is Verdict.UNKNOWN  # auto decides what the explicit engine decides
    if engine == "bmc" and verdict is Verdict.HOLDS_UP_TO:
        return reference is Verdict.PROVED
    return verdict is reference


@settings(max_examples=25 * SCALE, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.filter_too_much])
@given(random_system(), random_property(), ENGINE)
def test_every_engine_gives_the_explicit_engines_verdict_or_unknown(system: System, prop: Property,
                                                                     engine: str) -> None:
    with hangs_allowed():
        reference = check_explicit(system, prop, timeout_s=TIMEOUT_S)
    if reference.verdict is Verdict.UNKNOWN:
        return
    result = check(system.tree, system.bound, prop, engine, TIMEOUT_S, system.mode,
                   max_depth=10 if engine == "bmc" else None)
    assert _agrees(engine, reference.verdict, result.verdict), \
        f"{engine}: {result.verdict} ({result.reason}); explicit: {reference.verdict} ({reference.reason})"
    if result.trace is not None:
        replayed = replay(result.trace, system.with_tick_cap(tick_cap_for([prop])), prop)
        assert replayed.confirmed, replayed.message
