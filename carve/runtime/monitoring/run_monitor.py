"""The executor's observer that runs every monitor and makes the run's trace, tick by tick.

:class:`RunMonitor` is a :class:`~carve.runtime.executor.TickObserver`. Around each root
tick it

1. observes the world at the start of the tick (``before_tick``, called by the run's
   ``advance_world`` hook once the robot has moved on; for the first tick, the initial
   observation);
2. after the tick, reads what each node did from the executor's observing engine and
   the recorded leaf calls (:mod:`.facts`; ``observes_nodes`` asks the executor for
   it, so the tick is computed once), observes the world again, takes the skill
   leaves' tick timings and faults;
3. runs the monitors: contracts (:mod:`.contracts`), the world's frame
   (:mod:`.world`), tick propagation (:mod:`.propagation`), the period of the executor,
   and the properties (:mod:`.properties`);
4. hands the tick's :class:`~carve.runtime.trace.TraceStep` (the schema of
   counterexamples, every monitor's record included) to ``on_step``, and the tick's new
   violations to ``on_violation`` (which may ask the executor to stop).

When the executor halts the tree at the end (a stop, or ``max_ticks``), the halt (replayed
on the monitor's own engine, :class:`~.facts.Shadow`) becomes one more step, ``tick`` = last tick + 1, root ``IDLE``, one pass of ``H`` events: the
contract and world monitors check it; the property monitors, which read root ticks, do
not.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass
from typing import Callable, Mapping, Protocol, Sequence

from carve.model.contracts import BoundModel
from carve.model.ir import Tree
from carve.model.properties import Property
from carve.model.world import World
from carve.runtime.executor import TickRecord
from carve.runtime.machine import LeafEvent, TickMode
from carve.runtime.monitoring.contracts import ContractMonitors, ContractReport, Worlds
from carve.runtime.monitoring.expressions import Evaluator
from carve.runtime.monitoring.facts import RecordingLeaves, Shadow, TickFacts, initial_facts, observed_facts
from carve.runtime.monitoring.properties import PropertyMonitors, RunView, resource_conflicts
from carve.runtime.monitoring.propagation import PropagationMonitors
from carve.runtime.monitoring.verdicts import PERIOD, Board, Violation
from carve.runtime.monitoring.world import ObservationError, WorldMonitor, WorldObserver
from carve.runtime.state import TreeState, Value
from carve.runtime.status import Status
from carve.runtime.trace import EnvironmentChoice, LeafChoice, TraceEvent, TraceStep
from carve.skills.faults import SkillFault, TickTiming
from carve.skills.leaves import HaltAfterFault



class SkillRecords(Protocol):
    """What the monitors read of the skill leaves (``SkillLeaves`` has it, and
    ``take_halts_after_faults``, read when there)."""

    def take_timings(self) -> list[TickTiming]: ...

    def take_faults(self) -> list[SkillFault]: ...


@dataclass(frozen=True)
class MonitorSettings:
    """``period_ms`` [ms] between ticks; ``wall_clock``: durations are also bounded in
    seconds; ``tick_bound_s`` [s] a skill may take to answer a tick, ``halt_bound_s``
    [s] to acknowledge a halt. ``free_world``: the world moves on its own, between and
    during ticks (a robot of its own, not stepped by the run), so a variable that an
    outcome of a RUNNING leaf assigns may change before the leaf reports the outcome."""

    period_ms: int = 100
    mode: TickMode | None = None  # None: the default of the tree's semantics
    wall_clock: bool = False
    tick_bound_s: float = 0.1
    halt_bound_s: float = 0.5
    free_world: bool = False


def _no_violation(events: list[Violation]) -> None:
    pass


def _no_step(step: TraceStep) -> None:
    pass


class RunMonitor:
    """The monitors of one run of ``tree`` (see the module's docstring).

    ``bound`` and ``properties`` come from the properties file (None and () without one);
    ``recording`` wraps the leaves the executor ticks; ``skills`` gives their timings and
    faults; ``observer`` the world variables (None: no world is observed).
    """

    #: The executor's engine must observe every node (see :class:`~carve.runtime.executor.TickObserver`).
    observes_nodes = True

    def __init__(self, tree: Tree, bound: BoundModel | None, properties: Sequence[Property],
                 recording: RecordingLeaves, skills: SkillRecords | None, observer: WorldObserver | None,
                 settings: MonitorSettings, *, servers: Sequence[str] = (),
                 initial_entries: Mapping[str, Value] | None = None,
                 on_step: Callable[[TraceStep], None] = _no_step,
                 on_violation: Callable[[list[Violation]], None] = _no_violation,
                 keep_steps: int = 10_000) -> None:
        self.tree = tree
        self.bound = bound
        self.recording = recording
        self.skills = skills
        self.observer = observer
        self.settings = settings
        self.on_step = on_step
        self.on_violation = on_violation
        self.shadow = Shadow(tree)
        self.board = Board(tree)
        self.properties = PropertyMonitors(tree, bound, properties, self.board) if bound is not None else None
        self.evaluator = Evaluator(tree, bound or BoundModel(World(()), (), ()), self.shadow.engine.storage_key)
        self.contracts = ContractMonitors(tree, bound, self.evaluator, self.board, period_ms=settings.period_ms,
                                          wall_clock=settings.wall_clock, halt_bound_s=settings.halt_bound_s) \
            if bound is not None else None
        self.propagation = PropagationMonitors(tree, self.board, servers, settings.tick_bound_s)
        self.board.add(PERIOD)
        self.world_monitor = WorldMonitor(bound, self.board)
        self.state: TreeState = self.shadow.initial_state(initial_entries or {})
        self.world: dict[str, Value] = {}
        self._start_world: dict[str, Value] | None = None
        self.stale: frozenset[str] = frozenset()  # world variables the last observation could not read
        self._reported = 0
        self._names = {node.uid: node.name for node in tree.nodes}
        self._lines = {node.uid: str(node.location) for node in tree.nodes}
        self.steps: deque[TraceStep] = deque(maxlen=keep_steps)  # the last ones (the trace file has them all)
        self.last_tick = 0

    # -- observing the world -----------------------------------------------------------------

    def _observe(self) -> tuple[dict[str, Value], str | None]:
        """The world now; when the observers fail, what they could observe over the last values,
        the error, and the variables that are stale (:attr:`stale`)."""
        self.stale = frozenset()
        if self.observer is None:
            return dict(self.world), None
        declared = self.world_monitor.variables
        try:
            observed = dict(self.observer.observe())
            error = None
        except ObservationError as exc:
            observed, error = exc.partial, str(exc)
        except Exception as exc:
            observed, error = {}, f"{type(exc).__name__}: {exc}"
        if error is not None:
            self.stale = frozenset(name for name in (declared or self.world) if name not in observed)
            observed = {**self.world, **observed}
        return {k: v for k, v in sorted(observed.items()) if not declared or k in declared}, error

    def start(self) -> TraceStep:
        """The state before the first tick (tick 0): observe, run every monitor's initial step."""
        world, error = self._observe()
        self.world = world
        self.world_monitor.initial(world, error)
        facts = initial_facts(self.state)
        if self.properties is not None:
            self.properties.step(RunView(self.evaluator, facts, world))
        step = TraceStep(0, "IDLE", (), (), tuple(sorted(world.items())), self.state.blackboard, (), (),
                         self.board.records())
        self._emit(step)
        return step

    def unobserved(self) -> list[str]:
        """The declared world variables no observer reports (the monitors cannot read them)."""
        return self.world_monitor.unobserved(self.world)

    def before_tick(self) -> None:
        """The world has moved on (the robot advanced): observe it as the next tick starts."""
        self._start_world, error = self._observe()
        if error is not None:
            self._start_world = None

    # -- TickObserver -----------------------------------------------------------------------

    def on_tick(self, record: TickRecord) -> None:
        before = self.state.with_time(record.time_ms)
        facts = observed_facts(record.tick, before, record.state, record.result, self.recording.take())
        self.state = facts.after
        self.last_tick = record.tick
        previous = self.world
        start = self._start_world if self._start_world is not None else previous
        self._start_world = None
        world, error = self._observe()
        timings, faults, halts = self._records()
        report = self._contracts(facts, Worlds(previous, start, world, self.stale), faults)
        self.world_monitor.on_tick(record.tick, previous, world, report.assigned | self._running_effects(facts), error,
                                   self.stale)
        self.propagation.on_tick(record.tick, timings, faults, halts)
        self._period(record)
        if self.properties is not None and self.bound is not None:
            self.properties.step(RunView(self.evaluator, facts, world, tuple(report.precondition_violations),
                                         resource_conflicts(self.bound, facts)))
        self.world = world
        self._emit(self._step(facts, previous, start, world, report))

    def on_halt(self, tick: int, events: tuple[LeafEvent, ...]) -> None:
        answers = self.recording.take()
        facts = self.shadow.halt(tick + 1, self.state, answers)
        self.state = facts.after
        previous = self.world
        world, error = self._observe()
        timings, faults, halts = self._records()
        report = self._contracts(facts, Worlds(previous, previous, world, self.stale), faults)
        self.world_monitor.on_tick(facts.tick, previous, world, report.assigned, error, self.stale)
        self.propagation.on_tick(facts.tick, timings, faults, halts)
        self.world = world
        self._emit(self._step(facts, previous, previous, world, report))

    # -- helpers ----------------------------------------------------------------------------

    def _period(self, record: TickRecord) -> None:
        """The ``period`` monitor: periods missed, charged to the tick that overran or started late."""
        period = self.settings.period_ms
        if record.late_periods:
            self.board.violate(PERIOD, record.tick, f"tick {record.tick} started {_periods(record.late_periods)} "
                                                    f"late (every {period} ms), though no tick overran: carve "
                                                    "was delayed between the ticks (not scheduled in time, or "
                                                    "slow monitors)")
        if record.overran_periods:
            took = f"from {record.time_ms} to {record.end_ms} ms" if record.end_ms is not None else \
                f"for {record.wall_s * 1000:.0f} ms"
            world = f", after the world's step of {record.world_s * 1000:.0f} ms" if record.world_s >= 0.0005 else ""
            self.board.violate(PERIOD, record.tick, f"tick {record.tick} overran its period of {period} ms (it ran "
                                                    f"{took}{world}): {_periods(record.overran_periods)} skipped, "
                                                    f"no tick in {'it' if record.overran_periods == 1 else 'them'}")

    def _running_effects(self, facts: TickFacts) -> set[str]:
        """With a free world: the variables the outcomes of the leaves RUNNING after the tick assign."""
        if not self.settings.free_world or self.bound is None:
            return set()
        return {assignment.target for uid, contract in self.bound.contracts if facts.running(uid)
                for outcome in contract.outcomes for assignment in outcome.effects}

    def _records(self) -> tuple[list[TickTiming], list[SkillFault], list[HaltAfterFault]]:
        if self.skills is None:
            return [], [], []
        take_halts = getattr(self.skills, "take_halts_after_faults", None)  # skill leaves have it
        return self.skills.take_timings(), self.skills.take_faults(), take_halts() if take_halts is not None else []

    def _contracts(self, facts: TickFacts, worlds: Worlds, faults: list[SkillFault]) -> ContractReport:
        if self.contracts is None:
            return ContractReport([LeafChoice(call.uid, call.outcome) for call in facts.calls])
        ticks = frozenset(f.uid for f in faults if f.call != "halt")
        halts = frozenset(f.uid for f in faults if f.call == "halt")
        return self.contracts.on_tick(facts, worlds, ticks, halts)

    def _environment(self, previous: Mapping[str, Value], start: Mapping[str, Value]) -> tuple[EnvironmentChoice, ...]:
        """Per environment update, whether it fired: one of its variables changed between the ticks."""
        if self.bound is None:
            return ()
        choices = []
        for update in self.bound.world.updates:
            targets = [a.target for a in update.assignments]
            fired = any(t in previous and t in start and previous[t] != start[t] for t in targets)
            choices.append(EnvironmentChoice(update.name, fired))
        return tuple(choices)

    def _step(self, facts: TickFacts, previous: Mapping[str, Value], start: Mapping[str, Value],
              world: Mapping[str, Value], report: ContractReport) -> TraceStep:
        names, lines = self._names, self._lines
        passes = tuple(tuple(TraceEvent(uid, names[uid], outcome, lines[uid]) for uid, outcome in events)
                       for events in facts.passes)
        before, after = facts.before.status, facts.after.status
        changed = tuple((uid, Status(after[uid]).name) for uid in range(1, len(after)) if after[uid] != before[uid])
        root = "IDLE" if facts.is_halt else Status(facts.root).name
        return TraceStep(facts.tick, root, passes, changed, tuple(sorted(world.items())), facts.after.blackboard,
                         self._environment(previous, start) if not facts.is_halt else (), tuple(report.choices),
                         self.board.records())

    def _emit(self, step: TraceStep) -> None:
        self.steps.append(step)
        self.on_step(step)
        new = self.board.events[self._reported:]
        self._reported = len(self.board.events)
        if new:
            self.on_violation(list(new))


def _periods(count: int) -> str:
    return f"{count} period{'s' if count != 1 else ''}"
