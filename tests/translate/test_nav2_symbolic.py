"""Nav2's control nodes (PipelineSequence, RecoveryNode, RoundRobin) and decorators
(RateController, SingleTrigger, GoalUpdatedController, GoalUpdater) in the transition system.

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
from tests.translate.gen import Case, cases, goal_updates, world_variables
from tests.translate.test_conformance import MODES, SCALE, check_case


@settings(max_examples=60 * SCALE, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(cases(nav2=True), MODES, st.randoms(use_true_random=False))
def test_the_ts_of_a_tree_with_nav2_nodes_admits_exactly_the_systems_steps(case: Case, mode: TickMode,
                                                                          rng: random.Random) -> None:
    check_case(case, mode, rng)


#: One small tree per node and behaviour, checked on every reachable state. The leaves
#: have no contract (any outcome, RUNNING included); an environment update flips b1, and
#: may set a new goal (and a newer one on the topic: ``goal_update``, for GoalUpdater).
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
    # re-ticked by the PipelineSequence while it holds SUCCESS: 4 ticks of 100 ms to 333 ms
    "rate_controller_waits_for_its_period": "<PipelineSequence><RateController hz='3'><Act name='a' _skipIf='b1'/>"
                                            "</RateController><Act name='b'/></PipelineSequence>",
    "rate_controller_of_the_default_rate_in_a_fallback": "<Fallback><RateController><Act name='a'/></RateController>"
                                                         "<Act name='b'/></Fallback>",
    "rate_controller_that_never_expires": "<PipelineSequence><RateController hz='0'><Act name='a'/></RateController>"
                                          "<Act name='b'/></PipelineSequence>",
    "rate_controller_that_always_expires": "<PipelineSequence><RateController hz='-2'><Act name='a'/>"
                                           "</RateController><Act name='b'/></PipelineSequence>",
    "single_trigger_ticks_once_per_activation": "<PipelineSequence><SingleTrigger><Act name='a' _skipIf='b1'/>"
                                                "</SingleTrigger><Act name='b'/></PipelineSequence>",
    "single_trigger_reset_by_a_reactive_parent": "<ReactiveSequence><SingleTrigger><Act name='a'/></SingleTrigger>"
                                                 "<Act name='b'/></ReactiveSequence>",
    "goal_updated_controller_ticks_on_a_new_goal": "<PipelineSequence><GoalUpdatedController><Act name='a'/>"
                                                   "</GoalUpdatedController><Act name='b' _skipIf='b1'/>"
                                                   "</PipelineSequence>",
    # the subtree's goal is its own, never set: only the activation ticks the child
    "goal_updated_controller_without_the_goal": "<PipelineSequence><SubTree ID='Sub' b1='{b1}'/><Act name='b'/>"
                                                "</PipelineSequence></BehaviorTree><BehaviorTree ID='Sub'>"
                                                "<GoalUpdatedController><Act name='a'/></GoalUpdatedController>",
}


@pytest.mark.parametrize("body", EVERYWHERE.values(), ids=EVERYWHERE.keys())
def test_the_ts_of_each_small_nav2_tree_admits_exactly_the_systems_steps_everywhere(body: str) -> None:
    _check_everywhere(f'<root BTCPP_format="4" main_tree_to_execute="Main"><BehaviorTree ID="Main">{body}'
                      '</BehaviorTree></root>', TickMode.ONCE, goals="Goal" in body)


@pytest.mark.parametrize("mode", [TickMode.ONCE, TickMode.EXACTLY])
@pytest.mark.parametrize("topic", [False, True], ids=["input", "topic"])
def test_the_ts_of_a_goal_updater_admits_exactly_the_systems_steps_everywhere(topic: bool, mode: TickMode) -> None:
    # with goal_update in the world GoalUpdater copies it, else its input
    _check_everywhere('<root BTCPP_format="4" main_tree_to_execute="Main"><BehaviorTree ID="Main">'
                      "<GoalUpdater input_goal='{goal}' output_goal='{loc}'><Act name='a' _skipIf=\"loc == 'c'\"/>"
                      "</GoalUpdater></BehaviorTree></root>", mode, goals=True, topic=topic, flip=False)


def test_the_ts_of_a_bt_cpp_3_tree_with_nav2_nodes_admits_exactly_the_systems_steps_everywhere() -> None:
    # Nav2 Humble runs BT.CPP 3.8: the runtime ticks the same runners there
    _check_everywhere('<root main_tree_to_execute="Main"><BehaviorTree ID="Main"><RecoveryNode number_of_retries="2">'
                      '<Act name="task"/><Act name="fix"/></RecoveryNode></BehaviorTree></root>', TickMode.ROOT)


def _check_everywhere(xml: str, mode: TickMode, goals: bool = False, topic: bool = False, flip: bool = True) -> None:
    """check_case on every reachable state of a small tree, with one TS for all of them
    (check_case rebuilds it only when tickOnce needs more passes); ``goals``, ``topic``:
    the world has the entry goal (goal_update), which the environment may change;
    ``flip``: the environment may flip b1."""
    tree = load_tree_string(xml)
    updates = [update("flip", None, [("b1", "!b1")])] * flip + (goal_updates(topic) if goals else [])
    case = Case(tree, bind(tree, {}, world_variables(goals, topic), updates), xml)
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
