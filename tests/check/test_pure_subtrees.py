"""Pure subtrees (Fallbacks and Sequences of `returns` conditions) are answered from memory
by the values their conditions read, and that changes nothing any engine or replay sees."""

from __future__ import annotations

import contextlib
from typing import Iterator

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import carve.check.system as system_module
from carve.check.explicit import ExplicitGraph
from carve.check.pure_subtrees import SubtreeMemo, pure_subtrees
from carve.check.replay import make_trace, replay
from carve.check.system import ChoiceError, Choices, System, SystemState
from carve.model.contracts import Contract, LeafKind
from carve.model.properties import PropertyKind
from carve.runtime.engine import Engine
from carve.runtime.machine import TickMode
from carve.runtime.scripted import ScriptedLeaves, parse_script_text
from carve.runtime.trace import LeafChoice
from tests.check import bind, boolean, contract, integer, prop
from tests.check.test_explicit import reachable
from tests.runtime.trees import tree

def condition(name: str, returns: str) -> Contract:
    return contract(name, kind=LeafKind.CONDITION, returns=returns)


COUNTER_CONTRACTS = {
    **{f"is{i}": condition(f"is{i}", f"c == {i}") for i in range(4)},
    "inc": contract("inc", can_run=False, outcomes=(("SUCCESS", "c < 3", (("c", "c + 1"),)), ("FAILURE", None, ()))),
    "dec": contract("dec", can_run=False, outcomes=(("SUCCESS", "c > 0", (("c", "c - 1"),)), ("FAILURE", None, ()))),
}
#: the binary-tree benchmark at L = 2: a Fallback tree of "c equals i" between two counting actions
COUNTER = ('<KeepRunningUntilFailure><Fallback><Sequence>'
           '<Fallback><Fallback><Condition ID="C" name="is0"/><Condition ID="C" name="is1"/></Fallback>'
           '<Fallback><Condition ID="C" name="is2"/><Condition ID="C" name="is3"/></Fallback></Fallback>'
           '<Action ID="A" name="inc"/></Sequence>'
           '<Sequence><Inverter><AlwaysFailure/></Inverter><Action ID="A" name="dec"/></Sequence>'
           '</Fallback></KeepRunningUntilFailure>')


def counter_system() -> System:
    t = tree(COUNTER)
    return System(t, bind(t, COUNTER_CONTRACTS, [integer("c", 0, 3)]))


@contextlib.contextmanager
def without_memory() -> Iterator[None]:
    """Systems built inside walk every subtree (the reference semantics)."""
    original = system_module.pure_subtrees
    system_module.pure_subtrees = lambda root, reads: []  # type: ignore[assignment]
    try:
        yield
    finally:
        system_module.pure_subtrees = original


def steps(system: System, state: SystemState) -> set[tuple[Choices, SystemState]]:
    return set(system.successors(state))


def test_the_fallback_tree_of_conditions_is_found_as_one_pure_subtree_and_the_actions_are_not() -> None:
    system = counter_system()
    found = pure_subtrees(system.engine.root, system._quick_reads)
    # Inverter(AlwaysFailure) is pure too, but too small to be worth remembering
    assert [(top.node.name, len(runners), reads) for top, runners, reads in found] == [("Fallback", 7, ("c",))]


def test_each_world_value_walks_the_pure_subtree_once_and_every_step_is_as_without_memory() -> None:
    system = counter_system()
    with without_memory():
        reference = counter_system()
    ticks: list[str] = []
    original = system_module._Oracle.tick

    def counting(oracle: system_module._Oracle, context: system_module.LeafContext) -> object:
        ticks.append(context.node.name)
        return original(oracle, context)

    system_module._Oracle.tick = counting  # type: ignore[method-assign, assignment]
    try:
        states = reachable(ExplicitGraph(system))
    finally:
        system_module._Oracle.tick = original  # type: ignore[method-assign]
    for state in states:
        assert steps(system, state) == steps(reference, state)
    condition_ticks = [name for name in ticks if name.startswith("is")]
    # c = 0..3, each walked once: is0 every time, is1 when c >= 1, ...
    assert sorted(condition_ticks) == sorted(["is0"] * 4 + ["is1"] * 3 + ["is2"] * 2 + ["is3"])


def test_a_trace_through_a_pure_subtree_replays_and_a_changed_condition_answer_is_rejected() -> None:
    system = counter_system()
    state = system.initial_states()[0]
    path = [state]
    choices = []
    for _ in range(3):  # count up three times: inc succeeds
        choice, after = next((c, s) for c, s in system.successors(path[-1]) if dict(s.world)["c"] == len(path))
        choices.append(choice)
        path.append(after)
    invariant = prop(PropertyKind.INVARIANT, formula_text="c < 3")
    trace, replayed = make_trace(system, state, choices, [invariant], prop=invariant, verdict="VIOLATED")
    assert replayed == path
    assert replay(trace, system, invariant).confirmed
    first = choices[0]
    lying = Choices(first.environment, (LeafChoice(first.leaves[0].uid, "F", None, ()),) + first.leaves[1:])
    with pytest.raises(ChoiceError, match="not allowed"):
        system.step(state, lying)


def test_a_subtree_left_with_memory_after_its_tick_is_never_answered_from_memory() -> None:
    t = tree('<SequenceWithMemory><C name="c1"/><C name="c2"/></SequenceWithMemory>')
    engine = Engine(t)
    top = engine.root
    memo = SubtreeMemo(top, engine.runners, engine.machine, lambda: (), list, lambda labels: True)
    state = engine.initial_state()
    state, _ = engine.step(state, ScriptedLeaves(parse_script_text("c1: S\nc2: F")), TickMode.ONCE)
    assert not memo.usable and memo.memo == {}  # the index stayed at c2 after the FAILURE


LEAVES = st.sampled_from(('<Condition ID="C" name="ca"/>', '<Condition ID="C" name="cb"/>',
                          '<Condition ID="C" name="cc"/>', '<Action ID="A" name="act"/>', "<AlwaysFailure/>"))


@st.composite
def mixed_tree(draw: st.DrawFn, depth: int = 0) -> str:
    if depth >= 3 or draw(st.integers(0, 3)) == 0:
        return draw(LEAVES)
    kind = draw(st.sampled_from(("Sequence", "Fallback", "ReactiveSequence", "ReactiveFallback", "Inverter",
                                 "ForceSuccess", "SequenceWithMemory", "RetryUntilSuccessful")))
    if kind in ("Inverter", "ForceSuccess"):
        return f"<{kind}>{draw(mixed_tree(depth + 1))}</{kind}>"
    if kind == "RetryUntilSuccessful":
        return f'<RetryUntilSuccessful num_attempts="2">{draw(mixed_tree(depth + 1))}</RetryUntilSuccessful>'
    children = "".join(draw(mixed_tree(depth + 1)) for _ in range(draw(st.integers(1, 3))))
    return f"<{kind}>{children}</{kind}>"


MIXED_CONTRACTS = {
    "ca": condition("ca", "a"), "cb": condition("cb", "c >= 1"), "cc": condition("cc", "a && c == 2"),
    "act": contract("act", min_ticks=0, max_ticks=1,
                    outcomes=(("SUCCESS", None, (("c", "c < 2 ? c + 1 : 0"),)), ("FAILURE", None, (("a", "!a"),)))),
}


@settings(max_examples=60, deadline=None)
@given(mixed_tree(), st.sampled_from((TickMode.ONCE, TickMode.EXACTLY)))
def test_on_random_trees_every_step_is_the_same_with_and_without_memory(body: str, mode: TickMode) -> None:
    t = tree(f"<Sequence>{body}<Action ID=\"A\" name=\"act\"/></Sequence>")
    model = bind(t, MIXED_CONTRACTS, [boolean("a", False, True), integer("c", 0, 2)])
    system = System(t, model, mode)
    with without_memory():
        reference = System(t, model, mode)
    for state in reachable(ExplicitGraph(reference, max_states=500)):
        assert steps(system, state) == steps(reference, state)
        for choices, after in steps(reference, state):
            assert system.step(state, choices) == after  # a replay takes the same choices
