"""``carve verify`` over one tree or many: load them all, take this shard's share, reuse
what the cache knows, decide the rest.

Every tree is loaded before any is verified, so bad input anywhere is reported at once
and every shard of a CI matrix sees the same list of (tree, property) pairs. With one
tree, bad input is an error (exit 2) as it always was; with many, a tree that cannot be
loaded is reported and the others are verified all the same.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import multiprocessing
import sys
from dataclasses import dataclass, field, replace
from typing import IO, Sequence

from carve.batch.cache import CacheKey, ResultCache, key
from carve.batch.jobs import Job
from carve.batch.shard import EVERYTHING, Shard
from carve.check.lints import Lint, lint
from carve.check.system import System
from carve.check.verdict import CheckResult
from carve.check.verify import verify
from carve.errors import CarveError
from carve.model.contracts import BoundModel
from carve.model import registry as model_registry
from carve.model.contracts_yaml import load_contracts
from carve.model.inputs import load_for_command
from carve.model.ir import Tree
from carve.model.properties import Property
from carve.model.properties_yaml import contract_paths, load_for_tree
from carve.runtime.machine import TickMode


@dataclass(frozen=True)
class VerifySettings:
    """What ``carve verify`` was asked, beside the trees (times in the names' units)."""

    engine: str = "auto"
    timeout_s: float = 30.0
    mode: str | None = None  # "once", "exactly", "root"; None: the semantics' default
    period_ms: int = 100
    semantics: str | None = None  # "3" or "4"; None: each file's
    enums: tuple[str, ...] = ()  # NAME=VALUE
    properties: tuple[str, ...] = ()  # only these; empty: all
    strict: bool = False  # a leaf without a contract is an error
    jobs: int = 1
    shard: Shard = EVERYTHING
    cache: str | None = None  # the cache directory; None: no cache

    def verdict_inputs(self, mode: TickMode) -> dict[str, object]:
        """The settings a verdict depends on (the time limit and the processes do not)."""
        return {"engine": self.engine, "mode": mode.value, "period_ms": self.period_ms,
                "semantics": self.semantics, "enums": list(self.enums)}


@dataclass(frozen=True)
class LoadedJob:
    job: Job
    tree: Tree
    bound: BoundModel
    mode: TickMode
    properties: tuple[Property, ...]  # the selected ones, in the file's order
    names: tuple[str, ...]  # the names of all its properties, selected or not
    files: tuple[str, ...]  # every file the verdicts depend on


@dataclass
class TreeReport:
    """One tree's outcome: its results (this shard's properties) and lints, or the error."""

    job: Job
    loaded: LoadedJob | None = None
    results: list[CheckResult] = field(default_factory=list)
    lints: list[Lint] = field(default_factory=list)
    error: CarveError | None = None
    cached: int = 0  # results found in the cache


def load_job(job: Job, settings: VerifySettings, err: IO[str]) -> LoadedJob:
    """Load a tree with its contracts and properties (notes and warnings go to ``err``)."""
    tree = load_for_command(job.tree, settings.semantics, settings.enums, job.properties)
    for warning in tree.warnings:
        print(warning, file=err)
    mode = TickMode.for_semantics(tree.semantics, TickMode(settings.mode) if settings.mode else None)
    bound, props = load_for_tree(job.properties, tree)
    print(f"{job.tree}: {tree.semantics_text()}, {mode.label}", file=err)
    assumed = [tree.node(uid).name for uid in bound.assumed]
    if assumed:
        note = f"assumed 'anything may happen' for leaves without a contract: {', '.join(assumed)}"
        if settings.strict:
            raise CarveError(f"--strict: {note}", tree.root.location, expected="a contract for every leaf")
        print(f"note: {note}", file=err)
    selected = tuple(p for p in props.properties if not settings.properties or p.name in settings.properties)
    contracts = load_contracts(*contract_paths(job.properties)).files
    names = tuple(p.name for p in props.properties)
    return LoadedJob(job, tree, bound, mode, selected, names, (*tree.files, job.properties, *contracts))


def verify_all(jobs: Sequence[Job], settings: VerifySettings, err: IO[str] | None = None) -> list[TreeReport]:
    """Every job's report, in order: this shard's properties, from the cache or decided.
    Notes and loader warnings go to ``err`` (default: standard error). With
    ``settings.jobs`` > 1 and several trees to decide, the trees are decided on that many
    processes at once (each on one: a tree's explicit search stays in one process)."""
    err = err if err is not None else sys.stderr
    reports = [_load(job, settings, err, alone=len(jobs) == 1) for job in jobs]
    _check_selection(reports, settings)
    work = [(report, prop) for report in reports if report.loaded is not None for prop in report.loaded.properties]
    mine = settings.shard.select(work)
    cache = ResultCache(settings.cache) if settings.cache else None
    todo: list[tuple[TreeReport, _Plan]] = []
    for report in reports:
        props = [prop for owner, prop in mine if owner is report]
        if report.loaded is not None and props:
            todo.append((report, _plan(report.loaded, props, settings, cache)))
    computing = [plan for _, plan in todo if plan.missing or plan.lint]
    if settings.jobs > 1 and len(computing) > 1:
        one_each = replace(settings, jobs=1)
        sources = model_registry.sources()
        context = multiprocessing.get_context("spawn")  # z3's threads in this process are not forked
        with concurrent.futures.ProcessPoolExecutor(min(settings.jobs, len(computing)), mp_context=context,
                                                    initializer=_with_node_sources, initargs=(sources,)) as pool:
            outcomes = dict(zip(map(id, computing), pool.map(_decide, computing, [one_each] * len(computing))))
    else:
        outcomes = {id(plan): _decide(plan, settings) for plan in computing}
    for report, plan in todo:
        decided, lints = outcomes.get(id(plan), ([], None))
        _finish(report, plan, decided, lints, cache)
    return reports


@dataclass(frozen=True)
class _Plan:
    """What a tree needs this run: its cached results and what is left to decide (sent to
    a worker process as it is)."""

    job: LoadedJob
    props: tuple[Property, ...]  # this shard's, in order
    known: dict[str, CheckResult]  # from the cache, by property name
    missing: tuple[Property, ...]
    lint: bool  # its lints are this shard's and not cached
    lints: tuple[Lint, ...] | None  # the cached lints
    entry: CacheKey | None


def _plan(job: LoadedJob, props: list[Property], settings: VerifySettings, cache: ResultCache | None) -> _Plan:
    entry = key(job.files, settings.verdict_inputs(job.mode)) if cache is not None else None
    known = cache.load(entry, props) if cache is not None and entry is not None else {}
    mine = props[0] is job.properties[0]  # a tree's lints in one shard only: the one with its first property
    kept = cache.load_lints(entry) if mine and cache is not None and entry is not None else None
    return _Plan(job, tuple(props), known, tuple(p for p in props if p.name not in known), mine and kept is None,
                 tuple(kept) if kept is not None else None, entry)


def _decide(plan: _Plan, settings: VerifySettings) -> tuple[list[CheckResult], list[Lint] | None]:
    """The results of the plan's missing properties, and its lints when they are due."""
    job = plan.job
    decided = verify(job.tree, job.bound, plan.missing, engine=settings.engine, timeout_s=settings.timeout_s,
                     mode=job.mode, period_ms=settings.period_ms, jobs=settings.jobs) if plan.missing else []
    lints = lint(job.tree, job.bound, System(job.tree, job.bound, job.mode, settings.period_ms)) if plan.lint \
        else None
    return decided, lints


def _finish(report: TreeReport, plan: _Plan, decided: list[CheckResult], lints: list[Lint] | None,
            cache: ResultCache | None) -> None:
    fresh = iter(decided)
    report.results = [plan.known[p.name] if p.name in plan.known else next(fresh) for p in plan.props]
    report.cached = len(plan.known)
    report.lints = list(plan.lints) if plan.lints is not None else lints or []
    if cache is not None and plan.entry is not None:
        cache.store(plan.entry, report.results)
        if lints is not None:
            cache.store_lints(plan.entry, lints)


#: The node sources a worker process entered (kept open for the worker's life).
_WORKER_SOURCES = contextlib.ExitStack()


def _with_node_sources(sources: tuple[str, ...]) -> None:
    """A worker's initializer: the plugins and palettes of the command that started it."""
    from carve.plugins import node_sources

    plugins = [s for s in sources if s.endswith(".py")]
    palettes = [s for s in sources if not s.endswith(".py")]
    _WORKER_SOURCES.enter_context(node_sources(plugins, palettes))


def _load(job: Job, settings: VerifySettings, err: IO[str], alone: bool) -> TreeReport:
    try:
        return TreeReport(job, load_job(job, settings, err))
    except CarveError as error:
        if alone:
            raise
        return TreeReport(job, error=error)


def _check_selection(reports: Sequence[TreeReport], settings: VerifySettings) -> None:
    loaded = [r.loaded for r in reports if r.loaded is not None]
    if not settings.properties or not loaded:
        return
    named = {name for job in loaded for name in job.names}
    unknown = sorted(set(settings.properties) - named)
    if unknown:
        raise CarveError(f"unknown property '{unknown[0]}'", found=unknown[0], choices=named)
