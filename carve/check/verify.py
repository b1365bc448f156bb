"""``carve verify``: every property of a tree decided by the chosen engine.

``auto`` first tries effect induction on each invariant over world variables (a proof
that does not look at the tree). It skips the explicit engine when the first tick alone
has more runs than it could enumerate (:mod:`carve.check.tick_width`); otherwise it runs
the explicit engine first, on one graph shared by every property, within a state limit
and a time that is a share of every property's time together (the graph is built once for
all of them), at most half of one property's time, so the first property keeps time for
the symbolic engines when the graph cannot be built, and it gives up early on a tick that
branches too much to enumerate. The properties it cannot decide there go to the symbolic
portfolio (:func:`carve.check.portfolio.check`) with what is left of their time, or, on
a deep chain, first to it for a share and then back to the explicit search. Every other
engine decides each property on its own.
"""

from __future__ import annotations

import concurrent.futures
import dataclasses
import multiprocessing
import time
from typing import Sequence

from carve.check import effects
from carve.check.explicit import ExplicitGraph, check_all, check_explicit
from carve.check.portfolio import AUTO_EXPLICIT_SHARE, AUTO_EXPLICIT_STATES, ENGINES, check, renamed
from carve.check.solver import Deadline
from carve.check.system import System
from carve.check.tick_bound import refusal
from carve.check.tick_width import first_tick_width
from carve.check.verdict import CheckResult, Verdict
from carve.errors import CarveError
from carve.model.contracts import BoundModel
from carve.model.ir import Tree
from carve.model.properties import Property, PropertyKind
from carve.runtime.machine import TickMode


#: ``auto``: the least time [s] worth giving the symbolic engines after the explicit one.
MIN_SYMBOLIC_S = 1.0
#: ``auto``: the explicit engine's time for all properties, at most this share of one property's.
AUTO_EXPLICIT_MAX_SHARE = 0.5
#: ``auto``: the most time [s] effect induction gets before any other engine.
EFFECTS_FIRST_S = 2.0
#: ``auto``: a graph the explicit engine searched this deep in time, with at most
#: ``DEEP_WIDTH`` states per tick checked, is a chain to follow further; the symbolic
#: engines then get ``DEEP_SYMBOLIC_SHARE`` of the time left first.
DEEP_TICKS, DEEP_WIDTH, DEEP_SYMBOLIC_SHARE = 100, 4, 0.25
#: ``auto``: a first tick with at least this many runs is not enumerated at all (about a
#: minute of the explicit engine on a small tree; :mod:`carve.check.tick_width`).
WIDE_TICK_RUNS = 2 ** 20
#: ``auto``: the share of the explicit engine's time that one tick from one state may take
#: to enumerate (past it the tick branches too much for the explicit engine).
AUTO_TICK_SHARE = 0.1


def verify(tree: Tree, bound: BoundModel, props: Sequence[Property], *, engine: str = "auto",
           timeout_s: float = 30.0, mode: TickMode | None = None, period_ms: int = 100,
           jobs: int = 1) -> list[CheckResult]:
    """One result per property, in order; ``timeout_s`` [s] applies to each property;
    ``period_ms`` [ms] is the simulated time between root ticks, what timers count.
    ``jobs``: how many processes decide properties with the symbolic engines at once
    (the explicit engine's shared graph stays in this process)."""
    if jobs < 1:
        raise CarveError("the number of jobs must be at least 1", expected="--jobs N with N >= 1", found=str(jobs))
    if engine not in ENGINES:
        raise CarveError(f"unknown engine '{engine}'", found=engine, choices=ENGINES)
    if period_ms <= 0:
        raise CarveError("the period between root ticks must be positive", expected="a period in [ms] >= 1",
                         found=str(period_ms))
    system = System(tree, bound, mode, period_ms)
    if engine == "explicit":
        return check_all(system, props, timeout_s=timeout_s)
    if engine != "auto":
        return _checks(tree, bound, [(prop, engine, timeout_s, True) for prop in props], mode, period_ms, jobs)
    proofs = [_by_effects(bound, prop, timeout_s) for prop in props]
    rest = [prop for prop, proof in zip(props, proofs) if proof is None]
    decided = iter(_auto(tree, bound, system, rest, timeout_s, mode, period_ms, jobs) if rest else [])
    return [proof if proof is not None else next(decided) for proof in proofs]


def _by_effects(bound: BoundModel, prop: Property, timeout_s: float) -> CheckResult | None:
    """``auto``'s first look: an invariant over world variables that effect induction
    proves (a few small queries, whatever the tree's size) needs no other engine, and
    neither do carve's own properties when the contracts leave nothing to check."""
    started = time.monotonic()
    vacuous = _vacuous(bound, prop)
    proof = vacuous or effects.prove(bound, prop, Deadline(min(timeout_s, EFFECTS_FIRST_S)))
    if proof is None:
        return None
    return CheckResult(prop, Verdict.PROVED, "auto:contracts" if vacuous else "auto:effects", None, None,
                       f"holds on every path ({proof})", time.monotonic() - started, None)


def _vacuous(bound: BoundModel, prop: Property) -> str | None:
    """Why one of carve's own properties holds by the contracts alone, or None."""
    if prop.kind is PropertyKind.RESOURCE_EXCLUSION:
        holders: dict[str, int] = {}
        for _, contract in bound.contracts:
            for resource in set(contract.resources):
                holders[resource] = holders.get(resource, 0) + 1
        if all(count < 2 for count in holders.values()):
            return "no resource is held by two leaves' contracts"
    if prop.kind is PropertyKind.PRECONDITIONS and all(c.requires is None for _, c in bound.contracts):
        return "no contract has a precondition"
    return None


def _auto(tree: Tree, bound: BoundModel, system: System, props: Sequence[Property], timeout_s: float,
          mode: TickMode | None, period_ms: int, jobs: int) -> list[CheckResult]:
    """``auto`` for the properties effect induction did not prove (see the module)."""
    width = first_tick_width(tree, bound)
    if width.runs >= WIDE_TICK_RUNS:  # no enumeration finishes: all the time to the symbolic engines
        skipped = f"explicit engine not tried: {width.describe()}"
        return [renamed(later, later.engine, f"{later.reason} ({skipped})") for later in
                _checks(tree, bound, [(prop, "auto", timeout_s, False) for prop in props], mode, period_ms, jobs)]
    explicit_s = timeout_s * min(AUTO_EXPLICIT_MAX_SHARE, AUTO_EXPLICIT_SHARE * len(props))
    graphs: list[ExplicitGraph | None] = []
    first = check_all(system, props, timeout_s=explicit_s, max_states=AUTO_EXPLICIT_STATES, give_up=True,
                      tick_timeout_s=explicit_s * AUTO_TICK_SHARE, used=graphs)
    results: list[CheckResult | None] = []
    symbolic: list[tuple[int, float]] = []  # (position, time left) of the properties for the symbolic engines
    for prop, result, graph in zip(props, first, graphs):
        left_s = timeout_s - result.seconds
        if result.verdict is Verdict.UNKNOWN and graph is not None and _deep_chain(result) \
                and left_s >= 2 * MIN_SYMBOLIC_S:
            results.append(_on_along_the_chain(tree, bound, prop, result, graph, left_s, mode, period_ms))
        elif result.verdict is Verdict.UNKNOWN and refusal(tree, bound, prop) is not None:
            results.append(renamed(result, "auto"))  # `tick` cannot be saturated: no engine can decide it
        elif result.verdict is Verdict.UNKNOWN and left_s < MIN_SYMBOLIC_S:
            results.append(renamed(result, "auto:explicit", f"{result.reason}; no time was left for the symbolic "
                                                            "engines"))
        elif result.verdict is Verdict.UNKNOWN:
            symbolic.append((len(results), left_s))
            results.append(None)
        else:
            results.append(renamed(result, "auto:explicit"))
    later_results = _checks(tree, bound, [(props[k], "auto", left_s, False) for k, left_s in symbolic], mode,
                            period_ms, jobs)
    for (k, _), later in zip(symbolic, later_results):
        results[k] = renamed(later, later.engine, f"{later.reason} (explicit engine: {first[k].reason})",
                             seconds=later.seconds + first[k].seconds)
    return [result for result in results if result is not None]


#: One property for :func:`carve.check.portfolio.check`: the property, the engine, its
#: time [s], and whether the portfolio may try the explicit engine itself.
Job = tuple[Property, str, float, bool]


def _checks(tree: Tree, bound: BoundModel, work: Sequence[Job], mode: TickMode | None, period_ms: int,
            jobs: int) -> list[CheckResult]:
    """``check`` of each job, in order, on up to ``jobs`` processes."""
    if jobs == 1 or len(work) < 2:
        return [_check_one((tree, bound, job, mode, period_ms)) for job in work]
    # spawned workers: z3 and the solver threads of this process are not forked
    context = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(min(jobs, len(work)), mp_context=context) as pool:
        return list(pool.map(_check_one, [(tree, bound, job, mode, period_ms) for job in work]))


def _check_one(args: tuple[Tree, BoundModel, Job, TickMode | None, int]) -> CheckResult:
    tree, bound, (prop, engine, timeout_s, explicit), mode, period_ms = args
    return check(tree, bound, prop, engine, timeout_s, mode, period_ms=period_ms, explicit=explicit)


def _deep_chain(result: CheckResult) -> bool:
    """The explicit search ran out of time deep in a graph of few states per tick: a long
    chain (a counter climbing), where BMC cannot unroll as far and going on pays."""
    return (result.bound is not None and result.bound >= DEEP_TICKS and result.states is not None
            and result.states <= DEEP_WIDTH * result.bound and result.reason.startswith("timeout"))


def _on_along_the_chain(tree: Tree, bound: BoundModel, prop: Property, first: CheckResult, graph: ExplicitGraph,
                        left_s: float, mode: TickMode | None, period_ms: int) -> CheckResult:
    """A deep chain: a share of the time to the symbolic engines (for a proof), then the
    explicit search goes on along the chain with the rest of it (its graph is kept)."""
    symbolic_s = max(MIN_SYMBOLIC_S, left_s * DEEP_SYMBOLIC_SHARE)
    later = check(tree, bound, prop, "auto", symbolic_s, mode, period_ms=period_ms, explicit=False)
    spent_s = first.seconds + later.seconds
    if later.verdict is not Verdict.UNKNOWN and later.verdict is not Verdict.HOLDS_UP_TO:
        return renamed(later, later.engine, f"{later.reason} (explicit engine: {first.reason})", seconds=spent_s)
    graph.gave_up = None
    resumed = check_explicit(graph.system, prop, timeout_s=max(left_s - later.seconds, 0.0),
                             max_states=graph.max_states, graph=graph)
    spent_s += resumed.seconds
    if resumed.verdict is Verdict.UNKNOWN and (resumed.bound or 0) > (later.bound or 0):
        resumed = dataclasses.replace(resumed, verdict=Verdict.HOLDS_UP_TO)  # every state that deep was explored
    if resumed.verdict is not Verdict.UNKNOWN:
        return renamed(resumed, "auto:explicit", f"{resumed.reason} (the graph is a deep chain: the explicit "
                                                 f"engine went on after {later.engine}: {later.reason})",
                       seconds=spent_s)
    return renamed(later, later.engine, f"{later.reason} (explicit engine: {resumed.reason})", seconds=spent_s)
