"""Nav2's control nodes (PipelineSequence, RecoveryNode, RoundRobin) in the transition system.

The TS must admit exactly the concrete System's steps (whose runners are
:mod:`carve.runtime.nodes.nav2`): on random trees with the Nav2 nodes, on one small tree
per node in every state it reaches, and end to end, where the symbolic engines must give
the explicit engine's verdicts on a Nav2-style tree.
"""

from __future__ import annotations

import random

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from carve.check.explicit import check_explicit
from carve.check.portfolio import check
from carve.check.replay import replay
from carve.check.system import System, SystemState, tick_cap_for
from carve.check.verdict import Verdict
from carve.errors import CarveError
from carve.model.properties import PropertyKind
from carve.model.xml_loader import load_tree_string
from carve.runtime.machine import TickMode
from tests.check import bind, boolean, contract, prop, update
from tests.translate.gen import Case, cases, world_variables
from tests.translate.test_conformance import MODES, SCALE, check_case


@settings(max_examples=60 * SCALE, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(cases(nav2=True), MODES, st.randoms(use_true_random=False))
def test_the_ts_of_a_tree_with_nav2_nodes_admits_exactly_the_systems_steps(case: Case, mode: TickMode,
                                                                          rng: random.Random) -> None:
    check_case(case, mode, rng)


#: One small tree per node and behaviour, checked on every reachable state. The leaves
#: have no contract (any outcome, RUNNING included); an environment update flips b1.
EVERYWHERE = {
    "pipeline_sequence_reticks_earlier_children": "<PipelineSequence><Act name='a'/><Act name='b' _skipIf='b1'/>"
                                                  "<Act name='c'/></PipelineSequence>",
    "pipeline_sequence_of_skipped_children": "<PipelineSequence><Act name='a' _skipIf='b1'/>"
                                             "<Sequence><Act name='b' _skipIf='b1'/></Sequence></PipelineSequence>",
    "recovery_node_retries_within_the_tick": "<RecoveryNode number_of_retries='2'><Act name='task'/>"
                                             "<Act name='fix' _while='!b1'/></RecoveryNode>",
    "recovery_node_with_skipped_children": "<RecoveryNode number_of_retries='1'>"
                                           "<Sequence><Act name='task' _skipIf='b1'/></Sequence>"
                                           "<Sequence><Act name='fix' _skipIf='b1'/><Act name='fix2'/></Sequence>"
                                           "</RecoveryNode>",
    "round_robin_takes_turns": "<RoundRobin><Act name='a'/><Act name='b' _skipIf='b1'/><Act name='c'/></RoundRobin>",
    "round_robin_of_skipped_children": "<RoundRobin><Sequence><Act name='a' _skipIf='b1'/></Sequence>"
                                       "<Act name='b' _skipIf='b1'/></RoundRobin>",
}


@pytest.mark.parametrize("body", EVERYWHERE.values(), ids=EVERYWHERE.keys())
def test_the_ts_of_each_small_nav2_tree_admits_exactly_the_systems_steps_everywhere(body: str) -> None:
    _check_everywhere(f'<root BTCPP_format="4" main_tree_to_execute="Main"><BehaviorTree ID="Main">{body}'
                      '</BehaviorTree></root>', TickMode.ONCE)


def test_the_ts_of_a_bt_cpp_3_tree_with_nav2_nodes_admits_exactly_the_systems_steps_everywhere() -> None:
    # Nav2 Humble runs BT.CPP 3.8: the runtime ticks the same runners there
    _check_everywhere('<root main_tree_to_execute="Main"><BehaviorTree ID="Main"><RecoveryNode number_of_retries="2">'
                      '<Act name="task"/><Act name="fix"/></RecoveryNode></BehaviorTree></root>', TickMode.ROOT)


def _check_everywhere(xml: str, mode: TickMode) -> None:
    """check_case on every reachable state of a small tree, with one TS for all of them
    (check_case rebuilds it only when tickOnce needs more passes)."""
    tree = load_tree_string(xml)
    case = Case(tree, bind(tree, {}, world_variables(), [update("flip", None, [("b1", "!b1")])]), xml)
    states, raising = _reachable(System(case.tree, case.bound))
    assert check_case(case, mode, random.Random(0), states=states) == len(states) - raising


def _reachable(system: System) -> tuple[list[SystemState], int]:
    """Every state the System reaches, and how many of them it raises from."""
    states, frontier = list(system.initial_states()), list(system.initial_states())
    raising = 0
    while frontier and len(states) < 400:
        try:
            successors = [after for _, after in system.successors(frontier.pop()) if not after.observation.diverged]
        except CarveError:  # check_case checks that the TS has an error step there
            raising += 1
            continue
        fresh = [after for after in successors if after not in states]
        states += fresh
        frontier += fresh
    assert len(states) < 400, "the test tree has more states than it can afford"
    return states, raising


#: Nav2's navigate-with-recovery pattern: replan while following the path, and when that
#: fails, one recovery (the turn of clearing the costmap or spinning) and a retry.
NAVIGATE = """<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <RecoveryNode number_of_retries="1" name="navigate_recovery">
      <PipelineSequence name="navigate_with_replanning">
        <ComputePathToPose name="plan"/>
        <FollowPath name="follow"/>
      </PipelineSequence>
      <RoundRobin name="recovery_actions">
        <ClearEntireCostmap name="clear"/>
        <Spin name="spin"/>
      </RoundRobin>
    </RecoveryNode>
  </BehaviorTree>
  <TreeNodesModel>
    <Action ID="ComputePathToPose"/><Action ID="FollowPath"/><Action ID="ClearEntireCostmap"/><Action ID="Spin"/>
  </TreeNodesModel>
</root>"""


def _navigate() -> System:
    tree = load_tree_string(NAVIGATE)
    contracts = {
        "ComputePathToPose": contract("ComputePathToPose", can_run=False,
                                      outcomes=[("SUCCESS", "!blocked", [("path", "true")]),
                                                ("FAILURE", "blocked", [])]),
        "FollowPath": contract("FollowPath", max_ticks=2,
                               outcomes=[("SUCCESS", "path && !blocked", []), ("FAILURE", "blocked", [])]),
        "ClearEntireCostmap": contract("ClearEntireCostmap", can_run=False,
                                       outcomes=[("SUCCESS", None, [("blocked", "false")]), ("FAILURE", None, [])]),
        "Spin": contract("Spin", max_ticks=1, outcomes=[("SUCCESS", None, [])]),
    }
    variables = [boolean("blocked", False, True), boolean("path")]
    updates = [update("obstacle", None, [("blocked", "true")])]
    return System(tree, bind(tree, contracts, variables, updates), TickMode.ONCE)


NAVIGATE_PROPERTIES = {
    # the recovery runs only once the task has been halted
    "holds": prop(PropertyKind.NEVER, "task_and_recovery_apart",
                  formula_text="running(follow) && (running(clear) || running(spin))"),
    # a failed follow, a cleared costmap and the follow again, all in one tick
    "violated": prop(PropertyKind.NEVER, "no_follow_with_clear", formula_text="ticked(follow) && ticked(clear)"),
}


@pytest.mark.parametrize("engine", ["bmc", "kind", "pdr"])
@pytest.mark.parametrize("which", NAVIGATE_PROPERTIES.keys())
def test_the_symbolic_engines_give_the_explicit_engines_verdict_on_a_nav2_tree(engine: str, which: str) -> None:
    system = _navigate()
    invariant = NAVIGATE_PROPERTIES[which]
    reference = check_explicit(system, invariant, timeout_s=60)
    assert reference.verdict is (Verdict.PROVED if which == "holds" else Verdict.VIOLATED), reference.reason
    result = check(system.tree, system.bound, invariant, engine, 60, system.mode,
                   max_depth=12 if engine == "bmc" else None)
    expected = Verdict.HOLDS_UP_TO if engine == "bmc" and reference.verdict is Verdict.PROVED else reference.verdict
    assert result.verdict is expected, f"{engine}: {result.verdict} ({result.reason})"
    if result.trace is not None:
        replayed = replay(result.trace, system.with_tick_cap(tick_cap_for([invariant])), invariant)
        assert replayed.confirmed, replayed.message
