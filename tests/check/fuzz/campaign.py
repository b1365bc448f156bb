"""One fuzz case end to end: load, run concretely, ask the engines, compare, save what was found.

:func:`check_case` returns a :class:`CaseReport`; :func:`save_case` writes a case with
findings to a directory: the three input files, the concrete run behind each fact that
an engine contradicts (``run_<seed>.jsonl``, in carve's trace schema: ``carve replay``
steps it through the model), each engine's unreplayable counterexample, and
``FINDINGS.txt`` saying what each engine said and what the run showed.
"""

from __future__ import annotations

import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

from carve.check.system import System
from carve.errors import CarveError
from carve.model.properties import Property, PropertyKind
from carve.runtime.trace import write_jsonl
from tests.check.fuzz.concrete import ConcreteRun, ConcreteSystem
from tests.check.fuzz.evidence import Fact, facts
from tests.check.fuzz.files import PROPERTIES_FILE, TREE_FILE, LoadedSystem, SystemFiles, load
from tests.check.fuzz.oracle import (ENGINES, FAILS, HOLDS, Contradiction, Crash, EngineVerdict, contradictions,
                                     engine_verdicts)
from tests.check.fuzz.traces import model_rejects, run_trace, runtime_rejects


@dataclass(frozen=True)
class RunPlan:
    """How many concrete runs a case gets, and how long they are."""

    runs: int = 30
    ticks: int = 60
    long_runs: int = 4  # of ``long_ticks`` ticks, for deep `tick` arithmetic
    long_ticks: int = 200
    model_replays: int = 6  # runs replayed on carve's model


@dataclass
class CaseReport:
    files: SystemFiles
    properties: list[str] = field(default_factory=list)
    kinds: dict[str, str] = field(default_factory=dict)  # property -> kind
    facts: dict[str, Fact] = field(default_factory=dict)
    verdicts: dict[str, dict[str, EngineVerdict]] = field(default_factory=dict)
    contradictions: list[Contradiction] = field(default_factory=list)
    crashes: list[Crash] = field(default_factory=list)
    model_rejections: list[tuple[int, str]] = field(default_factory=list)  # (run seed, why)
    runtime_rejections: list[tuple[str, str, str]] = field(default_factory=list)  # (engine, property, why)
    invalid: str = ""  # the generated files do not load (a generator bug, or carve rejects them)
    stopped_runs: int = 0
    seconds: float = 0.0
    runs: dict[int, ConcreteRun] = field(default_factory=dict, repr=False)
    loaded: LoadedSystem | None = field(default=None, repr=False)
    concrete: ConcreteSystem | None = field(default=None, repr=False)

    @property
    def findings(self) -> bool:
        return bool(self.contradictions or self.crashes or self.model_rejections or self.runtime_rejections)


def concrete_facts(system: ConcreteSystem, props: Sequence[Property], plan: RunPlan, seed: int
                   ) -> tuple[dict[str, Fact], dict[int, ConcreteRun], int]:
    """The earliest fact per property over the plan's runs; the runs behind them; runs stopped early."""
    best: dict[str, Fact] = {}
    behind: dict[int, ConcreteRun] = {}
    stopped = 0
    lengths = [plan.ticks] * plan.runs + [plan.long_ticks] * plan.long_runs
    for i, ticks in enumerate(lengths):
        run = system.run(seed * 1_000 + i, ticks, sticky=i % 2 == 1)
        stopped += bool(run.stop)
        if i < plan.model_replays:
            behind[run.seed] = run
        for fact in facts(system, run, props):
            if fact.prop not in best or fact.tick < best[fact.prop].tick:
                best[fact.prop] = fact
                behind[run.seed] = run
    return best, behind, stopped


def check_case(files: SystemFiles, engines: Sequence[str] = ENGINES, timeout_s: float = 3.0,
               plan: RunPlan = RunPlan(), seed: int = 0, workdir: Path | None = None) -> CaseReport:
    started = time.monotonic()
    report = CaseReport(files)
    directory = Path(tempfile.mkdtemp(prefix="case_", dir=workdir))
    try:
        loaded = load(files, directory)
        system = ConcreteSystem(loaded)
    except CarveError as error:
        report.invalid = str(error).splitlines()[0]
        report.seconds = time.monotonic() - started
        return report
    report.loaded, report.concrete = loaded, system
    props = list(loaded.properties.properties)
    report.properties = [p.name for p in props]
    report.kinds = {p.name: p.kind.value + ("" if p.within is None else " within") for p in props}
    report.facts, report.runs, report.stopped_runs = concrete_facts(system, props, plan, seed)
    model = System(loaded.tree, loaded.bound, files.mode, files.period_ms)
    for run_seed, run in sorted(report.runs.items()):
        problem = model_rejects(model, run)
        if problem is not None:
            report.model_rejections.append((run_seed, problem))
    report.verdicts, report.crashes = engine_verdicts(loaded, engines, timeout_s)
    report.contradictions = contradictions(loaded, report.facts, report.verdicts, directory)
    by_name = {p.name: p for p in props}
    for engine, answers in report.verdicts.items():
        for name, verdict in answers.items():
            result = verdict.result
            traced = HOLDS if by_name[name].kind is PropertyKind.REACHABLE else FAILS  # a witness, a counterexample
            if verdict.claim != traced or result is None or result.trace is None or not result.trace.steps:
                continue
            problem = runtime_rejects(system, result.trace, by_name[name])
            if problem is not None:
                report.runtime_rejections.append((engine, name, problem))
    report.seconds = time.monotonic() - started
    return report


def describe(report: CaseReport) -> str:
    """The findings of a case in words, with every engine's verdict on the properties concerned."""
    lines = [f"case {report.files.label}: {len(report.properties)} properties, {report.seconds:.1f} s"]
    concerned = sorted({c.prop for c in report.contradictions} | {p for _, p, _ in report.runtime_rejections})
    for c in report.contradictions:
        lines.append(f"CONTRADICTION {c.kind}: {c.prop} ({report.kinds.get(c.prop)}): {c.verdict}; {c.evidence}")
    for name in concerned:
        lines.append(f"  verdicts on {name}:")
        for engine, answers in report.verdicts.items():
            if name in answers:
                lines.append(f"    {answers[name]}")
        if name in report.facts:
            lines.append(f"    concrete: {report.facts[name]}")
    for crash in report.crashes:
        lines.append(f"CRASH {crash.engine} on {', '.join(crash.props)}: {crash.error}")
        lines.extend("    " + line for line in crash.traceback.strip().splitlines()[-12:])
    for seed, why in report.model_rejections:
        lines.append(f"MODEL REJECTS concrete run {seed}: {why}")
    for engine, name, why in report.runtime_rejections:
        lines.append(f"RUNTIME REJECTS {engine}'s trace for {name}: {why}")
    return "\n".join(lines)


def save_case(report: CaseReport, directory: Path) -> Path:
    """Write the case's files, the runs and traces behind its findings, and FINDINGS.txt."""
    directory.mkdir(parents=True, exist_ok=True)
    report.files.write(directory)
    assert report.concrete is not None and report.loaded is not None
    props = list(report.loaded.properties.properties)
    seeds = {c.fact.seed for c in report.contradictions if c.fact is not None} | \
        {seed for seed, _ in report.model_rejections}
    for seed in sorted(seeds):
        run = report.runs.get(seed)
        if run is not None:
            trace = run_trace(report.concrete, run, props, str(directory / TREE_FILE), str(directory / PROPERTIES_FILE))
            write_jsonl(trace, directory / f"run_{seed}.jsonl")
    rejected = {(e, p) for e, p, _ in report.runtime_rejections}
    for c in report.contradictions:
        if c.kind == "unreplayable" or (c.engine, c.prop) in rejected:
            rejected.add((c.engine, c.prop))
    for engine, name in sorted(rejected):
        result = report.verdicts[engine][name].result
        if result is not None and result.trace is not None:
            write_jsonl(result.trace, directory / f"{engine}_{name}.jsonl")
    text = describe(report) + "\n\nreproduce: " + report.files.command(directory) + "\n"
    if seeds:
        text += "the concrete runs: carve replay " + " / ".join(str(directory / f"run_{s}.jsonl") for s in sorted(seeds))
        text += " (steps each through the model)\n"
    (directory / "FINDINGS.txt").write_text(text, encoding="utf-8")
    return directory


def minimize(report: CaseReport, contradiction: Contradiction, timeout_s: float = 3.0,
             plan: RunPlan = RunPlan(), workdir: Path | None = None) -> SystemFiles:
    """A smaller case that still shows ``contradiction`` (same kind, property and engine)."""
    from tests.check.fuzz.shrink import only_property, shrink

    engines = [contradiction.engine]
    if contradiction.kind == "engines_disagree":
        engines = sorted(report.verdicts)

    def still(files: SystemFiles) -> bool:
        again = check_case(files, engines, timeout_s, plan, workdir=workdir)
        if again.loaded is not None:
            import shutil
            shutil.rmtree(again.loaded.directory, ignore_errors=True)
        return any(c.kind == contradiction.kind and c.prop == contradiction.prop and c.engine == contradiction.engine
                   for c in again.contradictions)

    start = only_property(report.files, contradiction.prop)
    if not still(start):
        start = report.files
    return shrink(start, still)
