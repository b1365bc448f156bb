"""Contract monitors read the blackboard as each leaf call found it (and left it), as the explicit engine does.

A node earlier in the tick (a Script, a SetBlackboard, a leaf's output port) may write an
entry right before a leaf starts, and a node after it may write it again before the tick
ends: neither the blackboard before the tick nor the one after it is what the leaf's
``requires``, its outcomes' guards, a condition's ``returns`` or the observed effects
are about. Each test runs a closed system (blackboard entries only) under the runtime
monitors and replays the run on the explicit engine: both must say the same.
"""

from __future__ import annotations

from pathlib import Path
from textwrap import dedent

import pytest

from carve.runtime.machine import LeafContext
from carve.runtime.scripted import ScriptedLeaves, parse_script_text
from carve.runtime.status import Status

from tests.runtime.board_runs import PRECONDITION, Closed, EngineTick, closed_system, monitored_run, replay

CONTRACTS = """\
blackboard:
  ready: {type: bool, initial: false}
  done: {type: bool, initial: false}
contracts:
  Go:
    kind: action
    requires: ready
    running: false
    outcomes:
      - {status: SUCCESS, when: ready}
      - {status: FAILURE, when: "!ready"}
  Ready:
    kind: condition
    returns: ready
  Mark:
    kind: action
    running: false
    outcomes:
      - {status: SUCCESS, effects: {$out: true}}
"""
MODELS = '<Action ID="Go"/><Condition ID="Ready"/><Action ID="Mark"><output_port name="out"/></Action>'


def system(tmp_path: Path, *children: str, ready: bool = False) -> Closed:
    contracts = CONTRACTS.replace("ready: {type: bool, initial: false}", f"ready: {{type: bool, initial: {str(ready).lower()}}}")
    body = "\n" + "\n".join(f"  {child}" for child in children) + "\n"
    return closed_system(tmp_path, f"<Sequence>{body}</Sequence>", contracts, MODELS)


def details(closed: Closed, script: str) -> tuple[list[str], list[EngineTick]]:
    run = monitored_run(closed, script)
    return [f"{v.monitor}: {v.detail}" for v in run.at(1)], replay(closed, run)


def test_a_script_that_sets_an_entry_just_before_a_leaf_starts_satisfies_its_requires(tmp_path: Path) -> None:
    closed = system(tmp_path, '<Script code="ready := true"/>', '<Go name="go"/>')
    run = monitored_run(closed, "go: S")
    assert run.text() == dedent("""\
        trace of mission.xml (tree Main, tickOnce, every 100 ms)
           0 initial state
               values: done=false, ready=false
           1 SUCCESS go:S
               blackboard: ready=true (was false)
               go at mission.xml:3""")
    assert run.violations == []
    assert replay(closed, run) == [EngineTick(1, True, ())]


def test_an_entry_reset_by_a_later_node_after_the_leaf_started_does_not_count(tmp_path: Path) -> None:
    closed = system(tmp_path, '<Script code="ready := true"/>', '<Go name="go"/>', '<Script code="ready := false"/>')
    assert details(closed, "go: S") == ([], [EngineTick(1, True, ())])


def test_a_leaf_started_while_its_entry_is_false_is_caught_though_it_was_true_before_and_after_the_tick(
        tmp_path: Path) -> None:
    closed = system(tmp_path, '<Script code="ready := false"/>', '<ForceSuccess><Go name="go"/></ForceSuccess>',
                    '<SetBlackboard output_key="ready" value="true"/>', ready=True)
    run = monitored_run(closed, "go: F")
    assert run.text() == dedent("""\
        trace of mission.xml (tree Main, tickOnce, every 100 ms)
           0 initial state
               values: done=false, ready=true
           1 SUCCESS go:F
               go at mission.xml:3
               !! contract_preconditions violated at tick 1: go started while its requires 'ready' was false (mission.xml:3)
               !! contract:go violated at tick 1: go started while its precondition 'ready' was false (mission.xml:3)""")
    assert replay(closed, run) == [EngineTick(1, True, ("go",))]


def test_an_outcome_guard_reads_the_entry_as_the_leaf_found_it(tmp_path: Path) -> None:
    closed = system(tmp_path, '<Script code="ready := true"/>', '<Go name="go"/>', '<Script code="ready := false"/>')
    assert details(closed, "go: S") == ([], [EngineTick(1, True, ())])
    found, engine = details(closed, "go: F")
    assert found == ["contract:go: go answered FAILURE, but its guard '!ready' was false"]
    assert [tick.allowed for tick in engine] == [False]


def test_a_condition_answers_by_the_entry_as_it_found_it(tmp_path: Path) -> None:
    closed = system(tmp_path, '<Script code="ready := true"/>', '<Ready name="check"/>',
                    '<Script code="ready := false"/>')
    assert details(closed, "check: S") == ([], [EngineTick(1, True, ())])
    found, engine = details(closed, "check: F")
    assert found == ["contract:check: check answered FAILURE while 'ready' was true"]
    assert [tick.allowed for tick in engine] == [False]


class WritingLeaves:
    """Scripted leaves; a leaf named ``writes`` sets its port ``out`` to true when it succeeds."""

    def __init__(self, script: str) -> None:
        self.inner = ScriptedLeaves(parse_script_text(script))

    def tick(self, context: LeafContext) -> Status:
        status = self.inner.tick(context)
        if context.node.name == "writes" and status is Status.SUCCESS:
            context.set_output("out", True)
        return status

    def halt(self, context: LeafContext) -> None:
        self.inner.halt(context)


@pytest.mark.parametrize("mark", ["writes", "forgets"])
def test_an_effect_on_an_entry_is_seen_as_the_leaf_left_it_and_a_later_leaf_reads_it(tmp_path: Path,
                                                                                     mark: str) -> None:
    closed = system(tmp_path, f'<Mark name="{mark}" out="{{ready}}"/>', '<Go name="go"/>',
                    '<Script code="ready := false"/>')
    run = monitored_run(closed, WritingLeaves(f"{mark}: S\ngo: S"))
    found = [f"{v.monitor}: {v.detail}" for v in run.at(1)]
    if mark == "writes":  # the monitor sees what the engine does: Mark set ready, Go started with it true
        assert found == []
        assert replay(closed, run) == [EngineTick(1, True, ())]
    else:  # the skill did not write the entry its contract promises: so the run leaves the model
        assert found[0] == "contract:forgets: forgets answered SUCCESS, but ready is false, not true (effect " \
                           "ready := true)"
