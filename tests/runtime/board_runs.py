"""Closed systems over blackboard entries, run both ways: scripted under the runtime
monitors, and replayed on the explicit engine ``carve verify`` explores.

Contracts that read and write typed blackboard entries only (no world variable) are
decided exactly by both: the run's blackboard is the tree's own, and the model's is the
same step function's. :func:`monitored_run` runs a tree with scripted leaves through the
executor and a :class:`RunMonitor`; :func:`replay` takes the run's recorded choices
through :class:`~carve.check.system.System` tick by tick and says, per tick, whether the
model allows it and which leaves started while their ``requires`` was false.
"""

from __future__ import annotations

import contextlib
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator

from carve.check.system import ChoiceError, Choices, System
from carve.model.contracts import BoundModel
from carve.model.ir import Tree
from carve.model.properties import Property
from carve.model.properties_yaml import load_for_tree
from carve.model.xml_loader import load_tree_string
from carve.runtime.executor import Executor
from carve.runtime.machine import Leaves
from carve.runtime.monitoring.facts import RecordingLeaves
from carve.runtime.monitoring.run_monitor import MonitorSettings, RunMonitor
from carve.runtime.monitoring.verdicts import Violation
from carve.runtime.scripted import ScriptedLeaves, parse_script_text
from carve.runtime.state import Value
from carve.runtime.trace import Trace, TraceStep, render_text

PRECONDITION = "started while its precondition"


@dataclass(frozen=True)
class Closed:
    tree: Tree
    bound: BoundModel
    properties: tuple[Property, ...]
    initial: dict[str, Value]  # every blackboard entry of the contracts, by name: its first initial value


@contextlib.contextmanager
def _directory(path: Path) -> Iterator[None]:
    old = os.getcwd()
    os.chdir(path)
    try:
        yield
    finally:
        os.chdir(old)


def closed_system(directory: Path, body: str, contracts: str, models: str) -> Closed:
    """The tree ``<BehaviorTree ID="Main">body</BehaviorTree>`` (leaf IDs declared in
    ``models``, a ``<TreeNodesModel>``'s content) bound to ``contracts`` (YAML)."""
    tree = load_tree_string(f'<root BTCPP_format="4"><BehaviorTree ID="Main">{body}</BehaviorTree>'
                            f'<TreeNodesModel>{models}</TreeNodesModel></root>', "mission.xml")
    (directory / "mission.contracts.yaml").write_text(contracts)
    (directory / "mission.yaml").write_text("contracts: [mission.contracts.yaml]\nproperties: []\n")
    with _directory(directory):  # locations relative to it, as in the expected traces
        bound, props = load_for_tree("mission.yaml", tree)
    initial = {v.name: v.initial[0] for v in bound.world.variables if v.blackboard}
    return Closed(tree, bound, tuple(props.properties), initial)


@dataclass(frozen=True)
class Run:
    steps: list[TraceStep]
    violations: list[Violation]

    def text(self) -> str:
        return render_text(Trace("mission.xml", "Main", steps=tuple(self.steps)))

    def at(self, tick: int) -> list[Violation]:
        return [v for v in self.violations if v.tick == tick and v.monitor.startswith("contract:")]


def monitored_run(system: Closed, leaves: str | Leaves, max_ticks: int = 8) -> Run:
    """The run of ``system`` with ``leaves`` (or a leaf script) under every runtime monitor."""
    inner = ScriptedLeaves(parse_script_text(leaves)) if isinstance(leaves, str) else leaves
    recording = RecordingLeaves(inner)
    monitor = RunMonitor(system.tree, system.bound, system.properties, recording, None, None, MonitorSettings(),
                         initial_entries=system.initial)
    executor = Executor(system.tree, recording, observers=[monitor], max_ticks=max_ticks,
                        advance_world=lambda _: monitor.before_tick(), initial_entries=dict(system.initial))
    monitor.start()
    executor.run()
    return Run(list(monitor.steps), list(monitor.board.events))


@dataclass(frozen=True)
class EngineTick:
    tick: int
    allowed: bool  # the model allows the leaves' answers the run recorded
    started_while_false: tuple[str, ...]  # the leaves that started while `requires` was false, in order
    problem: str = ""


def replay(system: Closed, run: Run) -> list[EngineTick]:
    """The run's root ticks on the explicit engine, up to the first it does not allow."""
    model = System(system.tree, system.bound)
    (state,) = model.initial_states()
    ticks: list[EngineTick] = []
    for step in run.steps[1:]:
        if step.root == "IDLE":  # the halt of the tree at the end: not a root tick
            break
        try:
            state, result = model.step_result(state, Choices(step.environment, step.leaves), tick=step.tick)
        except ChoiceError as exc:
            ticks.append(EngineTick(step.tick, False, (), str(exc)))
            break
        recorded = [[(e.uid, e.outcome) for e in events] for events in step.passes]
        replayed = [[(e.uid, e.outcome) for e in events] for events in result.passes]
        assert (result.status.name, replayed) == (step.root, recorded), f"tick {step.tick} replays differently"
        names = tuple(system.tree.node(uid).name for uid in state.observation.violations)
        ticks.append(EngineTick(step.tick, True, names))
    return ticks
