"""A shared corpus of (tree, contracts, property, expected verdict) for every engine.

Each :class:`Case` is small enough for the explicit engine (the reference) and covers a
property kind, a node type or a semantic detail (timers, tickOnce passes, scripts,
environment choices, fairness). ``expected`` is the verdict the explicit engine gives;
the symbolic engines must give the same (BMC may say HOLDS_UP_TO where a proof is
needed).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Sequence

from carve.check.verdict import Verdict
from carve.model.contracts import BoundModel, Contract, LeafKind
from carve.model.ir import Tree
from carve.model.properties import Property, PropertyKind
from carve.model.world import EnvironmentUpdate, Variable
from carve.runtime.machine import TickMode
from tests.check import bind, boolean, contract, enum, integer, prop, update
from tests.runtime.trees import tree

K = PropertyKind
P, V = Verdict.PROVED, Verdict.VIOLATED
SYNC_SF: list[tuple[str, str | None, list[tuple[str, str]]]] = [("SUCCESS", None, []), ("FAILURE", None, [])]


@dataclass
class Case:
    name: str
    body: str
    contracts: dict[str, Contract]
    prop: Property
    expected: Verdict
    variables: Sequence[Variable] = ()
    updates: Sequence[EnvironmentUpdate] = ()
    mode: TickMode = TickMode.ONCE
    subtrees: tuple[str, ...] = ()
    _built: tuple[Tree, BoundModel] | None = field(default=None, repr=False)

    def build(self) -> tuple[Tree, BoundModel]:
        if self._built is None:
            t = tree(self.body, *self.subtrees)
            self._built = (t, bind(t, self.contracts, self.variables, self.updates))
        return self._built

    def __str__(self) -> str:
        return self.name


def _grasp(resources: Sequence[str] = ("right_arm",), **kwargs: object) -> Contract:
    return contract("Grasp", resources=resources, **kwargs)  # type: ignore[arg-type]


RETRY = '<Fallback><Grasp name="grasp"/><ForceFailure><AskForHelp name="ask"/></ForceFailure></Fallback>'
RETRY_CONTRACTS = {"Grasp": contract("Grasp", outcomes=[("SUCCESS", None, [("holding", "true")]), ("FAILURE", None, [])]),
                   "AskForHelp": contract("AskForHelp", can_run=False)}
DOOR = '<Sequence><Condition ID="DoorOpen" name="door_open"/><Pass name="pass"/></Sequence>'
DOOR_CONTRACTS = {"DoorOpen": contract("DoorOpen", kind=LeafKind.CONDITION, returns="door"),
                  "Pass": contract("Pass", can_run=False, outcomes=[("SUCCESS", None, [("through", "true")])])}
DOOR_WORLD = [boolean("door"), boolean("through")]
DOOR_ENV = [update("toggle", None, [("door", "!door")])]
COUNTER = '<Sequence><Script name="bump" code="n := n &lt; 3 ? n + 1 : 0"/><Act name="act"/></Sequence>'

CASES: list[Case] = [
    Case("parallel_grasps_share_an_arm", '<Parallel success_count="2"><Grasp name="a"/><Grasp name="b"/></Parallel>',
         {"Grasp": _grasp()}, prop(K.RESOURCE_EXCLUSION), V),
    Case("sequential_grasps_do_not", '<Sequence><Grasp name="a"/><Grasp name="b"/></Sequence>',
         {"Grasp": _grasp()}, prop(K.RESOURCE_EXCLUSION), P),
    Case("ask_never_runs", RETRY, RETRY_CONTRACTS, prop(K.INVARIANT, formula_text="!running(ask)"), P,
         [boolean("holding")]),
    Case("holding_can_happen", RETRY, RETRY_CONTRACTS, prop(K.INVARIANT, formula_text="!holding"), V,
         [boolean("holding")]),
    Case("place_is_ticked", '<Fallback><Sequence><Find name="find"/><Grasp name="grasp"/></Sequence>'
                            '<Place name="place"/></Fallback>',
         {n: contract(n, outcomes=SYNC_SF) for n in ("Find", "Grasp", "Place")},
         prop(K.NEVER, formula_text="ticked(place)"), V),
    Case("place_before_grasp", '<Fallback><Sequence><Find name="find"/><Grasp name="grasp"/></Sequence>'
                               '<Place name="place"/></Fallback>',
         {n: contract(n, outcomes=SYNC_SF) for n in ("Find", "Grasp", "Place")},
         prop(K.PRECEDENCE, trigger="ticked(place)", response="status(grasp) == SUCCESS"), V),
    Case("no_grasp_before_find", '<Sequence><Find name="find"/><Grasp name="grasp"/></Sequence>',
         {n: contract(n, outcomes=SYNC_SF) for n in ("Find", "Grasp")},
         prop(K.PRECEDENCE, trigger="started(grasp)", response="status(find) == SUCCESS"), P),
    Case("mission_can_succeed", RETRY, RETRY_CONTRACTS, prop(K.REACHABLE, formula_text="root == SUCCESS && holding"),
         P, [boolean("holding")]),
    Case("grasp_is_unreachable", '<Sequence><AlwaysFailure/><Grasp name="grasp"/></Sequence>', {"Grasp": _grasp()},
         prop(K.REACHABLE, formula_text="ticked(grasp)"), V),
    Case("unbounded_grasp_does_not_end_soon", '<Grasp name="grasp"/>', {"Grasp": _grasp()},
         prop(K.RESPONSE, trigger="started(grasp)", response="!running(grasp)", within=2), V),
    Case("bounded_grasp_ends_soon", '<Grasp name="grasp"/>', {"Grasp": _grasp(max_ticks=2)},
         prop(K.RESPONSE, trigger="started(grasp)", response="!running(grasp)", within=2), P),
    Case("two_sync_skills_terminate_at_once", '<Sequence><A name="a"/><B name="b"/></Sequence>',
         {"A": contract("A", can_run=False, outcomes=SYNC_SF), "B": contract("B", can_run=False, outcomes=SYNC_SF)},
         prop(K.TERMINATION, within=1), P),
    Case("a_slow_skill_misses_its_deadline", '<Grasp name="grasp"/>', {"Grasp": _grasp(max_ticks=3)},
         prop(K.TERMINATION, within=2), V),
    Case("grasp_without_the_bottle", '<Sequence><Find name="find"/><Grasp name="grasp"/></Sequence>',
         {"Find": contract("Find", outcomes=[("SUCCESS", None, []), ("FAILURE", None, [])]),
          "Grasp": contract("Grasp", requires="found", outcomes=SYNC_SF)},
         prop(K.PRECONDITIONS), V, [boolean("found")]),
    Case("grasp_after_find", '<Sequence><Find name="find"/><Grasp name="grasp"/></Sequence>',
         {"Find": contract("Find", outcomes=[("SUCCESS", None, [("found", "true")]), ("FAILURE", None, [])]),
          "Grasp": contract("Grasp", requires="found", outcomes=SYNC_SF)},
         prop(K.PRECONDITIONS), P, [boolean("found")]),
    Case("retry_may_never_hold", RETRY, RETRY_CONTRACTS, prop(K.EVENTUALLY, formula_text="holding"), V,
         [boolean("holding")]),
    Case("retry_holds_with_fairness", RETRY, RETRY_CONTRACTS,
         prop(K.EVENTUALLY, formula_text="holding", fairness=[("eventually_succeeds", "grasp")]), P,
         [boolean("holding")]),
    Case("fair_leaf_never_ticked", '<Sequence><Go name="go"/><Grasp name="grasp"/></Sequence>',
         {"Go": contract("Go", can_run=False, outcomes=[("SUCCESS", "ready", []), ("FAILURE", None, [])]),
          "Grasp": contract("Grasp", can_run=False, outcomes=[("SUCCESS", None, [("holding", "true")]),
                                                              ("FAILURE", None, [])])},
         prop(K.EVENTUALLY, formula_text="holding", fairness=[("eventually_succeeds", "grasp")]), V,
         [boolean("holding"), boolean("ready")]),
    Case("door_may_stay_shut", DOOR, DOOR_CONTRACTS, prop(K.EVENTUALLY, formula_text="through"), V, DOOR_WORLD,
         DOOR_ENV),
    Case("door_opens_infinitely_often", DOOR, DOOR_CONTRACTS,
         prop(K.EVENTUALLY, formula_text="through", fairness=[("infinitely_often", "door")]), P, DOOR_WORLD, DOOR_ENV),
    Case("a_started_grasp_may_run_forever", '<Grasp name="grasp"/>', {"Grasp": _grasp()},
         prop(K.RESPONSE, trigger="started(grasp)", response="!running(grasp)"), V),
    Case("a_bounded_grasp_always_ends", '<Grasp name="grasp"/>', {"Grasp": _grasp(max_ticks=3)},
         prop(K.RESPONSE, trigger="started(grasp)", response="!running(grasp)"), P),
    Case("keep_running_never_terminates",
         '<KeepRunningUntilFailure><A name="a"/></KeepRunningUntilFailure>',
         {"A": contract("A", can_run=False, outcomes=[("SUCCESS", None, [])])}, prop(K.TERMINATION), V),
    Case("a_bounded_skill_terminates", '<Grasp name="grasp"/>', {"Grasp": _grasp(max_ticks=2)},
         prop(K.TERMINATION), P),
    Case("timeout_halts_by_tick_3", '<Timeout msec="200"><Grasp name="grasp"/></Timeout>',
         {"Grasp": _grasp(outcomes=())},
         prop(K.INVARIANT, formula_text="!(running(grasp) && tick == 3)"), P),
    Case("timeout_not_before_tick_3", '<Timeout msec="200"><Grasp name="grasp"/></Timeout>', {"Grasp": _grasp()},
         prop(K.INVARIANT, formula_text="!(running(grasp) && tick >= 2)"), V),
    Case("delay_holds_back_two_ticks", '<Delay delay_msec="150"><A name="a"/></Delay>',
         {"A": contract("A", can_run=False, outcomes=SYNC_SF)},
         prop(K.INVARIANT, formula_text="!(ticked(a) && tick <= 2)"), P),
    Case("delay_ends_at_tick_3", '<Delay delay_msec="150"><A name="a"/></Delay>',
         {"A": contract("A", can_run=False, outcomes=SYNC_SF)},
         prop(K.INVARIANT, formula_text="!(ticked(a) && tick <= 3)"), V),
    Case("memory_sequence_one_child_per_tick_exactly",
         '<SequenceWithMemory><A name="a"/><B name="b"/></SequenceWithMemory>',
         {"A": contract("A", can_run=False), "B": contract("B", can_run=False)},
         prop(K.NEVER, formula_text="ticked(a) && ticked(b)"), P, mode=TickMode.EXACTLY),
    Case("memory_sequence_walks_through_in_tick_once",
         '<SequenceWithMemory><A name="a"/><B name="b"/></SequenceWithMemory>',
         {"A": contract("A", can_run=False), "B": contract("B", can_run=False)},
         prop(K.NEVER, formula_text="ticked(a) && ticked(b)"), V),
    Case("script_counter_stays_in_range", COUNTER, {"Act": contract("Act", can_run=False, outcomes=SYNC_SF)},
         prop(K.INVARIANT, formula_text="n <= 3"), P, [integer("n", 0, 3, blackboard=True)]),
    Case("script_counter_reaches_3", COUNTER, {"Act": contract("Act", can_run=False, outcomes=SYNC_SF)},
         prop(K.INVARIANT, formula_text="n != 3"), V, [integer("n", 0, 3, blackboard=True)]),
    Case("environment_moves_the_robot", '<Sequence><Condition ID="AtDock" name="docked"/><Charge name="charge"/>'
                                        '</Sequence>',
         {"AtDock": contract("AtDock", kind=LeafKind.CONDITION, returns="place == 'dock'"),
          "Charge": contract("Charge", can_run=False, outcomes=[("SUCCESS", None, [("charged", "true")])])},
         prop(K.REACHABLE, formula_text="charged"), P, [enum("place", ["hall", "lab", "dock"]), boolean("charged")],
         [update("move", None, [("place", "any_of('hall', 'lab', 'dock')")])]),
    Case("switch_on_an_enum_entry",
         '<Switch2 variable="{mode}" case_1="fast" case_2="slow"><Fast name="fast"/><Slow name="slow"/>'
         '<Stop name="stop"/></Switch2>',
         {n: contract(n, can_run=False, outcomes=SYNC_SF) for n in ("Fast", "Slow", "Stop")},
         prop(K.NEVER, formula_text="ticked(stop)"), P,
         [Variable("mode", enum("mode", ["fast", "slow"]).domain, ("fast", "slow"), enum("m", ["x"]).location, True)]),
    Case("reactive_sequence_halts_the_running_skill",
         '<ReactiveSequence><Condition ID="Safe" name="safe"/><Grasp name="grasp"/></ReactiveSequence>',
         {"Safe": contract("Safe", kind=LeafKind.CONDITION, outcomes=()), "Grasp": _grasp()},
         prop(K.NEVER, formula_text="halted(grasp)"), V),
    Case("repeat_yields_between_cycles",
         '<Repeat num_cycles="3"><ReactiveSequence><Condition ID="Ok" name="ok"/><A name="a"/></ReactiveSequence>'
         '</Repeat>',
         {"Ok": contract("Ok", kind=LeafKind.CONDITION, outcomes=()), "A": contract("A", can_run=False)},
         prop(K.INVARIANT, formula_text="root != SUCCESS || ticked(ok)"), P),
    Case("parallel_threshold_one_success",
         '<Parallel success_count="1" failure_count="2"><A name="a"/><B name="b"/></Parallel>',
         {"A": contract("A", outcomes=SYNC_SF), "B": contract("B", outcomes=SYNC_SF)},
         prop(K.NEVER, formula_text="root == SUCCESS && !ticked(a) && !ticked(b)"), P),
    Case("subtree_remaps_the_flag",
         '<Sequence><SubTree ID="Sub" flag="{done}"/><Check name="check"/></Sequence>',
         {"Check": contract("Check", can_run=False, outcomes=[("SUCCESS", "done", []), ("FAILURE", None, [])])},
         prop(K.REACHABLE, formula_text="root == SUCCESS"), P, [boolean("done", blackboard=True)],
         subtrees=('<BehaviorTree ID="Sub"><Script code="flag := true"/></BehaviorTree>',)),
]


__all__ = ["CASES", "Case"]
