"""Nav2's decorators end to end: the symbolic engines against the explicit engine.

One small tree per decorator (RateController, SingleTrigger, GoalUpdatedController,
GoalUpdater), each with a property that holds and one violated at a known tick. A
translation that got the decorator wrong makes one of the two differ: the property
that holds is violated, or the violated one holds, or at another tick. Each case has
the explicit engine's counterexample next to it. DistanceController, SpeedController
and a RateController whose rate is an entry are refused: UNKNOWN from the symbolic
engines, with the node and the reason, and ``auto`` decides with the explicit engine.
"""

from __future__ import annotations

from dataclasses import dataclass

import pytest

from carve.check.explicit import check_explicit
from carve.check.portfolio import check
from carve.check.replay import replay
from carve.check.system import System, tick_cap_for
from carve.check.verdict import Verdict
from carve.model.contracts import Contract
from carve.model.properties import Property, PropertyKind
from carve.model.world import EnvironmentUpdate, Variable
from carve.model.xml_loader import load_tree_string
from carve.runtime.machine import TickMode
from tests.check import bind, boolean, contract, integer, prop, update
from tests.translate.gen import _board_enum


def _xml(body: str, actions: tuple[str, ...]) -> str:
    model = "".join(f'<Action ID="{a}"/>' for a in actions)
    return (f'<root BTCPP_format="4" main_tree_to_execute="Main"><BehaviorTree ID="Main">{body}</BehaviorTree>'
            f"<TreeNodesModel>{model}</TreeNodesModel></root>")


#: Follows the path for ever: the PipelineSequences below never end, so their first
#: child is re-ticked while it holds its last status.
FOLLOW = contract("Follow", can_run=True, outcomes=())


@dataclass(frozen=True)
class Case:
    xml: str
    contracts: dict[str, Contract]
    variables: tuple[Variable, ...]
    updates: tuple[EnvironmentUpdate, ...]
    holds: Property
    violated: Property
    violated_at: int  # the tick of the shortest counterexample

    def system(self) -> System:
        tree = load_tree_string(self.xml)
        return System(tree, bind(tree, self.contracts, self.variables, self.updates), TickMode.ONCE)


CASES: dict[str, Case] = {
    # hz=3: a period of 333 ms, 4 ticks of 100 ms. The environment ages the path by one
    # each tick; Replan notes the age (gap) and renews it.
    #   1 replan:S (gap 1) follow:R   2 follow:R   3 follow:R   4 follow:R
    #   5 replan:S (gap 4) follow:R   -> "gap < 5" violated at tick 5
    # Every replan after the first comes 4 ticks after the one before: "gap < 4" never.
    "rate_controller": Case(
        _xml('<PipelineSequence><RateController hz="3" name="rate"><Replan name="replan"/></RateController>'
             '<Follow name="follow"/></PipelineSequence>', ("Replan", "Follow")),
        {"Replan": contract("Replan", can_run=False, outcomes=[("SUCCESS", None, [("gap", "age"), ("age", "0")])]),
         "Follow": FOLLOW},
        (integer("age", 0, 5), integer("gap", 0, 5)),
        (update("aging", None, [("age", "age < 5 ? age + 1 : 5")], always=True),),
        prop(PropertyKind.NEVER, "replans_at_the_rate", formula_text="ticked(replan) && tick > 1 && gap < 4"),
        prop(PropertyKind.NEVER, "replans_sooner_than_5", formula_text="ticked(replan) && tick > 1 && gap < 5"),
        5),
    # SingleTrigger ticks Announce once per activation; re-ticked by the PipelineSequence
    # it fails, which ends the sequence (halting Follow); the next tick starts it again.
    #   1 announce:S follow:R   2 once:F, follow halted   -> "status(once) != FAILURE" at tick 2
    # Announce is never ticked in a tick that halts Follow, nor twice in one tick.
    "single_trigger": Case(
        _xml('<PipelineSequence><SingleTrigger name="once"><Announce name="announce"/></SingleTrigger>'
             '<Follow name="follow"/></PipelineSequence>', ("Announce", "Follow")),
        {"Announce": contract("Announce", can_run=False, outcomes=[("SUCCESS", None, [("said", "!said")])]),
         "Follow": FOLLOW},
        (boolean("said"), boolean("before")),
        (update("remember", None, [("before", "said")], always=True),),
        prop(PropertyKind.NEVER, "announces_once_per_start",
             formula_text="ticked(announce) && (halted(follow) || said == before)"),
        prop(PropertyKind.NEVER, "never_fails", formula_text="status(once) == FAILURE"),
        2),
    # The environment may set a new goal before any tick; Plan notes the goal it planned
    # for (planned, and the one before it in prev).
    #   1 plan:S (planned a) follow:R   2 env goal := b; on_new_goal sees it: plan:S (planned b)
    #   -> "no plan after the first tick" violated at tick 2
    # Follow never runs on a plan for another goal, and Plan never plans twice for one goal.
    "goal_updated_controller": Case(
        _xml('<PipelineSequence><GoalUpdatedController name="on_new_goal"><Plan name="plan"/>'
             '</GoalUpdatedController><Follow name="follow"/></PipelineSequence>', ("Plan", "Follow")),
        {"Plan": contract("Plan", can_run=False, outcomes=[("SUCCESS", None, [("prev", "planned"),
                                                                               ("planned", "goal")])]),
         "Follow": FOLLOW},
        (_board_enum("goal", ["a", "b"]), _board_enum("planned", ["a", "b"]), _board_enum("prev", ["a", "b"])),
        (update("new_goal", None, [("goal", "any_of('a', 'b')")]),),
        prop(PropertyKind.NEVER, "plans_for_each_new_goal_once",
             formula_text="(ticked(follow) && planned != goal) || (ticked(plan) && tick > 1 && prev == planned)"),
        prop(PropertyKind.NEVER, "plans_only_first", formula_text="ticked(plan) && tick > 1"),
        2),
    # GoalUpdater passes the topic's goal (goal_update) on, not its input.
    #   1 env goal_update := b; update: target := b; go:S   -> "target == goal" violated at tick 1
    "goal_updater": Case(
        _xml('<GoalUpdater name="update" input_goal="{goal}" output_goal="{target}"><Go name="go"/></GoalUpdater>',
             ("Go",)),
        {"Go": contract("Go", can_run=False)},
        (_board_enum("goal", ["a", "b"]), _board_enum("goal_update", ["a", "b"]), _board_enum("target", ["a", "b"])),
        (update("topic", None, [("goal_update", "any_of('a', 'b')")]),),
        prop(PropertyKind.NEVER, "goes_to_the_newest_goal", formula_text="ticked(go) && target != goal_update"),
        prop(PropertyKind.NEVER, "goes_to_the_input_goal", formula_text="ticked(go) && target != goal"),
        1),
    # Without a topic entry GoalUpdater passes its input on.
    #   1 env goal := b; update: target := b; go:S   -> "target == a" violated at tick 1
    "goal_updater_without_a_topic": Case(
        _xml('<GoalUpdater name="update" input_goal="{goal}" output_goal="{target}"><Go name="go"/></GoalUpdater>',
             ("Go",)),
        {"Go": contract("Go", can_run=False)},
        (_board_enum("goal", ["a", "b"]), _board_enum("target", ["a", "b"])),
        (update("new_goal", None, [("goal", "any_of('a', 'b')")]),),
        prop(PropertyKind.NEVER, "goes_to_the_input_goal", formula_text="ticked(go) && target != goal"),
        prop(PropertyKind.NEVER, "goes_to_a", formula_text="ticked(go) && target != 'a'"),
        1),
}


@pytest.mark.parametrize("engine", ["bmc", "kind", "pdr"])
@pytest.mark.parametrize("name", CASES.keys())
def test_the_symbolic_engines_prove_what_holds_for_each_nav2_decorator(name: str, engine: str) -> None:
    case = CASES[name]
    system = case.system()
    reference = check_explicit(system, case.holds, timeout_s=60)
    assert reference.verdict is Verdict.PROVED, reference.reason
    result = check(system.tree, system.bound, case.holds, engine, 60, system.mode,
                   max_depth=12 if engine == "bmc" else None)
    expected = Verdict.HOLDS_UP_TO if engine == "bmc" else Verdict.PROVED
    assert result.verdict is expected, f"{engine}: {result.verdict} ({result.reason})"


@pytest.mark.parametrize("engine", ["bmc", "kind", "pdr"])
@pytest.mark.parametrize("name", CASES.keys())
def test_the_symbolic_engines_find_the_violation_at_the_explicit_engines_tick(name: str, engine: str) -> None:
    case = CASES[name]
    system = case.system()
    reference = check_explicit(system, case.violated, timeout_s=60)
    assert reference.verdict is Verdict.VIOLATED, reference.reason
    assert reference.trace is not None and len(reference.trace.steps) - 1 == case.violated_at
    result = check(system.tree, system.bound, case.violated, engine, 60, system.mode,
                   max_depth=12 if engine == "bmc" else None)
    assert result.verdict is Verdict.VIOLATED, f"{engine}: {result.verdict} ({result.reason})"
    assert result.trace is not None
    if engine == "bmc":  # the shortest counterexample
        assert len(result.trace.steps) - 1 == case.violated_at
    replayed = replay(result.trace, system.with_tick_cap(tick_cap_for([case.violated])), case.violated)
    assert replayed.confirmed, replayed.message


#: Trees the symbolic engines refuse, and what the reason must name.
REFUSED = {
    "distance_controller": ('<PipelineSequence><DistanceController distance="1.0" name="every_metre">'
                            '<Replan name="replan"/></DistanceController><Follow name="follow"/></PipelineSequence>',
                            ("DistanceController", "every_metre", "robot_x", "real number")),
    "speed_controller": ('<PipelineSequence><SpeedController name="by_speed"><Replan name="replan"/>'
                         '</SpeedController><Follow name="follow"/></PipelineSequence>',
                         ("SpeedController", "by_speed", "robot_speed", "real number")),
    "rate_controller_of_an_entry": ('<PipelineSequence><RateController hz="{rate}" name="rate"><Replan name="replan"/>'
                                    '</RateController><Follow name="follow"/></PipelineSequence>',
                                    ("RateController", "rate", "hz", "blackboard")),
}


@pytest.mark.parametrize("name", REFUSED.keys())
def test_the_symbolic_engines_refuse_a_decorator_they_cannot_represent_and_say_why(name: str) -> None:
    body, words = REFUSED[name]
    tree = load_tree_string(_xml(body, ("Replan", "Follow")))
    variables = [integer("robot_x", 0, 2, blackboard=True), integer("robot_y", 0, 2, blackboard=True),
                 integer("robot_speed", 0, 1, blackboard=True), integer("rate", 1, 10, 10, blackboard=True)]
    bound = bind(tree, {"Replan": contract("Replan", can_run=False), "Follow": FOLLOW}, variables)
    never = prop(PropertyKind.NEVER, "never_halted", formula_text="halted(replan)")
    for engine in ("bmc", "kind", "pdr"):
        result = check(tree, bound, never, engine, 30, TickMode.ONCE, max_depth=5 if engine == "bmc" else None)
        assert result.verdict is Verdict.UNKNOWN, f"{engine}: {result.verdict}"
        assert "unsupported in the symbolic engines" in result.reason
        for word in words:
            assert word in result.reason, result.reason
    decided = check(tree, bound, never, "auto", 30, TickMode.ONCE)
    assert decided.verdict is Verdict.PROVED and decided.engine == "auto:explicit", decided.reason
