"""Nav2's control nodes, symbolically: PipelineSequence, RecoveryNode and RoundRobin
(see :mod:`carve.runtime.nodes.nav2`, whose runners these follow statement by statement).

RecoveryNode and RoundRobin loop over their children within one tick. Their loops are
bounded statically, so they are unrolled over a fixed *schedule* of child slots, each
child appearing as often as a run of the loop can tick it; a path waits at the slots
of the other children until its own comes (its current index tells), so every child is
executed a number of times linear in the bound, not one per iteration and child.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Callable, Hashable

import z3  # type: ignore[import-untyped]

from carve.model.ir import Node
from carve.runtime.status import FAILURE, IDLE, RUNNING, SKIPPED, SUCCESS
from carve.translate.terms import FALSE, TRUE, Fin, and_, is_false, not_, or_

if TYPE_CHECKING:
    from carve.translate.semantics import Halt, Tick, Unrolling


def _plus_one(value: Hashable) -> Hashable:
    count: int = value  # type: ignore[assignment]
    return count + 1


def _where(value: Fin, holds: Callable[[int], bool]) -> z3.BoolRef:
    """The condition that ``value`` (an integer) satisfies ``holds``; TRUE when all its
    values do, so that a loop condition that cannot fail adds no term."""
    wanted = [v for v in value.values() if holds(int(v))]  # type: ignore[call-overload]
    return TRUE if len(wanted) == len(value.cases) else value.in_(wanted)


def _returned_idle(u: Unrolling, node: Node, child: Node, condition: z3.BoolRef) -> None:
    u.error(condition, f"{child.name} returned IDLE to {node.name} ({child.location})")


def _halt_self(u: Unrolling, node: Node, pending: dict[int, list[z3.BoolRef]], g: z3.BoolRef) -> None:
    """The runner's ``self.halt()`` on the return paths ``g`` of its tick (not haltNode:
    no _onHalted, no halt observed), after the tick's other resets were deferred to
    ``pending``: they and the children's resets are then one halt per child."""
    HALTS[node.id](u, node, g)
    u.defer_reset(node, pending, g)
    u.flush(node, pending)
    u.set_status(node.uid, g, IDLE)


def tick_pipeline_sequence(u: Unrolling, node: Node, g: z3.BoolRef) -> Fin:
    uid = node.uid
    count = len(node.children)
    last = u.mem(uid, "idx")  # read once: the runner's `last`
    skipped = Fin.const(0)
    returns: list[tuple[z3.BoolRef, Fin]] = []
    pending: dict[int, list[z3.BoolRef]] = {}
    go = g  # the node has no status of its own while it walks (the runner sets none)
    for i, child in enumerate(node.children):
        result = u.execute(child, go)
        failed = and_(go, result.is_(FAILURE))
        u.defer_reset(node, pending, failed)
        u.set_mem(uid, "idx", failed, 0)
        returns.append((failed, Fin.const(FAILURE)))
        # a child before the last one that returned RUNNING runs on while the walk goes on
        running = and_(go, result.is_(RUNNING), _where(last, lambda v: v <= i))
        u.set_mem(uid, "idx", running, i)
        returns.append((running, Fin.const(RUNNING)))
        idle = and_(go, result.is_(IDLE))
        _returned_idle(u, node, child, idle)
        skipped = Fin.ite(and_(go, result.is_(SKIPPED)), skipped.map(_plus_one), skipped)
        go = and_(go, not_(or_(failed, running, idle)))
    u.defer_reset(node, pending, go)
    u.flush(node, pending)
    u.set_mem(uid, "idx", go, 0)
    returns.append((go, skipped.map(lambda s: SKIPPED if s == count else SUCCESS)))
    return u.join(returns)


def tick_recovery(u: Unrolling, node: Node, g: z3.BoolRef) -> Fin:
    """A run of the loop ticks the task at retry counts that only grow and gives up at
    ``number_of_retries``, so at most retries + 1 times, with the recovery between two of
    them; a run that resumes a RUNNING recovery ticks it first. So the slots recovery,
    (task, recovery) retries times, task hold every run."""
    uid = node.uid
    retries = u.int_port(node, "number_of_retries", "1")
    index, count = u.mem(uid, "idx"), u.mem(uid, "retried")
    u.set_status(uid, g, RUNNING)
    returns: list[tuple[z3.BoolRef, Fin]] = []
    pending: dict[int, list[z3.BoolRef]] = {}
    halted = FALSE  # the paths that end with the node's own halt
    go = g  # the paths still in the loop
    schedule = [1] + [0, 1] * retries + [0] if retries >= 0 else []
    for which in schedule:
        # the loop's condition (index < 2 always holds: the index is 0 or 1)
        past = and_(go, not_(_where(count, lambda v: v <= retries)))
        halted = or_(halted, past)
        returns.append((past, Fin.const(FAILURE)))
        go = and_(go, not_(past))
        at = and_(go, index.is_(which))
        if is_false(at):
            continue
        child = node.children[which]
        result = u.execute(child, at)
        running = and_(at, result.is_(RUNNING))
        u.set_mem(uid, "idx", running, which)
        u.set_mem(uid, "retried", running, count)
        returns.append((running, Fin.const(RUNNING)))
        idle = and_(at, result.is_(IDLE))
        _returned_idle(u, node, child, idle)
        if which == 0:
            skipped, succeeded = and_(at, result.is_(SKIPPED)), and_(at, result.is_(SUCCESS))
            failed = and_(at, result.is_(FAILURE))
            gave_up = and_(failed, not_(_where(count, lambda v: v < retries)))
            halted = or_(halted, skipped, succeeded, gave_up)
            returns += [(skipped, Fin.const(SKIPPED)), (succeeded, Fin.const(SUCCESS)), (gave_up, Fin.const(FAILURE))]
            again = and_(failed, not_(gave_up))
            # halt_child(0) of a task that has just failed: FAILURE is stored, so not RUNNING
            u.set_status(child.uid, again, IDLE)
            index = Fin.ite(again, Fin.const(1), index)
        else:
            skipped, failed = and_(at, result.is_(SKIPPED)), and_(at, result.is_(FAILURE))
            # a skipped recovery may still be RUNNING (a Sequence of skipped children): a real halt
            u.defer_reset(node, pending, skipped, range(1, 2))
            u.set_mem(uid, "idx", skipped, 0)
            u.set_mem(uid, "retried", skipped, count)
            halted = or_(halted, failed)
            returns += [(skipped, Fin.const(FAILURE)), (failed, Fin.const(FAILURE))]
            again = and_(at, result.is_(SUCCESS))
            u.set_status(child.uid, again, IDLE)  # halt_child(1) of a recovery that succeeded
            count = Fin.ite(again, count.map(_plus_one), count)
            index = Fin.ite(again, Fin.const(0), index)
        go = or_(and_(go, not_(at)), again)
    # With retries >= 0 every run returns within the schedule; with fewer the loop never starts.
    halted = or_(halted, go)
    returns.append((go, Fin.const(FAILURE)))
    _halt_self(u, node, pending, halted)
    return u.join(returns)


def tick_round_robin(u: Unrolling, node: Node, g: z3.BoolRef) -> Fin:
    """A run of the loop ticks at most one child per child, in turn from the current one,
    so the slots 0, 1, .., n-1, 0, .., n-2 hold every run."""
    uid = node.uid
    count = len(node.children)
    index, failed = u.mem(uid, "idx"), u.mem(uid, "failed")
    skipped = Fin.const(0)
    u.set_status(uid, g, RUNNING)
    returns: list[tuple[z3.BoolRef, Fin]] = []
    pending: dict[int, list[z3.BoolRef]] = {}
    exits = FALSE  # the paths where the loop's condition ends the loop
    go = g
    for slot in range(2 * count - 1):
        which = slot % count
        at = and_(go, index.is_(which))
        if is_false(at):
            continue
        tried = Fin.combine(lambda f, s: int(f) + int(s), failed, skipped)  # type: ignore[call-overload]
        done = and_(at, not_(_where(tried, lambda v: v < count)))
        exits = or_(exits, done)
        at = and_(at, not_(done))
        child = node.children[which]
        result = u.execute(child, at)
        running = and_(at, result.is_(RUNNING))
        u.set_mem(uid, "idx", running, which)
        u.set_mem(uid, "failed", running, failed)
        returns.append((running, Fin.const(RUNNING)))
        following = (which + 1) % count
        succeeded = and_(at, result.is_(SUCCESS))
        u.defer_reset(node, pending, succeeded)
        u.set_mem(uid, "idx", succeeded, following)
        u.set_mem(uid, "failed", succeeded, 0)
        returns.append((succeeded, Fin.const(SUCCESS)))
        failure, skip = and_(at, result.is_(FAILURE)), and_(at, result.is_(SKIPPED))
        failed = Fin.ite(failure, failed.map(_plus_one), failed)
        skipped = Fin.ite(skip, skipped.map(_plus_one), skipped)
        idle = and_(at, result.is_(IDLE))
        _returned_idle(u, node, child, idle)
        index = Fin.ite(or_(failure, skip), Fin.const(following), index)
        go = and_(go, not_(or_(done, running, succeeded, idle)))
    # what is left went round every child: failed + skipped has reached the count
    exits = or_(exits, go)
    _halt_self(u, node, pending, exits)
    # on each exit path `skipped` is the count of that path's run (later slots left it)
    returns.append((exits, skipped.map(lambda s: SKIPPED if s == count else FAILURE)))
    return u.join(returns)


def halt_pipeline_sequence(u: Unrolling, node: Node, g: z3.BoolRef) -> None:
    u.set_mem(node.uid, "idx", g, 0)


def halt_recovery(u: Unrolling, node: Node, g: z3.BoolRef) -> None:
    u.set_mem(node.uid, "idx", g, 0)
    u.set_mem(node.uid, "retried", g, 0)


def halt_round_robin(u: Unrolling, node: Node, g: z3.BoolRef) -> None:
    u.set_mem(node.uid, "idx", g, 0)
    u.set_mem(node.uid, "failed", g, 0)


TICKS: dict[str, Tick] = {"PipelineSequence": tick_pipeline_sequence, "RecoveryNode": tick_recovery,
                          "RoundRobin": tick_round_robin}
HALTS: dict[str, Halt] = {"PipelineSequence": halt_pipeline_sequence, "RecoveryNode": halt_recovery,
                          "RoundRobin": halt_round_robin}
