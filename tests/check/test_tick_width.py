"""The width of the first tick: a lower bound of its runs, known before exploring it, that
lets ``auto`` skip an enumeration that cannot finish (BehaVerify's checklist: 2^n runs)."""

from __future__ import annotations

import time

import pytest
from hypothesis import HealthCheck, given, settings, target

from carve.check.explicit import ExplicitGraph, LimitReached
from carve.check.system import System
from carve.check.tick_width import first_tick_width
from carve.check.verdict import Verdict
from carve.check.verify import verify
from carve.model.contracts import LeafKind
from carve.model.properties import PropertyKind
from tests.check import bind, contract, prop, update, boolean
from tests.runtime.trees import tree
from tests.translate.gen import Case, cases

#: an action that answers SUCCESS or FAILURE within the tick, whatever the state
CHECK = contract("Check", can_run=False, outcomes=(("SUCCESS", None, ()), ("FAILURE", None, ())))


def _checklist(n: int) -> str:
    """BehaVerify's checklist: n Fallbacks of a free check and a backup that always succeeds."""
    items = [f'<Fallback name="sel{i}"><Action ID="Check" name="check{i}"/><AlwaysSuccess name="backup{i}"/>'
             "</Fallback>" for i in range(n)]
    while len(items) > 1:
        items = [f"<Sequence>{a}{b}</Sequence>" for a, b in zip(items[::2], items[1::2])] + items[len(items) // 2 * 2:]
    return items[0]


def test_every_check_of_behaverifys_checklist_is_ticked_in_every_run_so_n_checks_give_2_to_the_n_runs() -> None:
    checklist = tree(_checklist(8))
    width = first_tick_width(checklist, bind(checklist, {"Check": CHECK}))
    assert width.runs == 2 ** 8
    assert [leaf.name for leaf in width.leaves] == [f"check{i}" for i in range(8)]
    assert width.describe().startswith("the first tick alone has at least 2^8 runs: 8 leaves ticked in every run")


def test_a_check_that_stops_its_sequence_when_it_fails_leaves_the_later_ones_unforced() -> None:
    # carve's own checklist: a failed item ends the Sequence, so a tick has n+1 runs, not 2^n
    body = "<Sequence>" + "".join(f'<Action ID="Check" name="c{i}"/>' for i in range(6)) + "</Sequence>"
    width = first_tick_width(tree(body), bind(tree(body), {"Check": CHECK}))
    assert (width.runs, [leaf.name for leaf in width.leaves]) == (2, ["c0"])


def test_a_condition_that_answers_by_its_returns_is_no_choice_and_an_environment_update_is_one() -> None:
    body = '<Sequence><Condition ID="Is" name="is"/><Action ID="Check" name="c"/></Sequence>'
    is_set = contract("Is", kind=LeafKind.CONDITION, returns="w")
    bound = bind(tree(body), {"Is": is_set, "Check": CHECK}, [boolean("w", False)],
                 [update("flip", None, (("w", "!w"),)), update("always", None, (("w", "true"),), always=True)])
    width = first_tick_width(tree(body), bound)
    assert (width.runs, width.leaves, width.updates) == (2, (), 1)  # c is reached only when w holds


def test_below_a_node_whose_first_tick_it_does_not_know_no_leaf_counts_as_always_ticked() -> None:
    body = ('<Parallel success_count="1" failure_count="1"><Action ID="Check" name="a"/>'
            '<Action ID="Check" name="b"/></Parallel>')
    assert first_tick_width(tree(body), bind(tree(body), {"Check": CHECK})).runs == 1


def test_inverters_and_forced_results_carry_what_a_child_may_return() -> None:
    # ForceFailure makes the first item always fail, so the Fallback always ticks the second
    body = ('<Fallback><ForceFailure><Action ID="Check" name="a"/></ForceFailure>'
            '<Inverter><Inverter><Action ID="Check" name="b"/></Inverter></Inverter></Fallback>')
    width = first_tick_width(tree(body), bind(tree(body), {"Check": CHECK}))
    assert [leaf.name for leaf in width.leaves] == ["a", "b"]


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(cases(max_leaves=5))
def test_the_bound_never_exceeds_the_runs_the_explicit_engine_enumerates_in_the_first_tick(case: Case) -> None:
    system = System(case.tree, case.bound)
    width = first_tick_width(case.tree, case.bound)
    target(float(width.runs))  # towards trees whose bound says something
    for state in system.initial_states():
        assert width.runs <= len(system.successors(state))


def test_auto_gives_a_checklist_too_wide_to_enumerate_to_the_symbolic_engines_and_says_so() -> None:
    checklist = tree(_checklist(24))
    bound = bind(checklist, {"Check": CHECK})
    holds = prop(PropertyKind.INVARIANT, "holds", formula_text="status(check3) != FAILURE || ticked(backup3)")
    fails = prop(PropertyKind.INVARIANT, "fails", formula_text="status(check3) != FAILURE || !ticked(backup3)")
    proved, violated = verify(checklist, bound, [holds, fails], timeout_s=60)
    assert (proved.verdict, violated.verdict) == (Verdict.PROVED, Verdict.VIOLATED)
    assert "explicit engine not tried: the first tick alone has at least 2^24 runs" in proved.reason


def test_the_never_ticked_lint_does_not_explore_a_tree_whose_first_tick_is_too_wide(
        monkeypatch: pytest.MonkeyPatch) -> None:
    import carve.check.lints as lints

    def explore(*args: object) -> list[lints.Lint]:
        raise AssertionError("the lint explored a tick of 2^24 runs")

    monkeypatch.setattr(lints, "_never_ticked", explore)
    checklist = tree(_checklist(24))
    bound = bind(checklist, {"Check": CHECK})
    assert lints.lint(checklist, bound, System(checklist, bound)) == []


def _wide_graph(n: int) -> ExplicitGraph:
    checklist = tree(_checklist(n))
    return ExplicitGraph(System(checklist, bind(checklist, {"Check": CHECK})))


def test_the_explicit_search_gives_up_at_once_when_the_states_already_waiting_cannot_be_expanded_in_time() -> None:
    graph = _wide_graph(8)
    (initial,) = graph.initial
    assert len(graph.successors(initial)) == 2 ** 8  # one expansion, 256 states found
    graph._expand_s = 2.0  # as if that expansion had taken 2 s: 256 more would take 512 s
    graph.deadline = time.monotonic() + 10.0
    with pytest.raises(LimitReached, match=r"would not finish in time: 256 states wait, at least 512 s"):
        graph.check_time()


def test_the_explicit_search_goes_on_when_the_waiting_states_fit_in_the_time_left() -> None:
    graph = _wide_graph(8)
    (initial,) = graph.initial
    graph.successors(initial)
    graph._expand_s = 2.0
    graph.deadline = time.monotonic() + 600.0
    graph.check_time()  # 512 s needed, 600 s left: no forecast stops it
    graph._expand_s = 0.5
    graph.deadline = time.monotonic() + 5.0
    graph.check_time()  # under FORECAST_AFTER_S of expansions: too little to forecast from

