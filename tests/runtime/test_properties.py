"""Properties that must hold on every tree (hypothesis, random trees and leaf scripts)."""

from __future__ import annotations

import copy
import pickle

from hypothesis import given, settings
from hypothesis import strategies as st

from carve.runtime.engine import Engine
from carve.runtime.machine import TickMode
from carve.runtime.scripted import ScriptedLeaves, parse_script_text
from carve.runtime.status import Status
from carve.runtime.tick_trace import scripted_trace
from tests.runtime.random_trees import leaf_script, tree_xml
from tests.runtime.trees import tree

MODES = st.sampled_from([TickMode.ONCE, TickMode.EXACTLY])


@st.composite
def scenario(draw: st.DrawFn) -> tuple[str, str, TickMode]:
    body, names = draw(tree_xml())
    return body, draw(leaf_script(names)), draw(MODES)


@settings(max_examples=150, deadline=None)
@given(scenario())
def test_no_tick_ever_returns_idle_and_every_event_is_a_leaf_outcome(case: tuple[str, str, TickMode]) -> None:
    body, script, mode = case
    engine = Engine(tree(body))
    leaves = ScriptedLeaves(parse_script_text(script))
    state = engine.initial_state()
    for _ in range(8):
        state, result = engine.step(state, leaves, mode)
        assert result.status is not Status.IDLE
        assert all(event.outcome in "SFRH" for event in result.events)
        state = state.with_time(state.now_ms + 100)


@settings(max_examples=150, deadline=None)
@given(scenario())
def test_a_state_round_trips_through_copy_and_pickle_and_steps_the_same(case: tuple[str, str, TickMode]) -> None:
    body, script, mode = case
    engine = Engine(tree(body))
    leaves = ScriptedLeaves(parse_script_text(script))
    state = engine.initial_state()
    for _ in range(4):
        state, _ = engine.step(state, leaves, mode)
    for clone in (copy.deepcopy(state), pickle.loads(pickle.dumps(state))):
        assert clone == state and hash(clone) == hash(state)
        twin = ScriptedLeaves(leaves.script, dict(leaves.positions))
        original = ScriptedLeaves(leaves.script, dict(leaves.positions))
        assert engine.step(clone, twin, mode) == engine.step(state, original, mode)


@settings(max_examples=100, deadline=None)
@given(scenario())
def test_rerunning_the_same_script_gives_the_same_trace(case: tuple[str, str, TickMode]) -> None:
    body, script, mode = case
    first = scripted_trace(tree(body), parse_script_text(script), 8, mode)
    assert scripted_trace(tree(body), parse_script_text(script), 8, mode) == first


@settings(max_examples=100, deadline=None)
@given(scenario())
def test_halting_the_tree_leaves_every_node_idle(case: tuple[str, str, TickMode]) -> None:
    body, script, mode = case
    engine = Engine(tree(body))
    leaves = ScriptedLeaves(parse_script_text(script))
    state = engine.initial_state()
    for _ in range(3):
        state, _ = engine.step(state, leaves, mode)
    state, events = engine.halt_tree(state, leaves)
    assert set(state.status) == {0}
    assert all(event.outcome == "H" for event in events)
