"""A symbolic counterexample is replayed along its own leaf events, not found by search.

A Sequence of 17 ForceSuccess(Set) leaves branches into 2^17 = 131,072 ways in one tick,
more than the concrete replay may search (GUIDED_MAX_RUNS). BMC's path carries the leaf
events of each tick, so the replay follows them and confirms the violation at once.
"""

from __future__ import annotations

from carve.check.portfolio import check
from carve.check.replay import GUIDED_MAX_RUNS
from carve.check.verdict import Verdict
from carve.model.properties import PropertyKind
from tests.check import bind, boolean, contract, prop
from tests.runtime.trees import tree

LEAVES = 17


def test_a_bmc_counterexample_in_a_tick_that_branches_beyond_the_search_limit_replays() -> None:
    assert 2 ** LEAVES > GUIDED_MAX_RUNS
    body = "".join(f'<ForceSuccess><Set{i} name="set{i}"/></ForceSuccess>' for i in range(LEAVES))
    t = tree(f"<Sequence>{body}</Sequence>")
    contracts = {f"Set{i}": contract(f"Set{i}", can_run=False,
                                     outcomes=[("SUCCESS", None, [(f"v{i}", "true")]), ("FAILURE", None, [])])
                 for i in range(LEAVES)}
    bound = bind(t, contracts, [boolean(f"v{i}") for i in range(LEAVES)])
    never_all = prop(PropertyKind.INVARIANT, formula_text=" || ".join(f"!v{i}" for i in range(LEAVES)))
    result = check(t, bound, never_all, "bmc", 60.0)
    assert result.verdict is Verdict.VIOLATED, result.reason
    assert result.trace is not None and len(result.trace.steps) == 2
    assert [event.outcome for event in result.trace.steps[1].passes[0]] == ["S"] * LEAVES
