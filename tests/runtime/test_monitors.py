"""Runtime monitors on scripted runs: contracts, world frame, propagation, properties, facts.

Each test runs a tree written inline against the seed contracts with scripted leaves that
change a fake world (as skills change the robot's), through the executor and a
:class:`RunMonitor`, and looks at the verdicts of the trace. Two runs are compared with
expected traces (``expected/*.txt``, as ``render_text`` shows them).
"""

from __future__ import annotations

import contextlib
import os
import time
from pathlib import Path
from typing import Any, Iterator, Mapping

import pytest

from carve.errors import SourceLocation
from carve.model.properties_yaml import load_for_tree
from carve.model.xml_loader import load_tree_string
from carve.runtime.executor import Executor
from carve.runtime.machine import LeafContext
from carve.runtime.monitoring.facts import RecordingLeaves
from carve.runtime.monitoring.run_monitor import MonitorSettings, RunMonitor
from carve.runtime.scripted import ScriptedLeaves, parse_script_text
from carve.runtime.state import Value
from carve.runtime.status import Status
from carve.runtime.trace import MonitorRecord, Trace, TraceStep, render_text
from carve.skills.faults import FaultKind, SkillFault, TickTiming

EXPECTED = Path(__file__).parent / "expected"

#: The seed contracts, the bottle already found.
CONTRACTS = """include: [carve:skills/contracts/seed.yaml]
initial: {bottle_found: true}
"""

SEED_WORLD: dict[str, Value] = {"robot_at": "home", "path_blocked": False, "bottle_visible": False,
                                "bottle_found": True, "holding": "nothing", "bottle_held": False, "help_asked": False}

FETCH = """
<Sequence name="fetch">
  <GoTo name="go" target="kitchen"/>
  <Grasp name="grasp" target="bottle" resources="right_arm"/>
</Sequence>"""

#: What the scripted skills do to the world when they answer (leaf, outcome) -> changes.
Effects = Mapping[tuple[str, str], Mapping[str, Value]]
FETCH_EFFECTS: Effects = {("go", "S"): {"robot_at": "kitchen"},
                          ("grasp", "S"): {"holding": "right_arm", "bottle_held": True}}


@contextlib.contextmanager
def _directory(path: Path) -> Iterator[None]:
    old = os.getcwd()
    os.chdir(path)
    try:
        yield
    finally:
        os.chdir(old)


class FakeWorld:
    def __init__(self, values: Mapping[str, Value]) -> None:
        self.values = dict(values)

    def observe(self) -> dict[str, Value]:
        return dict(self.values)


class ActingLeaves:
    """Scripted leaves whose answers change the fake world; ``slow_halts_s`` delays halts [s]."""

    def __init__(self, script: str, world: FakeWorld, effects: Mapping[tuple[str, str], Mapping[str, Value]],
                 slow_halts_s: float = 0.0) -> None:
        self.inner = ScriptedLeaves(parse_script_text(script))
        self.world = world
        self.effects = effects
        self.slow_halts_s = slow_halts_s

    def tick(self, context: LeafContext) -> Status:
        status = self.inner.tick(context)
        self.world.values.update(self.effects.get((context.node.name, status.letter), {}))
        return status

    def halt(self, context: LeafContext) -> None:
        time.sleep(self.slow_halts_s)
        self.inner.halt(context)
        self.world.values.update(self.effects.get((context.node.name, "H"), {}))


class FakeSkills:
    """Timings and faults handed to the monitors at given ticks."""

    def __init__(self) -> None:
        self.timings: dict[int, list[TickTiming]] = {}
        self.faults: dict[int, list[SkillFault]] = {}
        self.tick = 0

    def take_timings(self) -> list[TickTiming]:
        self.tick += 1
        return self.timings.get(self.tick, [])

    def take_faults(self) -> list[SkillFault]:
        return self.faults.get(self.tick, [])


def run(tmp_path: Path, body: str, script: str, properties: str = "", *,
        effects: Mapping[tuple[str, str], Mapping[str, Value]] = FETCH_EFFECTS, world: Mapping[str, Value] = SEED_WORLD,
        between: Mapping[int, Mapping[str, Value]] | None = None, max_ticks: int | None = 20,
        skills: FakeSkills | None = None, slow_halts_s: float = 0.0, stop_at: int | None = None,
        **settings: object) -> tuple[list[TraceStep], Trace]:
    """The trace steps of a run; ``between[k]`` changes the world before tick k (the environment)."""
    tree = load_tree_string(f'<root BTCPP_format="4"><BehaviorTree ID="Main">{body}</BehaviorTree></root>',
                            "mission.xml")
    (tmp_path / "mission.contracts.yaml").write_text(CONTRACTS)
    props = tmp_path / "mission.yaml"
    props.write_text("contracts: [mission.contracts.yaml]\nproperties:\n" + (properties or "  []\n"))
    with _directory(tmp_path):  # locations relative to it, as in the expected traces
        bound, prop_set = load_for_tree(props.name, tree)
    fake = FakeWorld(world)
    leaves = RecordingLeaves(ActingLeaves(script, fake, effects, slow_halts_s))
    monitor = RunMonitor(tree, bound, prop_set.properties, leaves, skills, fake,
                         MonitorSettings(**settings),  # type: ignore[arg-type]
                         servers=["/nav"] if skills is not None else [])
    ticks = {"n": 1}

    def advance(dt_s: float) -> None:
        ticks["n"] += 1
        fake.values.update((between or {}).get(ticks["n"], {}))
        monitor.before_tick()

    class Stop:
        def on_tick(self, record: object) -> None:
            if stop_at is not None and getattr(record, "tick") == stop_at:
                executor.request_stop("test")

        def on_halt(self, tick: int, events: object) -> None:
            pass

    executor = Executor(tree, leaves, observers=[monitor, Stop()], max_ticks=max_ticks, advance_world=advance)
    monitor.start()
    executor.run()
    return list(monitor.steps), Trace("mission.xml", "Main", steps=tuple(monitor.steps))


def final(steps: list[TraceStep], name: str) -> MonitorRecord:
    record = steps[-1].monitor(name)
    assert record is not None, f"no monitor {name}"
    return record


def expect(trace: Trace, name: str) -> None:
    assert render_text(trace) == (EXPECTED / name).read_text().rstrip("\n")


# --- contracts -----------------------------------------------------------------------------------

def test_a_run_that_keeps_every_contract_leaves_every_monitor_satisfied(tmp_path: Path) -> None:
    steps, _ = run(tmp_path, FETCH, "go: R, R, S\ngrasp: R, S")
    assert [s.root for s in steps] == ["IDLE", "RUNNING", "RUNNING", "RUNNING", "SUCCESS"]
    assert all(r.state == "satisfied" for r in steps[-1].monitors)
    assert [(c.uid, c.outcome, c.index) for c in steps[3].leaves] == [(2, "S", 0), (3, "R", None)]


def test_a_skill_starting_while_its_precondition_is_false_is_caught_at_its_start(tmp_path: Path) -> None:
    steps, trace = run(tmp_path, FETCH, "go: R, S\ngrasp: R, S", effects={("go", "S"): {}})
    record = final(steps, "contract:grasp")
    assert (record.state, record.tick, record.node, record.line) == ("violated", 2, "grasp", "mission.xml:4")
    assert record.detail == ("grasp started while its precondition 'robot_at == kitchen && bottle_found' was false "
                             "(robot_at=home, bottle_found=true)")
    assert final(steps, "contract_preconditions").state == "violated"
    expect(trace, "precondition.txt")


def test_success_without_the_effect_is_caught_at_the_tick_it_is_reported(tmp_path: Path) -> None:
    steps, _ = run(tmp_path, FETCH, "go: R, S\ngrasp: R, S", effects={("go", "S"): {"robot_at": "kitchen"}})
    record = final(steps, "contract:grasp")
    assert (record.state, record.tick) == ("violated", 3)
    assert record.detail == "grasp answered SUCCESS, but holding is nothing, not right_arm (effect holding := right_arm)"


def test_running_longer_than_max_ticks_is_caught_at_the_answer_too_many(tmp_path: Path) -> None:
    steps, _ = run(tmp_path, FETCH, "go: R*13, S\ngrasp: R, S")  # GoTo: at most 12 RUNNING answers
    record = final(steps, "contract:go")
    assert (record.state, record.tick) == ("violated", 13)
    assert record.detail == "go answered RUNNING 13 times in a row; its contract allows at most 12"


def test_an_outcome_before_min_ticks_is_a_violation(tmp_path: Path) -> None:
    steps, _ = run(tmp_path, FETCH, "go: S\ngrasp: R, S")  # GoTo: at least 1 RUNNING answer
    record = final(steps, "contract:go")
    assert (record.state, record.tick) == ("violated", 1)
    assert record.detail == "go answered SUCCESS after 0 RUNNING answers; its contract needs at least 1"


def test_a_failure_whose_guard_is_false_is_a_violation_and_a_true_guard_is_not(tmp_path: Path) -> None:
    steps, _ = run(tmp_path, '<GoTo name="go" target="kitchen"/>', "go: R, F")
    record = final(steps, "contract:go")
    assert record.state == "violated" and record.detail == (
        "go answered FAILURE, but its guard 'path_blocked' was false (path_blocked=false)")
    steps, _ = run(tmp_path, '<GoTo name="go" target="kitchen"/>', "go: R, F", between={2: {"path_blocked": True}})
    assert final(steps, "contract:go").state == "satisfied"
    assert [c.fired for c in steps[2].environment] == [True]


def test_a_monitor_is_pending_while_its_skill_runs(tmp_path: Path) -> None:
    steps, _ = run(tmp_path, FETCH, "go: R, R, S\ngrasp: R, S")
    go = [s.monitor("contract:go") for s in steps]
    assert [(r.state, r.tick) for r in go if r is not None] == [
        ("satisfied", 0), ("pending", 1), ("pending", 1), ("satisfied", 3), ("satisfied", 3)]
    assert go[2] is not None and go[2].detail == "running: 2 of at most 12 RUNNING answers"


def test_a_halt_is_checked_for_its_effects_and_its_acknowledgement(tmp_path: Path) -> None:
    steps, _ = run(tmp_path, FETCH, "go: R", stop_at=2, effects={("go", "H"): {"robot_at": "table"}},
                   slow_halts_s=0.02, halt_bound_s=0.01)
    halt = steps[-1]
    assert (halt.tick, halt.root, [str(e) for e in halt.events]) == (3, "IDLE", ["go:H"])
    record = final(steps, "contract:go")
    assert (record.state, record.tick) == ("violated", 3)
    assert record.detail is not None and "to acknowledge its halt; the bound is 10 ms" in record.detail
    assert [(c.uid, c.outcome) for c in halt.leaves] == [(2, "H")]


def test_halt_effects_allow_any_of_their_values(tmp_path: Path) -> None:
    steps, _ = run(tmp_path, FETCH, "go: R", stop_at=2, effects={("go", "H"): {"robot_at": "kitchen"}})
    assert final(steps, "contract:go").state == "satisfied"
    assert steps[-1].leaves[0].picks == ("kitchen",)
    steps, _ = run(tmp_path, FETCH, "go: R", stop_at=2, effects={("go", "H"): {"robot_at": "table"}})
    assert final(steps, "contract:go").detail == (
        "go was halted, but robot_at is table, not home or kitchen (effect robot_at := any_of(robot_at, kitchen))")


def test_a_condition_must_answer_what_its_expression_says(tmp_path: Path) -> None:
    body = '<CheckCondition name="found" target="bottle" flag="found"/>'
    steps, _ = run(tmp_path, body, "found: F")
    record = final(steps, "contract:found")
    assert record.detail == "found answered FAILURE while 'bottle_found' was true (bottle_found=true)"


def test_two_running_skills_holding_one_arm_violate_resource_exclusion(tmp_path: Path) -> None:
    body = """<Parallel success_count="2" failure_count="1">
      <Grasp name="a" target="bottle" resources="right_arm"/>
      <Grasp name="b" target="bottle" resources="right_arm"/></Parallel>"""
    steps, _ = run(tmp_path, body, "a: R\nb: R", world={**SEED_WORLD, "robot_at": "kitchen"}, max_ticks=2)
    record = steps[1].monitor("resource_exclusion")
    assert record is not None and (record.state, record.tick, record.node) == ("violated", 1, "a")
    assert record.detail == "a and b both hold right_arm"


# --- the world -----------------------------------------------------------------------------------

def test_a_world_that_changes_unexplained_violates_the_frame(tmp_path: Path) -> None:
    steps, _ = run(tmp_path, FETCH, "go: R, R, S\ngrasp: R, S", between={2: {"bottle_held": True}})
    record = final(steps, "world")
    assert (record.state, record.tick) == ("violated", 2)
    assert record.detail == ("bottle_held changed from false to true, and no outcome of this tick's leaves nor an "
                             "environment update sets it")


def test_in_a_free_world_a_running_skills_effect_may_show_before_it_reports_but_nothing_else_may_change(
        tmp_path: Path) -> None:
    early_arrival = {3: {"robot_at": "kitchen"}}  # the base arrives while go still answers RUNNING
    steps, _ = run(tmp_path, FETCH, "go: R, R, R, S\ngrasp: R, S", between=early_arrival)
    assert final(steps, "world").state == "violated"  # a world stepped with the ticks: the model must explain it
    steps, _ = run(tmp_path, FETCH, "go: R, R, R, S\ngrasp: R, S", between=early_arrival, free_world=True)
    assert all(final(steps, name).state == "satisfied" for name in ("world", "contract:go", "contract:grasp"))
    steps, _ = run(tmp_path, FETCH, "go: R, R, R, S\ngrasp: R, S", between={3: {"bottle_held": True}},
                   free_world=True)
    record = final(steps, "world")
    assert (record.state, record.tick) == ("violated", 3)  # no running skill's outcome sets it


def test_a_start_the_contracts_do_not_allow_is_a_violation_at_tick_0(tmp_path: Path) -> None:
    steps, _ = run(tmp_path, FETCH, "go: R, S\ngrasp: R, S", world={**SEED_WORLD, "help_asked": True})
    record = steps[0].monitor("world")
    assert record is not None and (record.state, record.tick) == ("violated", 0)
    assert record.detail == "the run starts with help_asked=true; the contracts start it at false"


# --- tick propagation ----------------------------------------------------------------------------

def test_a_skill_answering_later_than_its_bound_violates_tick_propagation(tmp_path: Path) -> None:
    skills = FakeSkills()
    skills.timings[2] = [TickTiming("/nav", 2, 1, 0, 1_000_000, 2_000_000, 250_000_000)]
    steps, _ = run(tmp_path, FETCH, "go: R, R, S\ngrasp: R, S", skills=skills, tick_bound_s=0.1,
                   effects={("go", "S"): {"robot_at": "kitchen"}, ("grasp", "S"): FETCH_EFFECTS[("grasp", "S")]})
    record = final(steps, "propagation:/nav")
    assert (record.state, record.tick, record.node) == ("violated", 2, "go")
    assert record.detail == "/nav answered the tick of go after 250.0 ms; the bound is 100 ms"


def test_a_skill_fault_violates_tick_propagation_and_not_the_contract(tmp_path: Path) -> None:
    skills = FakeSkills()
    skills.faults[3] = [SkillFault("/nav", "127.0.0.1:9", 2, "go", SourceLocation("mission.xml", 3), "tick",
                                   FaultKind.DISCONNECTED, "the server closed the connection during the call", 0.001,
                                   0)]
    steps, _ = run(tmp_path, FETCH, "go: R, R, F", skills=skills)
    record = final(steps, "propagation:/nav")
    assert (record.state, record.tick, record.node, record.line) == ("violated", 3, "go", "mission.xml:3")
    assert record.detail == ("the tick of go got no answer from /nav at 127.0.0.1:9 (disconnected, after 1 ms): the "
                             "server closed the connection during the call")
    # the leaf's FAILURE is the client's, not the skill's: the contract monitor leaves it to propagation
    assert final(steps, "contract:go").state == "satisfied"


# --- properties and facts ------------------------------------------------------------------------

PROPERTIES = """
  - name: never_both
    never: running(go) && running(grasp)
  - name: grasp_soon
    response: {whenever: started(grasp), eventually: "!running(grasp)", within: 1}
  - name: held
    eventually: bottle_held
  - name: in_time
    termination: {within: 3}
"""


def test_property_monitors_read_the_nodes_and_the_world_of_each_tick(tmp_path: Path) -> None:
    steps, trace = run(tmp_path, FETCH, "go: R, S\ngrasp: R, R, S", PROPERTIES)
    states = {name: final(steps, name) for name in ("never_both", "grasp_soon", "held", "in_time")}
    assert (states["never_both"].state, states["held"].state) == ("satisfied", "satisfied")
    assert (states["grasp_soon"].state, states["grasp_soon"].tick) == ("violated", 3)
    assert (states["in_time"].state, states["in_time"].tick) == ("violated", 3)
    expect(trace, "properties.txt")


def test_a_liveness_property_not_achieved_is_pending_at_the_end(tmp_path: Path) -> None:
    steps, _ = run(tmp_path, FETCH, "go: R\ngrasp: S", PROPERTIES, max_ticks=3)
    record = final(steps, "held")
    assert (record.state, record.detail) == ("pending", "liveness: not achieved yet")


def test_started_and_halted_are_observed_for_composites_too(tmp_path: Path) -> None:
    body = """<ReactiveSequence name="guard">
      <CheckCondition name="ok" target="path" flag="blocked"/>
      <GoTo name="go" target="kitchen"/></ReactiveSequence>"""
    props = """
  - name: no_restart
    never: started(guard) && tick > 1
  - name: go_never_halted
    never: halted(go)
"""
    world = {**SEED_WORLD, "path_blocked": False}
    steps, _ = run(tmp_path, body, "ok: S, S, F\ngo: R", props, world=world, effects={})
    assert final(steps, "no_restart").state == "satisfied"
    record = final(steps, "go_never_halted")
    assert (record.state, record.tick) == ("violated", 3)


@pytest.mark.parametrize("mode", ["once", "exactly"])
def test_the_monitors_follow_the_executors_engine_in_both_tick_modes(tmp_path: Path, mode: str) -> None:
    from carve.runtime.machine import TickMode

    body = """<Sequence><RetryUntilSuccessful num_attempts="3"><GoTo name="go" target="kitchen"/>
      </RetryUntilSuccessful><Grasp name="grasp" target="bottle" resources="right_arm"/></Sequence>"""
    steps, _ = run(tmp_path, body, "go: R, F, R, S\ngrasp: R, S", mode=TickMode(mode))
    assert steps[-1].root == "SUCCESS"


def test_each_root_tick_is_computed_once_the_monitors_read_the_executors_engine(tmp_path: Path,
                                                                                monkeypatch: pytest.MonkeyPatch) -> None:
    from carve.runtime.engine import Engine

    steps_by_engine: dict[int, int] = {}
    step = Engine.step

    def counting_step(self: Engine, *args: Any, **kwargs: Any) -> Any:
        steps_by_engine[id(self)] = steps_by_engine.get(id(self), 0) + 1
        return step(self, *args, **kwargs)

    monkeypatch.setattr(Engine, "step", counting_step)
    steps, _ = run(tmp_path, FETCH, "go: R, R, S\ngrasp: R, S")
    assert steps[-1].root == "SUCCESS" and list(steps_by_engine.values()) == [4]
    assert [(c.uid, c.outcome) for c in steps[3].leaves] == [(2, "S"), (3, "R")]
