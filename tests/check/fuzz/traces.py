"""Runs and counterexamples, both ways between the fuzzer's runtime and carve's model.

- :func:`run_trace`: a concrete run as a trace of carve's schema (the choices of every
  tick included), so ``carve replay RUN.jsonl`` steps it through the model;
- :func:`model_rejects`: whether carve's closed system (:class:`carve.check.system.System`)
  admits the run tick for tick. A contract-conforming run the model rejects is a
  behaviour the engines never see: the root of a false PROVED;
- :func:`runtime_rejects`: whether an engine's counterexample, choice for choice, is a
  run of the fuzzer's runtime (the contracts as the fuzzer reads them), and shows what
  it claims. A counterexample that is not is a false VIOLATED.
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

from carve.check.system import ChoiceError, Choices, System, SystemState
from carve.errors import CarveError
from carve.model.properties import Property, PropertyKind
from carve.runtime.property_monitors import MonitorStatus, monitor_for
from carve.runtime.state import TreeState, Value
from carve.runtime.status import Status
from carve.runtime.trace import MonitorRecord, Trace, TraceEvent, TraceStep
from tests.check.fuzz.concrete import ConcreteRun, ConcreteSystem, EndlessTick
from tests.check.fuzz.evidence import ConcreteView, is_liveness
from tests.check.fuzz.expressions import NotEvaluable, OutOfDomain
from tests.check.fuzz.leaves import NotAllowed, ScriptedPolicy


def run_trace(system: ConcreteSystem, run: ConcreteRun, props: Sequence[Property], tree_path: str,
              properties_path: str) -> Trace:
    """``run`` in carve's trace schema, with the monitors of ``props`` at every tick."""
    tree = system.tree
    monitors = [monitor_for(p) for p in props]
    memories: list[object] = [None] * len(monitors)
    since: list[tuple[str, int]] = [("", 0)] * len(monitors)

    def records(index: int) -> tuple[MonitorRecord, ...]:
        view = ConcreteView(system, run.snapshots[index])
        out = []
        for i, monitor in enumerate(monitors):
            try:
                memories[i] = monitor.initial(view) if index == 0 else monitor.step(memories[i], view)
                state = monitor.status(memories[i]).value
            except NotEvaluable:
                state = "pending"
            if since[i][0] != state:
                since[i] = (state, index)
            out.append(MonitorRecord(monitor.prop.name, state, since[i][1]))
        return tuple(out)

    first = run.snapshots[0]
    steps = [TraceStep(0, "IDLE", (), (), tuple(sorted(first.world.items())), run.initial.blackboard, (), (),
                       records(0))]
    previous = run.initial
    for record in run.ticks:
        after = record.state
        passes = tuple(tuple(TraceEvent(e.uid, e.name, e.outcome, str(tree.node(e.uid).location)) for e in events)
                       for events in record.result.passes)
        changed = tuple((uid, Status(after.status[uid]).name) for uid in range(1, len(after.status))
                        if after.status[uid] != previous.status[uid])
        world = tuple(sorted(run.snapshots[record.tick].world.items()))
        steps.append(TraceStep(record.tick, record.result.status.name, passes, changed, world, after.blackboard,
                               record.environment, record.leaves, records(record.tick)))
        previous = after
    return Trace(tree_path, tree.main_tree_id, system.mode.value, system.period_ms, None, None, None, tuple(steps),
                 properties_path)


def _model_initial(model: System, run: ConcreteRun) -> SystemState | None:
    world = run.snapshots[0].world
    board = dict(run.initial.blackboard)
    for state in model.initial_states():
        if dict(state.world) == world and dict(state.tree.blackboard) == board:
            return state
    return None


def model_rejects(model: System, run: ConcreteRun) -> str | None:
    """Why carve's model does not admit ``run`` tick for tick (None when it does)."""
    state = _model_initial(model, run)
    if state is None:
        return "the run's initial state is not an initial state of the model"
    for record in run.ticks:
        try:
            state, result = model.step_result(state, Choices(record.environment, record.leaves), tick=record.tick)
        except ChoiceError as error:
            return f"tick {record.tick}: the model does not allow what the run did: {str(error).splitlines()[0]}"
        except CarveError as error:
            return f"tick {record.tick}: the model raised: {str(error).splitlines()[0]}"
        if result.status is not record.result.status:
            return f"tick {record.tick}: the run's root returned {record.result.status.name}, the model's " \
                   f"{result.status.name}"
        if result.raw_passes != record.result.raw_passes:
            return f"tick {record.tick}: the leaf events differ: the run's {record.result.raw_passes}, the model's " \
                   f"{result.raw_passes}"
        if dict(state.world) != run.snapshots[record.tick].world:
            return f"tick {record.tick}: the world values differ: the run's {run.snapshots[record.tick].world}, " \
                   f"the model's {dict(state.world)}"
    return None


def runtime_rejects(system: ConcreteSystem, trace: Trace, prop: Property) -> str | None:
    """Why the counterexample (or witness) ``trace`` is not a run of the fuzzer's runtime
    showing what it claims (None when it is). A lasso's loop is not closed here: the
    model's states abstract the clock; its prefix must be a run that stays pending."""
    first = trace.steps[0]
    world: dict[str, Value] = dict(first.world)
    state = system.engine.initial_state(dict(first.blackboard))
    counts: dict[int, int] = {}
    policy = ScriptedPolicy()
    views = [ConcreteView(system, system.snapshot(0, state, world, None, ()))]
    endless_at: int | None = None
    for step in trace.steps[1:]:
        policy.load(step.environment, step.leaves)
        never_returns = bool(getattr(step, "never_returns", False))
        try:
            state, world, counts, record, violations = system.tick(step.tick, state, world, counts, policy,
                                                                   detect_endless=never_returns)
        except EndlessTick:
            endless_at = step.tick  # only looked for in a tick the trace says never returns
            break
        except NotAllowed as error:
            return f"tick {step.tick}: the contracts do not allow it: {error}"
        except (CarveError, NotEvaluable, OutOfDomain) as error:
            return f"tick {step.tick}: the runtime raised {type(error).__name__}: {str(error).splitlines()[0]}"
        if never_returns:
            return f"tick {step.tick}: the trace says the tick never returns; on the runtime it returns"
        if policy.leaves or policy.environment:
            return f"tick {step.tick}: the tick ended with recorded choices left: {policy.leaves or policy.environment}"
        events = [[(e.uid, e.outcome) for e in events] for events in step.passes]
        if [[(e.uid, e.outcome) for e in p] for p in record.result.passes] != events:
            return f"tick {step.tick}: the leaf events differ from the trace's"
        if record.result.status.name != step.root:
            return f"tick {step.tick}: the root returned {record.result.status.name}, the trace says {step.root}"
        views.append(ConcreteView(system, system.snapshot(step.tick, state, world, record.result, violations)))
    return _claim_problem(prop, trace, views, endless_at)


def _claim_problem(prop: Property, trace: Trace, views: list[ConcreteView], endless_at: int | None) -> str | None:
    monitor = monitor_for(prop)
    memory: object = None
    statuses = []
    try:
        for i, view in enumerate(views):
            memory = monitor.initial(view) if i == 0 else monitor.step(memory, view)
            statuses.append(monitor.status(memory))
    except NotEvaluable as error:
        return f"the property cannot be evaluated on the runtime's states: {error}"
    if endless_at is not None:
        never_returns = getattr(monitor, "never_returns", None)
        if never_returns is not None:
            statuses.append(monitor.status(never_returns(memory)))
    if prop.kind is PropertyKind.REACHABLE:
        return None if MonitorStatus.SATISFIED in statuses else "the runtime's run never reaches the formula"
    if is_liveness(prop):
        if endless_at is not None:  # owed when the tick that never returns starts, owed forever
            return None if statuses[-1] is MonitorStatus.PENDING else \
                f"the property is not pending when tick {endless_at} never returns on the runtime"
        if trace.loop_start is None:
            return "a liveness counterexample without a loop nor a tick that never returns"
        if any(s is not MonitorStatus.PENDING for s in statuses[trace.loop_start:]):
            return "the property is not pending all along the runtime's run of the loop"
        return None
    return None if MonitorStatus.VIOLATED in statuses else "the runtime's run does not violate the property"


def write_run(path: Path, trace: Trace) -> None:
    from carve.runtime.trace import write_jsonl
    write_jsonl(trace, path)


__all__ = ["run_trace", "model_rejects", "runtime_rejects", "write_run", "TreeState"]
