"""Parallel and ParallelAll, symbolically."""

from __future__ import annotations

from typing import TYPE_CHECKING

import z3  # type: ignore[import-untyped]

from carve.model.ir import Node
from carve.runtime.nodes.parallel import threshold
from carve.runtime.status import FAILURE, RUNNING, SKIPPED, SUCCESS
from carve.translate.terms import Fin, and_, not_, or_

if TYPE_CHECKING:
    from carve.translate.semantics import Halt, Tick, Unrolling


def _thresholds(u: Unrolling, node: Node, default_success: str, default_failure: str | None,
                g: z3.BoolRef) -> tuple[int, int, int]:
    count = len(node.children)
    success_value = u.int_port(node, "success_count", default_success) if default_failure is not None else 0
    required = threshold(success_value, count)
    port = "failure_count" if default_failure is not None else "max_failures"
    max_failures = threshold(u.int_port(node, port, default_failure or default_success), count)
    if count < required or count < max_failures:
        u.error(g, f"{node.name}: a threshold is larger than its {count} children ({node.location})")
    return success_value, required, max_failures


def _clear(u: Unrolling, node: Node, g: z3.BoolRef, counts_successes: bool) -> None:
    uid = node.uid
    for i in range(len(node.children)):
        u.set_mem(uid, f"done{i}", g, False)
    if counts_successes:
        u.set_mem(uid, "succ", g, 0)
    u.set_mem(uid, "fail", g, 0)


def tick_parallel(u: Unrolling, node: Node, g: z3.BoolRef) -> Fin:
    uid = node.uid
    count = len(node.children)
    success_value, required, max_failures = _thresholds(u, node, "-1", "1", g)
    u.set_status(uid, g, RUNNING)
    done = [u.mem(uid, f"done{i}") for i in range(count)]
    successes, failures = u.mem(uid, "succ"), u.mem(uid, "fail")
    skipped = Fin.const(0)
    returns: list[tuple[z3.BoolRef, Fin]] = []
    pending: dict[int, list[z3.BoolRef]] = {}
    go = g
    for i, child in enumerate(node.children):
        ticked = and_(go, done[i].is_(False))
        result = u.execute(child, ticked)
        skip = and_(ticked, result.is_(SKIPPED))
        skipped = Fin.ite(skip, skipped.map(lambda s: int(s) + 1), skipped)  # type: ignore[call-overload]
        success = and_(ticked, result.is_(SUCCESS))
        failure = and_(ticked, result.is_(FAILURE))
        done[i] = Fin.ite(or_(success, failure), Fin.const(True), done[i])
        successes = Fin.ite(success, successes.map(lambda s: int(s) + 1), successes)  # type: ignore[call-overload]
        failures = Fin.ite(failure, failures.map(lambda s: int(s) + 1), failures)  # type: ignore[call-overload]
        enough = successes.in_([v for v in range(count + 1) if v >= required])
        if success_value < 0:
            total = Fin.combine(lambda a, b: int(a) + int(b), successes, skipped)  # type: ignore[call-overload]
            enough = or_(enough, total.in_([v for v in range(2 * count + 1) if v >= required]))
        succeeded = and_(go, enough)
        _clear(u, node, succeeded, True)
        u.defer_reset(node, pending, succeeded)
        returns.append((succeeded, Fin.const(SUCCESS)))
        hopeless = failures.in_([v for v in range(count + 1) if count - v < required or v == max_failures])
        failed = and_(go, not_(enough), hopeless)
        _clear(u, node, failed, True)
        u.defer_reset(node, pending, failed)
        returns.append((failed, Fin.const(FAILURE)))
        go = and_(go, not_(succeeded), not_(failed))
    u.flush(node, pending)
    for i in range(count):
        u.set_mem(uid, f"done{i}", go, done[i])
    u.set_mem(uid, "succ", go, successes)
    u.set_mem(uid, "fail", go, failures)
    returns.append((go, skipped.map(lambda s: SKIPPED if s == count else RUNNING)))
    return u.join(returns)


def tick_parallel_all(u: Unrolling, node: Node, g: z3.BoolRef) -> Fin:
    uid = node.uid
    count = len(node.children)
    max_failures = threshold(u.int_port(node, "max_failures", "1"), count)
    if count < max_failures:
        u.error(g, f"{node.name}: max_failures is larger than its {count} children ({node.location})")
    u.set_status(uid, g, RUNNING)
    done = [u.mem(uid, f"done{i}") for i in range(count)]
    failures = u.mem(uid, "fail")
    skipped = Fin.const(0)
    for i, child in enumerate(node.children):
        ticked = and_(g, done[i].is_(False))
        result = u.execute(child, ticked)
        success = and_(ticked, result.is_(SUCCESS))
        failure = and_(ticked, result.is_(FAILURE))
        done[i] = Fin.ite(or_(success, failure), Fin.const(True), done[i])
        failures = Fin.ite(failure, failures.map(lambda s: int(s) + 1), failures)  # type: ignore[call-overload]
        skip = and_(ticked, result.is_(SKIPPED))
        skipped = Fin.ite(skip, skipped.map(lambda s: int(s) + 1), skipped)  # type: ignore[call-overload]
    completed = Fin.const(0)
    for flag in done:
        completed = Fin.combine(lambda a, b: int(a) + (1 if b else 0), completed, flag)  # type: ignore[call-overload]
    all_skipped = and_(g, skipped.is_(count))
    total = Fin.combine(lambda a, b: int(a) + int(b), skipped, completed)  # type: ignore[call-overload]
    finished = and_(g, not_(all_skipped), total.in_([v for v in range(2 * count + 1) if v >= count]))
    u.reset_children(node, finished)
    _clear(u, node, finished, False)
    keep = and_(g, not_(finished))
    for i in range(count):
        u.set_mem(uid, f"done{i}", keep, done[i])
    u.set_mem(uid, "fail", keep, failures)
    verdict = failures.map(lambda f: FAILURE if int(f) >= max_failures else SUCCESS)  # type: ignore[call-overload]
    return u.join([(all_skipped, Fin.const(SKIPPED)), (finished, verdict),
                   (and_(g, not_(all_skipped), not_(finished)), Fin.const(RUNNING))])


def halt_parallel(u: Unrolling, node: Node, g: z3.BoolRef) -> None:
    _clear(u, node, g, True)


def halt_parallel_all(u: Unrolling, node: Node, g: z3.BoolRef) -> None:
    _clear(u, node, g, False)


TICKS: dict[str, Tick] = {"Parallel": tick_parallel, "ParallelAll": tick_parallel_all}
HALTS: dict[str, Halt] = {"Parallel": halt_parallel, "ParallelAll": halt_parallel_all}
