"""The closed system: initial states, successors, contract semantics, replay of choices."""

from __future__ import annotations

import pytest

from carve.check.system import ChoiceError, Choices, System, SystemState, tick_cap_for
from carve.errors import CarveError
from carve.model.contracts import LeafKind
from carve.model.expr import Call, Compare, Name
from carve.model.properties import PropertyKind
from carve.runtime.machine import TickMode
from carve.runtime.status import Status
from carve.runtime.trace import EnvironmentChoice, LeafChoice
from tests.check import bind, boolean, contract, enum, formula, integer, prop, update
from tests.runtime.trees import tree


def outcomes_of(system: System, state: SystemState) -> list[str]:
    """The leaf outcomes of each successor, e.g. ['L1:S L2:R', ...]."""
    return [" ".join(f"{system.tree.node(c.uid).name}:{c.outcome}" for c in choices.leaves)
            for choices, _ in system.successors(state)]


def walk(system: System, state: SystemState, *answers: str) -> SystemState:
    """Follow the successors whose leaf outcomes read as given, one per tick."""
    for answer in answers:
        matches = [after for choices, after in system.successors(state)
                   if " ".join(f"{system.tree.node(c.uid).name}:{c.outcome}" for c in choices.leaves) == answer]
        assert matches, f"no successor {answer!r} among {outcomes_of(system, state)}"
        state = matches[0]
    return state


def test_every_combination_of_any_of_initial_values_is_an_initial_state() -> None:
    t = tree('<A1 name="L1"/>')
    system = System(t, bind(t, {}, [boolean("a", False, True), enum("room", ["hall", "kitchen", "lab"], "hall", "lab"),
                                    integer("count", 0, 3, 2, blackboard=True)]))
    states = system.initial_states()
    assert sorted((s.value("a"), s.value("room")) for s in states) == [
        (False, "hall"), (False, "lab"), (True, "hall"), (True, "lab")]
    # a blackboard-typed variable lives in the tree's root blackboard, not in the world
    assert all(s.tree.entry("count") == 2 and s.value("count") is None for s in states)
    assert all(s.observation.tick == 0 and s.observation.root == Status.IDLE for s in states)


def test_a_leaf_without_a_contract_may_return_anything_and_a_condition_only_success_or_failure() -> None:
    t = tree('<Sequence><Condition ID="C1" name="c"/><A1 name="act"/></Sequence>')
    system = System(t, bind(t, {}))
    assert outcomes_of(system, system.initial_states()[0]) == ["c:S act:S", "c:S act:F", "c:S act:R", "c:F"]


def test_environment_choices_multiply_the_leaf_choices_and_run_before_the_tick() -> None:
    t = tree('<Condition ID="Check" name="check"/>')
    bound = bind(t, {"Check": contract("Check", kind=LeafKind.CONDITION, returns="door")}, [boolean("door")],
                 [update("open_door", None, [("door", "true")])])
    system = System(t, bound)
    steps = system.successors(system.initial_states()[0])
    assert [(c.environment[0].fired, c.leaves[0].outcome) for c, _ in steps] == [(False, "F"), (True, "S")]


def test_environment_updates_apply_in_order_and_each_guard_sees_the_earlier_updates() -> None:
    t = tree('<AlwaysSuccess/>')
    bound = bind(t, {}, [boolean("a"), boolean("b")],
                 [update("set_a", None, [("a", "true")], always=True),
                  update("copy", "a", [("b", "true")], always=True)])
    system = System(t, bound)
    ((choices, after),) = system.successors(system.initial_states()[0])
    assert dict(after.world) == {"a": True, "b": True}
    assert choices.environment == (EnvironmentChoice("set_a", True), EnvironmentChoice("copy", True))


def test_any_of_in_an_update_is_a_choice_among_values() -> None:
    t = tree('<AlwaysSuccess/>')
    bound = bind(t, {}, [integer("level", 0, 3)], [update("drift", None, [("level", "any_of(1, 3)")], always=True)])
    system = System(t, bound)
    steps = system.successors(system.initial_states()[0])
    assert [(c.environment[0].picks, after.value("level")) for c, after in steps] == [((1,), 1), ((3,), 3)]


def test_min_and_max_ticks_bound_the_running_answers_of_an_action() -> None:
    t = tree('<Move name="move"/>')
    system = System(t, bind(t, {"Move": contract("Move", min_ticks=1, max_ticks=2)}))
    start = system.initial_states()[0]
    assert outcomes_of(system, start) == ["move:R"]  # cannot finish before one RUNNING answer
    once = walk(system, start, "move:R")
    assert outcomes_of(system, once) == ["move:S", "move:R"]
    twice = walk(system, once, "move:R")
    assert outcomes_of(system, twice) == ["move:S"]  # at most two RUNNING answers


def test_an_action_with_no_possible_outcome_fails() -> None:
    t = tree('<Grasp name="grasp"/>')
    system = System(t, bind(t, {"Grasp": contract("Grasp", can_run=False, outcomes=[("SUCCESS", "ready", [])])},
                            [boolean("ready")]))
    ((choices, _),) = system.successors(system.initial_states()[0])
    assert choices.leaves == (LeafChoice(1, "F", None, ()),)


def test_effects_apply_at_once_so_later_leaves_in_the_same_tick_see_them() -> None:
    t = tree('<Sequence><Find name="find"/><Condition ID="Seen" name="seen"/></Sequence>')
    bound = bind(t, {"Find": contract("Find", can_run=False, outcomes=[("SUCCESS", None, [("found", "true")])]),
                     "Seen": contract("Seen", kind=LeafKind.CONDITION, returns="found")}, [boolean("found")])
    system = System(t, bound)
    ((choices, after),) = system.successors(system.initial_states()[0])
    assert [c.outcome for c in choices.leaves] == ["S", "S"]
    assert after.value("found") is True and after.observation.root == Status.SUCCESS


def test_effects_may_write_typed_blackboard_entries_which_the_tree_reads() -> None:
    t = tree('<Sequence><Plan name="plan"/><ScriptCondition code="steps == 2"/></Sequence>')
    bound = bind(t, {"Plan": contract("Plan", can_run=False, outcomes=[("SUCCESS", None, [("steps", "steps + 2")])])},
                 [integer("steps", 0, 4, blackboard=True)])
    system = System(t, bound)
    ((_, after),) = system.successors(system.initial_states()[0])
    assert after.tree.entry("steps") == 2 and after.observation.root == Status.SUCCESS
    assert system.observe(after)["steps"] == 2


def test_an_effect_outside_its_domain_is_an_error_naming_the_contract_and_its_line() -> None:
    t = tree('<Count name="count"/>')
    bound = bind(t, {"Count": contract("Count", can_run=False, outcomes=[("SUCCESS", None, [("n", "n + 5")])],
                                       line=17)}, [integer("n", 0, 3)])
    system = System(t, bound)
    with pytest.raises(CarveError, match=r"contracts.yaml:17.*the contract of Count.*outside the domain int \[0, 3\]"):
        system.successors(system.initial_states()[0])


def test_halting_a_running_leaf_applies_its_halt_effects() -> None:
    t = tree('<ReactiveSequence><Condition ID="Ok" name="ok"/><Move name="move"/></ReactiveSequence>')
    bound = bind(t, {"Move": contract("Move", outcomes=[("SUCCESS", None, [])], halt_effects=[("stopped", "true")])},
                 [boolean("stopped")])
    system = System(t, bound)
    running = walk(system, system.initial_states()[0], "ok:S move:R")
    halted = walk(system, running, "ok:F move:H")
    assert halted.value("stopped") is True
    assert system.holds(formula("halted(move) && !running(move) && status(ok) == FAILURE"), halted)


def test_a_leaf_started_while_its_requires_is_false_is_a_precondition_violation() -> None:
    t = tree('<Sequence><Grasp name="grasp"/><Place name="place"/></Sequence>')
    bound = bind(t, {"Grasp": contract("Grasp", can_run=False),
                     "Place": contract("Place", requires="holding", can_run=False)}, [boolean("holding")])
    system = System(t, bound)
    ((_, after),) = system.successors(system.initial_states()[0])
    assert after.observation.violations == (3,)


def test_two_running_leaves_holding_one_resource_are_a_conflict() -> None:
    t = tree('<Parallel success_count="2"><Grasp name="left"/><Grasp name="right"/></Parallel>')
    system = System(t, bind(t, {"Grasp": contract("Grasp", resources=["arm"])}))
    conflicts = {after.observation.conflicts for _, after in system.successors(system.initial_states()[0])}
    assert conflicts == {(), (("arm", 2, 3),)}


def test_step_replays_choices_and_rejects_those_the_contracts_do_not_allow() -> None:
    t = tree('<Move name="move"/>')
    system = System(t, bind(t, {"Move": contract("Move", min_ticks=1)}))
    start = system.initial_states()[0]
    for choices, after in system.successors(start):
        assert system.step(start, choices) == after
    with pytest.raises(ChoiceError, match=r"tick 1: the recorded choice is not allowed.*move -> R|leaf 1 -> S"):
        system.step(start, Choices((), (LeafChoice(1, "S", 0),)))
    with pytest.raises(ChoiceError, match="end before"):
        system.step(start, Choices())
    with pytest.raises(ChoiceError, match="go on after the step ended"):
        system.step(start, Choices((), (LeafChoice(1, "R"), LeafChoice(1, "R"))))


def test_observe_is_a_flat_view_of_values_statuses_root_and_tick() -> None:
    t = tree('<Sequence><A1 name="first"/><A2 name="second"/></Sequence>')
    system = System(t, bind(t, {}, [boolean("a", True)]), tick_cap=5)
    state = walk(system, system.initial_states()[0], "first:S second:R")
    view = system.observe(state)
    assert view["a"] is True and view["root"] == Status.RUNNING and view["tick"] == 1
    assert (view["status[2]"], view["status[3]"], view["running[3]"], view["started[3]"]) == (
        Status.SUCCESS, Status.RUNNING, True, True)
    later = walk(system, state, "second:R")
    assert system.observe(later)["status[2]"] == Status.IDLE  # not ticked again: IDLE
    assert system.observe(later)["started[3]"] is False and system.observe(later)["tick"] == 2


def test_property_formulas_read_observables_by_node_name_or_uid() -> None:
    t = tree('<Sequence><A1 name="first"/><A2 name="second"/></Sequence>')
    system = System(t, bind(t, {}))
    state = walk(system, system.initial_states()[0], "first:S second:F")
    assert system.holds(formula("status(first) == SUCCESS && root == FAILURE && !running(first)"), state)
    # a loaded property names every node by its uid: Name("3")
    by_uid = Compare(("==",), (Call("status", (Name("3"),), True), Name("FAILURE")))
    assert system.holds(by_uid, state) and system.holds(Call("ticked", (Name("3"),), True), state)


def test_the_tick_counter_is_exact_up_to_the_cap_that_the_properties_need() -> None:
    p = prop(PropertyKind.NEVER, formula_text="tick > 3 && root == FAILURE")
    assert tick_cap_for([p]) == 3  # tick > 3 settles at tick 4: exact up to 3
    t = tree('<A1 name="a"/>')
    system = System(t, bind(t, {}), tick_cap=2)
    state = walk(system, system.initial_states()[0], "a:R", "a:R", "a:R", "a:R")
    assert state.observation.tick == 3  # saturated: "more than 2"


def test_timers_keep_the_state_space_finite() -> None:
    t = tree('<Timeout msec="250"><Move name="move"/></Timeout>')
    system = System(t, bind(t, {"Move": contract("Move", outcomes=[])}))  # runs until halted
    start = system.initial_states()[0]
    seen = {start}
    frontier = [start]
    while frontier:
        for _, after in system.successors(frontier.pop()):
            if after not in seen:
                seen.add(after)
                frontier.append(after)
    assert len(seen) <= 6  # the clock is stored relative to the deadline
    # ticks at 0, 100, 200 ms: RUNNING; at 300 ms the timer has fired: the leaf is halted
    state = walk_first(system, start, 4)
    assert state.observation.root == Status.FAILURE and state.observation.halted == frozenset({2})


def walk_first(system: System, state: SystemState, ticks: int) -> SystemState:
    for _ in range(ticks):
        state = system.successors(state)[0][1]
    return state


def test_exactly_once_mode_is_passed_to_the_engine() -> None:
    t = tree('<SequenceWithMemory><A1 name="a"/><A2 name="b"/></SequenceWithMemory>')
    once = System(t, bind(t, {}), TickMode.ONCE)
    exactly = System(t, bind(t, {}), TickMode.EXACTLY)
    assert "a:S b:S" in outcomes_of(once, once.initial_states()[0])
    assert outcomes_of(exactly, exactly.initial_states()[0]) == ["a:S", "a:F", "a:R"]


def test_a_tick_whose_passes_can_repeat_forever_is_explored_through_its_ends_and_its_divergence() -> None:
    # RetryUntilSuccessful(-1) yields after each synchronous failure: tickOnce re-ticks it
    # at once, so one tick may fail any number of times before the grasp runs or succeeds,
    # or fail forever (BT.CPP hangs in that tickOnce): a state of its own, a sink
    t = tree('<RetryUntilSuccessful num_attempts="-1"><Grasp name="grasp"/></RetryUntilSuccessful>')
    system = System(t, bind(t, {"Grasp": contract("Grasp", outcomes=[("SUCCESS", None, []), ("FAILURE", None, [])])}))
    steps = system.successors(system.initial_states()[0])
    ends = [(choices, after) for choices, after in steps if not after.observation.diverged]
    assert sorted({(after.observation.root, len(choices.leaves)) for choices, after in ends}) == [
        (Status.RUNNING, 1), (Status.RUNNING, 2), (Status.SUCCESS, 1), (Status.SUCCESS, 2)]
    [(choices, diverged)] = [(c, after) for c, after in steps if after.observation.diverged]
    assert [leaf.outcome for leaf in choices.leaves] == ["F", "F"]  # the second pass starts as the first did
    assert diverged.observation.ticked == {2} and not diverged.observation.succeeded  # what the loop ticks
    assert system.successors(diverged) == [(Choices((), ()), diverged)]
    assert system.step_result(system.initial_states()[0], choices)[0] == diverged


def test_a_tick_that_can_never_return_has_only_the_divergence_as_its_successor() -> None:
    t = tree('<Repeat num_cycles="-1"><AlwaysSuccess/></Repeat>')
    system = System(t, bind(t, {}))
    [(choices, after)] = system.successors(system.initial_states()[0])
    assert after.observation.diverged and choices == Choices((), ())
