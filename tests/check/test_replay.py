"""Traces as JSON lines, their rendering, replay of counterexamples and guided replay."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest

from carve.check.explicit import check_explicit
from carve.check.replay import ReplayError, guided_replay, make_trace, replay
from carve.check.system import ChoiceError, System
from carve.check.verdict import Verdict
from carve.errors import CarveError
from carve.model.ir import Tree
from carve.model.properties import Property, PropertyKind
from carve.runtime.state import Value
from carve.runtime.trace import (LeafChoice, Trace, TraceFormatError, TraceWriter, read_jsonl, render_text,
                                 write_jsonl)
from tests.check import bind, boolean, contract, enum, integer, prop, update
from tests.runtime.trees import tree

K = PropertyKind


def patrol() -> tuple[Tree, System]:
    """A robot patrolling between rooms while a door may open and close. ``visits`` is a
    typed blackboard entry; a script keeps a text and a double in untyped entries."""
    t = tree('<Sequence><GoTo name="go"/><Script code="last := &apos;patrol&apos;; speed := visits * 0.5"/>'
             '<Check name="check"/></Sequence>')
    arrive = [("room", "any_of(hall, lab)"), ("visits", "visits < 2 ? visits + 1 : 2")]
    bound = bind(t, {"GoTo": contract("GoTo", min_ticks=1, max_ticks=2,
                                      outcomes=[("SUCCESS", "door", arrive), ("FAILURE", None, [])]),
                     "Check": contract("Check", can_run=False, outcomes=[("SUCCESS", "room == lab", [])])},
                 [boolean("door", False, True), enum("room", ["hall", "lab"]),
                  integer("visits", 0, 2, blackboard=True)],
                 [update("door_moves", None, [("door", "any_of(true, false)")])])
    return t, System(t, bound)


def violated(system: System, p: Property) -> Trace:
    result = check_explicit(system, p)
    assert result.verdict is Verdict.VIOLATED and result.trace is not None, result.reason
    return result.trace


def test_a_trace_round_trips_through_json_lines(tmp_path: Path) -> None:
    t, system = patrol()
    trace = violated(system, prop(K.NEVER, "never_lab_twice", formula_text="room == lab && visits == 2"))
    assert any(c.picks for step in trace.steps for c in step.leaves)  # any_of choices are recorded
    assert any(step.environment for step in trace.steps)
    assert any(isinstance(v, float) for step in trace.steps for _, v in step.blackboard)
    path = tmp_path / "cex.jsonl"
    write_jsonl(trace, path)
    lines = path.read_text().splitlines()
    assert json.loads(lines[0]) == {"kind": "header", "schema": 1, "tree": "<string>", "main_tree": "Main",
                                    "mode": "once", "period_ms": 100, "properties": "properties.yaml",
                                    "property": "never_lab_twice",
                                    "verdict": "violated", "loop_start": None}
    assert len(lines) == 1 + len(trace.steps)
    assert read_jsonl(path) == trace


def test_a_lasso_round_trips_with_its_loop_start(tmp_path: Path) -> None:
    # the grasp runs at least one tick: every retry starts a new tick (no tick that never returns)
    t = tree('<RetryUntilSuccessful num_attempts="-1"><Grasp name="grasp"/></RetryUntilSuccessful>')
    system = System(t, bind(t, {"Grasp": contract("Grasp", min_ticks=1,
                                                  outcomes=[("SUCCESS", None, [("held", "true")]),
                                                            ("FAILURE", None, [])])}, [boolean("held")]))
    trace = violated(system, prop(K.EVENTUALLY, "held", formula_text="held"))
    assert trace.loop_start is not None
    write_jsonl(trace, tmp_path / "lasso.jsonl")
    again = read_jsonl(tmp_path / "lasso.jsonl")
    assert again == trace and replay(again, system, prop(K.EVENTUALLY, "held", formula_text="held")).confirmed
    assert "loop starts here" in render_text(again, t)


def test_a_tick_that_never_returns_round_trips_and_replays_as_the_end_of_the_trace(tmp_path: Path) -> None:
    # a grasp that may fail at once, retried forever: BT.CPP re-ticks it inside one tickOnce
    t = tree('<RetryUntilSuccessful num_attempts="-1"><Grasp name="grasp"/></RetryUntilSuccessful>')
    system = System(t, bind(t, {"Grasp": contract("Grasp", can_run=False,
                                                  outcomes=[("SUCCESS", None, [("held", "true")]),
                                                            ("FAILURE", None, [])])}, [boolean("held")]))
    eventually = prop(K.EVENTUALLY, "held", formula_text="held")
    trace = violated(system, eventually)
    assert trace.loop_start is None and trace.steps[-1].never_returns and len(trace.steps) == 2
    assert [e.outcome for e in trace.steps[-1].events] == ["F", "F"]  # the second pass starts as the first
    write_jsonl(trace, tmp_path / "diverged.jsonl")
    again = read_jsonl(tmp_path / "diverged.jsonl")
    assert again == trace and replay(again, system, eventually).confirmed
    assert "tick 1 never returns" in render_text(again, t)
    # a trace that says the tick returned does not replay
    returned = dataclasses.replace(trace, steps=trace.steps[:-1] + (dataclasses.replace(trace.steps[-1],
                                                                                          never_returns=False),))
    with pytest.raises(ReplayError, match="never returns"):
        replay(returned, system, eventually)


def test_the_writer_flushes_every_line(tmp_path: Path) -> None:
    _, system = patrol()
    trace = violated(system, prop(K.INVARIANT, formula_text="visits == 0"))
    path = tmp_path / "run.jsonl"
    writer = TraceWriter(path)
    writer.header(trace)
    writer.step(trace.steps[0])
    assert len(path.read_text().splitlines()) == 2  # readable while the run goes on
    writer.close()


@pytest.mark.parametrize("content, message", [
    ("", "the trace is empty"),
    ('{"kind": "tick", "tick": 0}\n', r"trace.jsonl:1: error: the trace does not start with its header"),
    ('{"kind": "header", "schema": 2}\n', r"trace.jsonl:1: error: unsupported trace schema"),
    ('{"kind": "header", "schema": 1, "tree": "t.xml", "main_tree": "M", "mode": "once", "period_ms": 100}\n'
     '{"kind": "tick", "tick": 0, "root": "IDLE"\n', r"trace.jsonl:2:\d+: error: the line is not JSON"),
    ('{"kind": "header", "schema": 1, "tree": "t.xml", "main_tree": "M", "mode": "twice", "period_ms": 100}\n',
     r"trace.jsonl:1: error: 'mode' is not one of once, exactly"),
    ('{"kind": "header", "schema": 1, "tree": "t.xml", "main_tree": "M", "mode": "once", "period_ms": 100}\n'
     '{"kind": "tick", "root": "IDLE"}\n', r"trace.jsonl:2: error: the tick line has no 'tick'"),
    ('{"kind": "header", "schema": 1, "tree": "t.xml", "main_tree": "M", "mode": "once", "period_ms": 100}\n'
     '{"kind": "tick", "tick": 0, "root": "IDLE"}\n{"kind": "tick", "tick": 2, "root": "RUNNING"}\n',
     r"trace.jsonl:3: error: the ticks are not consecutive\n  expected: tick 1"),
    ('{"kind": "header", "schema": 1, "tree": "t.xml", "main_tree": "M", "mode": "once", "period_ms": 100}\n'
     '{"kind": "tick", "tick": 0, "root": "IDLE", "leaves": [{"uid": 2, "outcome": "X"}]}\n',
     r"trace.jsonl:2: error: the outcome of leaf choice 1 is not one of S, F, R, H"),
    ('{"kind": "header", "schema": 1, "tree": "t.xml", "main_tree": "M", "mode": "once", "period_ms": 100}\n'
     '{"kind": "tick", "tick": 0, "root": "IDLE", "world": {"a": [1]}}\n',
     r"trace.jsonl:2: error: world value 'a' is not a value"),
    ('{"kind": "header", "schema": 1, "tree": "t.xml", "main_tree": "M", "mode": "once", "period_ms": 100,'
     ' "loop_start": 3}\n{"kind": "tick", "tick": 0, "root": "IDLE"}\n',
     r"trace.jsonl:1: error: 'loop_start' is not a tick of the trace before its last"),
])
def test_a_malformed_trace_is_reported_at_its_line(tmp_path: Path, content: str, message: str) -> None:
    path = tmp_path / "trace.jsonl"
    path.write_text(content)
    with pytest.raises(TraceFormatError, match=message):
        read_jsonl(path)


def test_replay_confirms_a_counterexample_at_its_tick() -> None:
    _, system = patrol()
    p = prop(K.NEVER, "never_lab_twice", formula_text="room == lab && visits == 2")
    trace = violated(system, p)
    result = replay(trace, system, p)
    assert result.confirmed and result.tick == trace.steps[-1].tick and len(result.states) == len(trace.steps)


def test_replay_rejects_a_choice_the_contracts_do_not_allow() -> None:
    _, system = patrol()
    p = prop(K.NEVER, formula_text="room == lab && visits == 2")
    trace = violated(system, p)
    step = next(s for s in trace.steps if any(c.picks for c in s.leaves))
    forged_leaves = tuple(dataclasses.replace(c, picks=("kitchen",)) if c.picks else c for c in step.leaves)
    forged = dataclasses.replace(trace, steps=tuple(dataclasses.replace(s, leaves=forged_leaves) if s is step else s
                                                    for s in trace.steps))
    with pytest.raises(ChoiceError, match=rf"tick {step.tick}: the recorded choice is not allowed.*any_of"):
        replay(forged, system, p)
    early = dataclasses.replace(trace, steps=tuple(dataclasses.replace(s, leaves=(LeafChoice(1, "S", 0),))
                                                   if s is trace.steps[1] else s for s in trace.steps))
    with pytest.raises(ChoiceError, match="tick 1"):
        replay(early, system, p)


def test_replay_rejects_a_trace_whose_record_differs_from_the_replay() -> None:
    _, system = patrol()
    p = prop(K.NEVER, formula_text="room == lab && visits == 2")
    trace = violated(system, p)
    wrong_root = dataclasses.replace(trace, steps=(trace.steps[0], dataclasses.replace(trace.steps[1], root="FAILURE"),
                                                   *trace.steps[2:]))
    with pytest.raises(ReplayError, match="tick 1: the trace records root FAILURE"):
        replay(wrong_root, system, p)
    wrong_start = dataclasses.replace(trace, steps=(dataclasses.replace(trace.steps[0], world=(("door", 7),)),
                                                    *trace.steps[1:]))
    with pytest.raises(ReplayError, match="does not start in an initial state"):
        replay(wrong_start, system, p)


def test_replay_does_not_confirm_a_trace_that_satisfies_the_property() -> None:
    _, system = patrol()
    trace = violated(system, prop(K.NEVER, formula_text="room == lab && visits == 2"))
    result = replay(trace, system, prop(K.INVARIANT, formula_text="visits <= 2"))
    assert not result.confirmed and "does not violate" in result.message


def test_replay_checks_that_a_lasso_really_loops_and_is_fair() -> None:
    t = tree('<RetryUntilSuccessful num_attempts="-1"><Grasp name="grasp"/></RetryUntilSuccessful>')
    system = System(t, bind(t, {"Grasp": contract("Grasp", min_ticks=1,
                                                  outcomes=[("SUCCESS", None, [("held", "true")]),
                                                            ("FAILURE", None, [])])}, [boolean("held")]))
    p = prop(K.EVENTUALLY, formula_text="held")
    trace = violated(system, p)
    assert trace.loop_start is not None
    shifted = dataclasses.replace(trace, loop_start=0)
    assert not replay(shifted, system, p).confirmed
    assert "needs a loop" in replay(dataclasses.replace(trace, loop_start=None), system, p).message
    fair = prop(K.EVENTUALLY, formula_text="held", fairness=[("eventually_succeeds", "grasp")])
    result = replay(trace, system, fair)
    assert not result.confirmed and "not fair" in result.message


def test_guided_replay_finds_a_real_path_agreeing_with_partial_observations() -> None:
    _, system = patrol()
    p = prop(K.NEVER, "never_lab_twice", formula_text="room == lab && visits == 2")
    # what a solver might say: the root ticks, the world after some ticks
    targets: list[dict[str, Value]] = [{"tick": 0, "visits": 0}, {"root": "RUNNING"},
                                       {"status[2]": "SUCCESS", "room": 1}, {}, {"visits": 2, "room": "lab"}]
    trace = guided_replay(system, targets, p)
    assert trace is not None and len(trace.steps) == 5 and trace.verdict == "violated"
    assert trace.steps[2].value("room") == "lab" and trace.steps[4].value("visits") == 2
    assert replay(trace, system, p).confirmed


def test_guided_replay_gives_none_when_no_path_agrees() -> None:
    _, system = patrol()
    assert guided_replay(system, [{}, {"visits": 2}]) is None  # one visit at most per tick
    assert guided_replay(system, [{}, {"tick": 5}]) is None
    with pytest.raises(CarveError, match="'velocity' is not an observation"):
        guided_replay(system, [{"velocity": 1}])


def test_guided_replay_can_require_a_loop() -> None:
    t = tree('<RetryUntilSuccessful num_attempts="-1"><Grasp name="grasp"/></RetryUntilSuccessful>')
    system = System(t, bind(t, {"Grasp": contract("Grasp", outcomes=[("SUCCESS", None, [("held", "true")]),
                                                                     ("FAILURE", None, [])])}, [boolean("held")]))
    p = prop(K.EVENTUALLY, formula_text="held")
    trace = guided_replay(system, [{}, {"held": False}, {"held": False}, {"held": False}], p, loop_start=2)
    assert trace is not None and trace.loop_start == 2 and trace.verdict == "violated"
    assert replay(trace, system, p).confirmed
    assert guided_replay(system, [{}, {"held": True}, {"held": True}], p, loop_start=1) is not None
    assert guided_replay(system, [{}, {"held": True}, {"held": False}], p, loop_start=1) is None


def test_render_text_shows_leaf_events_changed_values_and_lines() -> None:
    t, system = patrol()
    trace = violated(system, prop(K.NEVER, "never_lab_twice", formula_text="room == lab && visits == 2"))
    text = render_text(trace, t)
    assert text.splitlines()[0] == ("trace of <string> (tree Main, tickOnce, every 100 ms); "
                                    "property never_lab_twice: violated")
    assert "   1 RUNNING go:R" in text
    assert "world: " in text and "visits=1 (was 0)" in text
    assert "go Main/go at <string>:1" in text
    assert "!! never_lab_twice violated at tick" in text


def test_make_trace_records_the_states_it_passes_through() -> None:
    _, system = patrol()
    start = system.initial_states()[0]
    choices, after = system.successors(start)[0]
    trace, states = make_trace(system, start, [choices], [prop(K.INVARIANT, "no_visits", formula_text="visits == 0")])
    assert states == [start, after]
    record = trace.steps[1].monitor("no_visits")
    assert record is not None and record.state == "satisfied" and record.tick == 0
