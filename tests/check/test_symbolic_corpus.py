"""Every engine gives the explicit engine's verdict on the shared corpus (tests/check/corpus).

BMC cannot prove: where a proof is expected it must say HOLDS_UP_TO (or, for a
``reachable`` that is unreachable, UNKNOWN with the bound). Every counterexample and
witness the symbolic engines report was replayed on the concrete System by the
portfolio; here the trace is checked to show the claimed verdict once more.
"""

from __future__ import annotations

import pytest

from carve.check.portfolio import check
from carve.check.replay import replay
from carve.check.system import System, tick_cap_for
from carve.check.verdict import Verdict
from carve.model.properties import PropertyKind
from tests.check.corpus import CASES, Case

TIMEOUT_S = 20.0


def _expect(case: Case, engine: str, verdict: Verdict) -> None:
    expected = case.expected
    if engine == "bmc" and expected is Verdict.PROVED and case.prop.kind is not PropertyKind.REACHABLE:
        assert verdict is Verdict.HOLDS_UP_TO, f"{case}: bmc gave {verdict}"
    elif engine == "bmc" and expected is Verdict.VIOLATED and case.prop.kind is PropertyKind.REACHABLE:
        assert verdict is Verdict.UNKNOWN, f"{case}: bmc gave {verdict}"
    else:
        assert verdict is expected, f"{case}: {engine} gave {verdict}, expected {expected}"


@pytest.mark.parametrize("case", CASES, ids=str)
def test_the_explicit_engine_gives_the_expected_verdict(case: Case) -> None:
    t, bound = case.build()
    assert check(t, bound, case.prop, "explicit", TIMEOUT_S, case.mode).verdict is case.expected


@pytest.mark.parametrize("engine", ["bmc", "kind", "pdr", "auto"])
@pytest.mark.parametrize("case", CASES, ids=str)
def test_every_engine_agrees_with_the_explicit_engine(case: Case, engine: str) -> None:
    t, bound = case.build()
    result = check(t, bound, case.prop, engine, TIMEOUT_S, case.mode, max_depth=12 if engine == "bmc" else None)
    _expect(case, engine, result.verdict)
    if result.trace is not None:
        system = System(t, bound, case.mode, tick_cap=tick_cap_for([case.prop]))
        confirmed = replay(result.trace, system, case.prop)
        assert confirmed.confirmed, confirmed.message
