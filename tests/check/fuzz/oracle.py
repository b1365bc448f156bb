"""carve's engines held to concrete facts, to each other and to their own counterexamples.

:func:`engine_verdicts` runs ``carve.check.verify.verify`` once per engine (as the CLI
does: every property of the file, each with its time limit); :func:`contradictions`
compares the verdicts with the facts concrete runs established
(:mod:`tests.check.fuzz.evidence`). A contradiction is:

- ``false_proved``: PROVED for a property a concrete run violated (a safety violation,
  a tick that never returns while an obligation is owed, a fair loop that keeps it owed);
- ``false_unreachable``: a ``reachable`` property said unreachable (VIOLATED) that a run reached;
- ``false_bound``: HOLDS_UP_TO ``bound`` for a safety property a run violated at a tick <= bound;
- ``engines_disagree``: one engine PROVED, another VIOLATED;
- ``unreplayable``: a counterexample (or witness) that :func:`carve.check.replay.replay`
  does not confirm, also after a round trip through the JSON lines of ``--trace-out``.

UNKNOWN is never a contradiction. An engine that raises anything but a
:class:`~carve.errors.CarveError` is a :class:`Crash`.
"""

from __future__ import annotations

import tempfile
import time
import traceback
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping, Sequence

from carve.check.portfolio import check
from carve.check.replay import replay
from carve.check.system import System
from carve.check.verdict import CheckResult, Verdict
from carve.check.verify import verify
from carve.errors import CarveError
from carve.model.properties import Property, PropertyKind
from carve.runtime.trace import read_jsonl, write_jsonl
from tests.check.fuzz.evidence import ENDLESS, LOOP, REACHED, VIOLATED, Fact, is_liveness
from tests.check.fuzz.files import LoadedSystem

ENGINES = ("explicit", "bmc", "kind", "pdr", "auto")
#: ``auto`` without its explicit first step: the symbolic portfolio (effect induction,
#: localized induction, BMC, PDR) on every property, also on those the explicit engine decides.
AUTO_SYMBOLIC = "auto-symbolic"
HOLDS, FAILS, BOUNDED, UNKNOWN, ERROR = "holds", "fails", "bounded", "unknown", "error"


@dataclass(frozen=True)
class EngineVerdict:
    """One engine's answer for one property."""

    engine: str
    prop: str
    claim: str  # holds | fails | bounded | unknown | error
    label: str  # as reports show it (PROVED, REACHABLE, ...)
    reason: str
    seconds: float
    bound: int | None = None
    result: CheckResult | None = None

    def __str__(self) -> str:
        return f"{self.engine}: {self.label} ({self.reason}) [{self.seconds:.2f} s]"


@dataclass(frozen=True)
class Crash:
    engine: str
    props: tuple[str, ...]
    error: str  # the exception, one line
    traceback: str


@dataclass(frozen=True)
class Contradiction:
    kind: str
    prop: str
    engine: str
    verdict: str  # what the engine said
    evidence: str  # what contradicts it
    fact: Fact | None = None
    result: CheckResult | None = None


def _label(result: CheckResult) -> str:
    label = getattr(result, "label", None)
    return label if isinstance(label, str) else result.verdict.name


def _claim(result: CheckResult) -> str:
    return {Verdict.PROVED: HOLDS, Verdict.VIOLATED: FAILS, Verdict.HOLDS_UP_TO: BOUNDED}.get(result.verdict, UNKNOWN)


def _verdict(engine: str, result: CheckResult) -> EngineVerdict:
    return EngineVerdict(engine, result.property.name, _claim(result), _label(result), result.reason.splitlines()[0]
                         if result.reason else "", result.seconds, result.bound, result)


def engine_verdicts(loaded: LoadedSystem, engines: Sequence[str], timeout_s: float
                    ) -> tuple[dict[str, dict[str, EngineVerdict]], list[Crash]]:
    """Per engine, per property name: the verdict of ``verify`` (as ``carve verify`` runs it)."""
    props = list(loaded.properties.properties)
    verdicts: dict[str, dict[str, EngineVerdict]] = {}
    crashes: list[Crash] = []
    for engine in engines:
        verdicts[engine] = {}
        for batch in _batches(loaded, engine, props, timeout_s, crashes):
            for prop, answer in batch:
                verdicts[engine][prop.name] = answer
    # a crash of the whole batch that one property's run repeats is that property's crash
    singles = {(c.engine, c.error) for c in crashes if len(c.props) == 1}
    return verdicts, [c for c in crashes if len(c.props) == 1 or (c.engine, c.error) not in singles]


def _batches(loaded: LoadedSystem, engine: str, props: Sequence[Property], timeout_s: float,
             crashes: list[Crash]) -> list[list[tuple[Property, EngineVerdict]]]:
    """All properties at once; after a crash, one at a time, to tell which crashes."""
    started = time.monotonic()
    try:
        if engine == AUTO_SYMBOLIC:
            results = [check(loaded.tree, loaded.bound, prop, "auto", timeout_s, loaded.files.mode,
                             period_ms=loaded.files.period_ms, explicit=False) for prop in props]
        else:
            results = verify(loaded.tree, loaded.bound, props, engine=engine, timeout_s=timeout_s,
                             mode=loaded.files.mode, period_ms=loaded.files.period_ms)
        return [[(prop, _verdict(engine, result)) for prop, result in zip(props, results)]]
    except CarveError as error:
        if len(props) == 1:
            message = str(error).splitlines()[0]
            return [[(props[0], EngineVerdict(engine, props[0].name, ERROR, "ERROR", message,
                                              time.monotonic() - started))]]
    except Exception as error:  # noqa: BLE001 - a crash is what we look for
        crashes.append(Crash(engine, tuple(p.name for p in props),
                             f"{type(error).__name__}: {error}".splitlines()[0], traceback.format_exc()))
        if len(props) == 1:
            return [[(props[0], EngineVerdict(engine, props[0].name, ERROR, "CRASH", f"{type(error).__name__}",
                                              time.monotonic() - started))]]
    batches = []
    for prop in props:
        batches.extend(_batches(loaded, engine, [prop], timeout_s, crashes))
    return batches


# --- contradictions ----------------------------------------------------------------------------

def _against_fact(prop: Property, verdict: EngineVerdict, fact: Fact) -> str | None:
    """The kind of contradiction between a verdict and a concrete fact, if they contradict."""
    if fact.kind == REACHED:
        return "false_unreachable" if verdict.claim == FAILS else None
    if verdict.claim == HOLDS:
        return "false_proved"
    if verdict.claim == BOUNDED and not is_liveness(prop) and fact.kind in (VIOLATED, ENDLESS) and \
            verdict.bound is not None and fact.tick <= verdict.bound:
        return "false_bound"
    return None


def contradictions(loaded: LoadedSystem, facts: Mapping[str, Fact],
                   verdicts: Mapping[str, Mapping[str, EngineVerdict]], workdir: Path | None = None
                   ) -> list[Contradiction]:
    """Every contradiction between the facts, the verdicts and the engines' own traces."""
    found: list[Contradiction] = []
    by_name = {prop.name: prop for prop in loaded.properties.properties}
    for engine, answers in verdicts.items():
        for name, verdict in answers.items():
            fact = facts.get(name)
            if fact is not None:
                kind = _against_fact(by_name[name], verdict, fact)
                if kind is not None:
                    found.append(Contradiction(kind, name, engine, str(verdict), f"a concrete run: {fact}", fact,
                                               verdict.result))
    for name, prop in by_name.items():
        holding = [verdicts[e][name] for e in verdicts if name in verdicts[e] and verdicts[e][name].claim == HOLDS]
        failing = [verdicts[e][name] for e in verdicts if name in verdicts[e] and verdicts[e][name].claim == FAILS]
        if holding and failing:
            found.append(Contradiction("engines_disagree", name, holding[0].engine, str(holding[0]),
                                       "; ".join(str(v) for v in failing), None, holding[0].result))
    found.extend(unreplayable(loaded, verdicts, workdir))
    return found


def unreplayable(loaded: LoadedSystem, verdicts: Mapping[str, Mapping[str, EngineVerdict]],
                 workdir: Path | None = None) -> list[Contradiction]:
    """Counterexamples and witnesses that do not replay (directly, and from their JSON lines)."""
    found: list[Contradiction] = []
    system = System(loaded.tree, loaded.bound, loaded.files.mode, loaded.files.period_ms)
    by_name = {prop.name: prop for prop in loaded.properties.properties}
    with tempfile.TemporaryDirectory(dir=workdir) as scratch:
        for engine, answers in verdicts.items():
            for name, verdict in answers.items():
                result = verdict.result
                wanted = Verdict.PROVED if by_name[name].kind is PropertyKind.REACHABLE else Verdict.VIOLATED
                if result is None or result.verdict is not wanted or result.trace is None or not result.trace.steps:
                    continue
                problem = _replay_problem(system, by_name[name], result, Path(scratch) / f"{engine}_{name}.jsonl")
                if problem is not None:
                    found.append(Contradiction("unreplayable", name, engine, str(verdict), problem, None, result))
    return found


def _replay_problem(system: System, prop: Property, result: CheckResult, path: Path) -> str | None:
    assert result.trace is not None
    try:
        direct = replay(result.trace, system, prop)
        if not direct.confirmed:
            return f"replay: {direct.message}"
        write_jsonl(result.trace, path)
        again = replay(read_jsonl(path), system, prop)
        if not again.confirmed:
            return f"replay of the --trace-out file: {again.message}"
    except CarveError as error:
        return f"replay raised: {str(error).splitlines()[0]}"
    except Exception as error:  # noqa: BLE001
        return f"replay crashed: {type(error).__name__}: {error}"
    return None
