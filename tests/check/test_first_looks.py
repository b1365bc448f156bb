"""``auto``'s first looks, before any graph or transition system: effect induction, and
carve's own properties that the contracts alone settle."""

from __future__ import annotations

from carve.check.verdict import Verdict
from carve.check.verify import verify
from carve.model.properties import PropertyKind
from tests.check import bind, contract, integer, prop
from tests.runtime.trees import tree

GRASP = contract("Grasp", can_run=True, max_ticks=2, resources=("right_arm",))
FIND = contract("Find", can_run=True, max_ticks=2, resources=("camera",), requires="n < 3")
COUNT = contract("Count", can_run=False, outcomes=(("SUCCESS", "n < 3", (("n", "n + 1"),)), ("FAILURE", None, ())))


def test_resource_exclusion_holds_by_the_contracts_when_no_resource_is_held_by_two_leaves() -> None:
    body = ('<Parallel success_count="2" failure_count="1"><Action ID="Grasp" name="g"/><Action ID="Find" name="f"/>'
            "</Parallel>")
    bound = bind(tree(body), {"Grasp": GRASP, "Find": FIND}, [integer("n", 0, 3, 0)])
    [result] = verify(tree(body), bound, [prop(PropertyKind.RESOURCE_EXCLUSION, "resource_exclusion")])
    assert (result.verdict, result.engine) == (Verdict.PROVED, "auto:contracts")
    assert "no resource is held by two leaves' contracts" in result.reason


def test_two_leaves_that_hold_one_arm_are_left_to_the_engines_which_find_them_running_together() -> None:
    body = ('<Parallel success_count="2" failure_count="1"><Action ID="Grasp" name="a"/><Action ID="Grasp" name="b"/>'
            "</Parallel>")
    bound = bind(tree(body), {"Grasp": GRASP})
    [result] = verify(tree(body), bound, [prop(PropertyKind.RESOURCE_EXCLUSION, "resource_exclusion")])
    assert (result.verdict, result.engine) == (Verdict.VIOLATED, "auto:explicit")


def test_preconditions_hold_by_the_contracts_only_when_no_contract_has_one() -> None:
    body = '<Sequence><Action ID="Grasp" name="g"/><Action ID="Find" name="f"/></Sequence>'
    preconditions = prop(PropertyKind.PRECONDITIONS, "contract_preconditions")
    [with_one] = verify(tree(body), bind(tree(body), {"Grasp": GRASP, "Find": FIND}, [integer("n", 0, 3, 0)]),
                        [preconditions])
    assert with_one.engine != "auto:contracts"
    [without] = verify(tree(body), bind(tree(body), {"Grasp": GRASP, "Find": GRASP}), [preconditions])
    assert (without.verdict, without.engine) == (Verdict.PROVED, "auto:contracts")


def test_an_invariant_over_the_world_that_every_effect_keeps_is_proved_before_any_graph_is_built() -> None:
    body = '<KeepRunningUntilFailure><Action ID="Count" name="c"/></KeepRunningUntilFailure>'
    bound = bind(tree(body), {"Count": COUNT}, [integer("n", 0, 3, 0)])
    [result] = verify(tree(body), bound, [prop(PropertyKind.INVARIANT, "in_range", formula_text="n <= 3")])
    assert (result.verdict, result.engine) == (Verdict.PROVED, "auto:effects")
