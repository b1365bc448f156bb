"""carve for people who script: load, verify, tick and run trees from Python.

``import carve`` gives these names lazily (:mod:`carve` re-exports them on first use, so
importing the package stays as cheap as the command line needs)::

    tree = carve.load_tree("trees/fetch_bottle.xml")
    for result in carve.verify(tree, "properties/fetch_bottle.yaml", engine="explicit"):
        print(result.property.name, result.verdict, result.seconds)
    trace = carve.tick(tree, "trees/fetch_bottle.script", ticks=6)
    outcome = carve.run("trees/fetch_bottle.xml", robot="kinematic")

The results are carve's own immutable records: :class:`~carve.check.verdict.CheckResult`
(with its :class:`~carve.check.verdict.Verdict` and counterexample
:class:`~carve.runtime.trace.Trace`), :class:`~carve.runtime.trace.TraceStep`,
:class:`~carve.runtime.run.RunResult`. Bad input raises :class:`~carve.errors.CarveError`
with the file and line (``error.location``), as the command line reports it. This module
sits on top, as the command line does: nothing below imports it. See ``docs/api.md``.
"""

from __future__ import annotations

import io
import os
from dataclasses import dataclass
from pathlib import Path
from typing import IO, TYPE_CHECKING, Iterable, Iterator, Mapping

from carve.check.verdict import ENGINES, CheckResult
from carve.errors import CarveError, SourceLocation
from carve.model.ir import Tree
from carve.runtime.machine import TickMode
from carve.runtime.scripted import LeafScript
from carve.runtime.trace import Trace, TraceEvent, TraceStep

if TYPE_CHECKING:  # carve.runtime.run brings the skills and the robot: imported by run() only
    from carve.runtime.run import RunOptions, RunResult

__all__ = ["Verification", "leaf_script", "load_tree", "read_trace", "run", "tick", "verify"]

#: A file's path, as ``open`` takes it.
StrPath = str | os.PathLike[str]
#: ``verify(mode=...)``: how the root is ticked (``carve verify --mode``).
MODES = tuple(mode.value for mode in TickMode)
#: Where scripting enums given to :func:`load_tree` are said to come from, in messages.
_ENUMS_ARGUMENT = SourceLocation("load_tree(enums=...)")


def load_tree(path: StrPath, *, semantics: str | int | None = None, enums: Mapping[str, int] | None = None,
              main_tree: str | None = None) -> Tree:
    """The tree of a BehaviorTree.CPP XML file (and the files it includes), expanded.

    ``semantics``: the BT.CPP whose tick rules it gets, 3 (3.8) or 4 (4.10); None: its
    file's (``BTCPP_format``). ``enums``: scripting enums, as BT.CPP's
    ``registerScriptingEnum`` (a contracts file's ``enums:`` are added by :func:`verify`).
    ``main_tree``: the tree to execute, instead of the file's ``main_tree_to_execute``.
    What BT.CPP accepts but looks like a mistake is in ``tree.warnings``.
    """
    from carve.model.enums import EnumValue, check_name, with_enums
    from carve.model.semantics import Semantics
    from carve.model.xml_loader import load_tree as load

    tree = load(path, main_tree).with_semantics(Semantics.parse(str(semantics)) if semantics is not None else None)
    declared = []
    for name, value in (enums or {}).items():
        check_name(name, _ENUMS_ARGUMENT)
        if isinstance(value, bool) or not isinstance(value, int):
            raise CarveError(f"the scripting enum '{name}' needs an integer value", _ENUMS_ARGUMENT,
                             expected="an int", found=repr(value))
        declared.append(EnumValue(name, value, _ENUMS_ARGUMENT))
    return with_enums(tree, declared)


@dataclass(frozen=True)
class Verification:
    """What :func:`verify` decided: one :class:`CheckResult` per property, in the file's
    order. Iterate over it, or look a property up by name (``verification["p"]``)."""

    tree: Tree  # the tree as verified: with its contracts' scripting enums
    results: tuple[CheckResult, ...]
    assumed: tuple[str, ...] = ()  # leaves without a contract: "anything may happen"

    def __iter__(self) -> Iterator[CheckResult]:
        return iter(self.results)

    def __len__(self) -> int:
        return len(self.results)

    def __getitem__(self, name: str) -> CheckResult:
        for result in self.results:
            if result.property.name == name:
                return result
        raise KeyError(f"no property '{name}' was verified; the properties: "
                       f"{', '.join(r.property.name for r in self.results) or '(none)'}")

    @property
    def passed(self) -> bool:
        """Every property proved (a reachable one: reached); bounded results, unknowns
        and timeouts never pass."""
        return all(result.passed for result in self.results)

    @property
    def exit_code(self) -> int:
        """What ``carve verify`` would exit with: 0 all proved or reached, 1 some violated
        or unreachable, 3 some unknown or only bounded."""
        from carve.check.reports import exit_code

        return exit_code(list(self.results), False)

    def report(self) -> str:
        """The text ``carve verify`` prints: a line per property, then each
        counterexample and witness."""
        from carve.check.reports import to_text

        return to_text(list(self.results), self.tree)


def verify(tree: Tree | StrPath, properties: StrPath, *, engine: str = "auto", timeout_s: float = 30.0,
           only: Iterable[str] = (), mode: str | None = None, period_ms: int = 100, jobs: int = 1,
           strict: bool = False) -> Verification:
    """Prove or refute the properties of ``properties`` (a properties file, which names
    its contracts files) on ``tree`` (a :class:`Tree` or a file's path).

    ``engine``: one of :data:`~carve.check.verdict.ENGINES` (``auto`` by default);
    ``timeout_s`` [s] is each property's time; ``only``: these properties (default:
    all); ``mode``: ``once``, ``exactly`` or ``root`` (default: the semantics');
    ``period_ms`` [ms]: the time between root ticks; ``jobs``: processes for the symbolic
    engines; ``strict``: a leaf without a contract is an error. As ``carve verify``.
    """
    from carve.check.verify import verify as decide
    from carve.model.inputs import with_enums_of
    from carve.model.properties_yaml import load_for_tree

    if engine not in ENGINES:
        raise CarveError(f"unknown engine '{engine}'", found=engine, choices=ENGINES)
    if mode is not None and mode not in MODES:
        raise CarveError(f"unknown tick mode '{mode}'", found=mode, choices=MODES)
    loaded = load_tree(tree) if not isinstance(tree, Tree) else tree
    loaded = with_enums_of(loaded, (), str(properties))
    tick_mode = TickMode.for_semantics(loaded.semantics, TickMode(mode) if mode else None)
    bound, props = load_for_tree(properties, loaded)
    assumed = tuple(loaded.node(uid).name for uid in bound.assumed)
    if strict and assumed:
        raise CarveError(f"strict: assumed 'anything may happen' for leaves without a contract: {', '.join(assumed)}",
                         loaded.root.location, expected="a contract for every leaf")
    wanted = tuple(only)
    names = [p.name for p in props.properties]
    for name in wanted:
        if name not in names:
            raise CarveError(f"unknown property '{name}'", found=name, choices=names)
    selected = [p for p in props.properties if not wanted or p.name in wanted]
    results = decide(loaded, bound, selected, engine=engine, timeout_s=timeout_s, mode=tick_mode,
                     period_ms=period_ms, jobs=jobs)
    return Verification(loaded, tuple(results), assumed)


def leaf_script(text: str) -> LeafScript:
    """A leaf script from its text (the format of ``carve tick --script``: one line per
    leaf, ``NAME: R, R, S``; ``default: S``; ``@set TICK key = type:value``; ``@halt TICK``)."""
    from carve.runtime.scripted import parse_script_text

    return parse_script_text(text, "<leaf_script>")


def tick(tree: Tree | StrPath, script: LeafScript | StrPath, ticks: int, *, exactly: bool = False,
         period_ms: int = 100) -> Trace:
    """Tick ``tree`` ``ticks`` times, BT.CPP-exact, with leaves answering as ``script``
    says (a :class:`LeafScript` or a script file's path), as ``carve tick`` does.

    The trace's first step is the initial state (tick 0); each further one is a root
    tick: its ``root`` status, its ``passes`` of leaf events (``S F R``, ``H`` halted),
    the statuses that changed and the blackboard after it. A script's ``@halt N`` is one
    more step after tick N, numbered N, with root ``IDLE``. ``exactly``: BT.CPP 4's
    ``tickExactlyOnce`` instead of ``tickOnce``; ``period_ms`` [ms]: the simulated time
    between root ticks, what timers count.
    """
    from carve.runtime.engine import Engine
    from carve.runtime.nodes.entry_updates import write_entries
    from carve.runtime.scripted import ScriptedLeaves, load_script
    from carve.runtime.state import TreeState
    from carve.runtime.status import Status

    if isinstance(ticks, bool) or not isinstance(ticks, int) or ticks < 1:
        raise CarveError("tick() needs a positive number of root ticks", expected="ticks >= 1", found=repr(ticks))
    if period_ms <= 0:
        raise CarveError("the period between root ticks must be positive", expected="period_ms >= 1",
                         found=repr(period_ms))
    loaded = load_tree(tree) if not isinstance(tree, Tree) else tree
    plan = script if isinstance(script, LeafScript) else load_script(Path(script))
    plan.check(loaded)
    mode = TickMode.for_semantics(loaded.semantics, TickMode.EXACTLY if exactly else None)
    engine = Engine(loaded)
    leaves = ScriptedLeaves(plan)
    events: dict[tuple[int, str], TraceEvent] = {}

    def event(uid: int, name: str, outcome: str) -> TraceEvent:
        made = events.get((uid, outcome))
        if made is None:
            made = events[(uid, outcome)] = TraceEvent(uid, name, outcome, str(loaded.node(uid).location))
        return made

    def changed(before: TreeState, after: TreeState) -> tuple[tuple[int, str], ...]:
        return tuple((uid, Status(after.status[uid]).name) for uid in range(1, len(after.status))
                     if after.status[uid] != before.status[uid])

    # the loop of carve.runtime.tick_trace.scripted_trace, keeping the states (a test
    # checks that both print the same)
    state = engine.initial_state()
    steps = [TraceStep(0, "IDLE", blackboard=state.blackboard)]
    for number in range(1, ticks + 1):
        state = write_entries(engine, state, {engine.storage_key(key): value
                                              for when, key, value in plan.sets if when == number})
        after, result = engine.step(state, leaves, mode)
        passes = tuple(tuple(event(e.uid, e.name, e.outcome) for e in pass_) for pass_ in result.passes)
        steps.append(TraceStep(number, result.status.name, passes, changed(state, after), blackboard=after.blackboard))
        state = after
        if number in plan.halts:
            after, halted = engine.halt_tree(state, leaves)
            steps.append(TraceStep(number, "IDLE", (tuple(event(e.uid, e.name, e.outcome) for e in halted),),
                                   changed(state, after), blackboard=after.blackboard))
            state = after
        state = state.with_time(state.now_ms + period_ms)
    file = loaded.files[0] if loaded.files else loaded.main_tree_id
    return Trace(file, loaded.main_tree_id, mode.value, period_ms, steps=tuple(steps))


def run(tree: StrPath | RunOptions, *, properties: StrPath | None = None, no_properties: bool = False,
        skills: str = "local", robot: str = "mujoco", script: StrPath | None = None, max_ticks: int | None = 1000,
        period_ms: int = 100, realtime: bool = False, exactly: bool = False, semantics: str | int | None = None,
        enums: Mapping[str, int] | None = None, trace_out: StrPath | None = None, on_violation: str = "log",
        fault: str | None = None, out: IO[str] | None = None, err: IO[str] | None = None) -> RunResult:
    """Run a tree against its skills with the monitors on, as ``carve run`` does, and
    return its :class:`RunResult` (``summary``, ``exit_code``, ``violations``, the
    ``steps`` and the ``trace_path`` of the trace file).

    The defaults are the command's: the seed skills in this process on the MuJoCo robot
    (``robot="kinematic"``: no physics), ``properties/<tree stem>.yaml`` when it exists
    (``no_properties``: none), the trace written to ``<tree stem>.run.jsonl`` in the
    current directory (``trace_out``: elsewhere). ``skills``: ``local``, ``remote`` or
    ``scripted`` (``script``: the leaf script). What the command prints per tick and in
    its summary goes to ``out`` (default: nowhere) and its notes to ``err`` (default:
    standard error). Every other option of ``carve run``: pass a :class:`RunOptions`
    instead of the tree (then no other argument may be given).
    """
    from carve.runtime.run import Run, RunOptions

    if isinstance(tree, RunOptions):
        given = {"properties": properties, "script": script, "semantics": semantics, "enums": enums,
                 "trace_out": trace_out, "fault": fault}
        extra = sorted(name for name, value in given.items() if value is not None)
        if extra:
            raise CarveError("run() takes either RunOptions or the options as arguments, not both",
                             expected="run(RunOptions(...)) or run(tree, ...)", found=", ".join(extra))
        options = tree
    else:
        options = RunOptions(
            str(tree), properties=str(properties) if properties is not None else None, no_properties=no_properties,
            skills=skills, robot=robot, script=str(script) if script is not None else None, max_ticks=max_ticks,
            period_ms=period_ms, realtime=realtime, exactly=exactly,
            semantics=str(semantics) if semantics is not None else None,
            enums=tuple(f"{name}={value}" for name, value in (enums or {}).items()),
            trace_out=str(trace_out) if trace_out is not None else None, on_violation=on_violation, fault=fault)
    execution = Run(options, out if out is not None else io.StringIO(), err)
    execution.prepare()
    with execution:
        return execution.execute()


def read_trace(path: StrPath) -> Trace:
    """A trace file (JSON lines) as ``carve verify --trace-out`` and ``carve run`` write
    it: a counterexample, a witness or a recorded run."""
    from carve.runtime.trace import read_jsonl

    return read_jsonl(Path(path))
