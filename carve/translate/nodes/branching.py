"""IfThenElse, WhileDoElse, Switch2..6 and TryCatch, symbolically."""

from __future__ import annotations

from typing import TYPE_CHECKING, Hashable

import z3  # type: ignore[import-untyped]

from carve.model.ir import Node
from carve.runtime.nodes.branching import _cases_equal
from carve.runtime.status import FAILURE, IDLE, RUNNING, SKIPPED, SUCCESS
from carve.translate.terms import FALSE, Fin, and_, is_false, not_, or_

if TYPE_CHECKING:
    from carve.translate.semantics import Halt, Tick, Unrolling

SWITCHES = {f"Switch{n}" for n in range(2, 7)}


def tick_if_then_else(u: Unrolling, node: Node, g: z3.BoolRef) -> Fin:
    uid = node.uid
    three = len(node.children) >= 3
    u.set_status(uid, g, RUNNING)
    branch = u.mem(uid, "branch")
    choosing = and_(g, branch.is_(0))
    condition = u.execute(node.children[0], choosing)
    returns: list[tuple[z3.BoolRef, Fin]] = [(and_(choosing, condition.is_(RUNNING)), Fin.const(RUNNING))]
    branch = Fin.ite(and_(choosing, condition.is_(SUCCESS)), Fin.const(1), branch)
    failed = and_(choosing, condition.is_(FAILURE))
    if three:
        branch = Fin.ite(failed, Fin.const(2), branch)
    else:
        returns.append((failed, Fin.const(FAILURE)))
    bad = and_(choosing, condition.in_((SKIPPED, IDLE)))
    u.error(bad, f"the condition of {node.name} returned SKIPPED ({node.location})")
    go = and_(g, not_(or_(and_(choosing, condition.in_((RUNNING, SKIPPED, IDLE))),
                            FALSE if three else failed)))
    pending: dict[int, list[z3.BoolRef]] = {}
    for b in (1, 2) if three else (1,):
        at = and_(go, branch.is_(b))
        result = u.execute(node.children[b], at)
        running = and_(at, result.is_(RUNNING))
        u.set_mem(uid, "branch", running, b)
        returns.append((running, Fin.const(RUNNING)))
        finished = and_(at, not_(result.is_(RUNNING)))
        u.defer_reset(node, pending, finished)
        u.set_mem(uid, "branch", finished, 0)
        returns.append((finished, result))
    u.flush(node, pending)
    return u.join(returns)


def tick_while_do_else(u: Unrolling, node: Node, g: z3.BoolRef) -> Fin:
    three = len(node.children) == 3
    u.set_status(node.uid, g, RUNNING)
    condition = u.execute(node.children[0], g)
    returns: list[tuple[z3.BoolRef, Fin]] = [(and_(g, condition.is_(RUNNING)), Fin.const(RUNNING))]
    on_success = and_(g, condition.is_(SUCCESS))
    if three:
        u.halt_child(node, 2, on_success)
    do = u.execute(node.children[1], on_success)
    on_failure = and_(g, condition.is_(FAILURE))
    if three:
        u.halt_child(node, 1, on_failure)
        otherwise = u.execute(node.children[2], on_failure)
    else:
        otherwise = Fin.const(FAILURE)
    u.error(and_(g, condition.in_((SKIPPED, IDLE))),
            f"the condition of {node.name} returned SKIPPED ({node.location})")
    result = u.join([(on_success, do), (on_failure, otherwise)])
    decided = or_(on_success, on_failure)
    running = and_(decided, result.is_(RUNNING))
    returns.append((running, Fin.const(RUNNING)))
    finished = and_(decided, not_(result.is_(RUNNING)))
    u.reset_children(node, finished)
    returns.append((finished, result))
    return u.join(returns)


def tick_switch(u: Unrolling, node: Node, g: z3.BoolRef) -> Fin:
    uid = node.uid
    cases_count = len(node.children) - 1
    variable = u.port_values(node, "variable")
    case_values = [u.port_values(node, f"case_{i}") for i in range(1, len(node.children))]
    match_cases: list[tuple[Hashable, z3.BoolRef]] = []
    for v, cv in variable:
        for case in case_values:
            if len(case) != 1:
                raise u.fail("a Switch case read from the blackboard", node)
        match = cases_count
        if v is not None:
            for index, case in enumerate(case_values):
                text = case[0][0]
                if text is not None and _cases_equal(v, text, u.enums):  # type: ignore[arg-type]
                    match = index
                    break
        match_cases.append((match, cv))
    matched = Fin(match_cases)
    running = u.mem(uid, "running")
    for j in range(cases_count + 1):
        u.halt_child(node, j, and_(g, running.is_(j), not_(matched.is_(j))))
    u.set_status(uid, g, RUNNING)
    results = []
    for j, child in enumerate(node.children):
        at = and_(g, matched.is_(j))
        results.append((at, u.execute(child, at)))
    result = u.join(results)
    u.set_mem(uid, "running", and_(g, result.is_(SKIPPED)), -1)
    u.set_mem(uid, "running", and_(g, result.is_(RUNNING)), matched)
    finished = and_(g, result.in_((SUCCESS, FAILURE)))
    u.reset_children(node, finished)
    u.set_mem(uid, "running", finished, -1)
    return result


def tick_try_catch(u: Unrolling, node: Node, g: z3.BoolRef) -> Fin:
    uid = node.uid
    idle = u.st(uid).is_(IDLE)
    index = u.mem(uid, "idx")
    skipped = Fin.ite(idle, Fin.const(0), u.mem(uid, "skipped"))
    in_catch = Fin.ite(idle, Fin.const(False), u.mem(uid, "in_catch"))
    u.set_status(uid, g, RUNNING)
    tries = len(node.children) - 1
    returns: list[tuple[z3.BoolRef, Fin]] = []
    failures: dict[int, list[z3.BoolRef]] = {}
    pending: dict[int, list[z3.BoolRef]] = {}
    go = and_(g, in_catch.is_(False))
    for i in range(tries):
        at = and_(go, index.is_(i))
        if is_false(at):
            continue
        result = u.execute(node.children[i], at)
        running = and_(at, result.is_(RUNNING))
        u.set_mem(uid, "idx", running, i)
        u.set_mem(uid, "skipped", running, skipped)
        u.set_mem(uid, "in_catch", running, False)
        returns.append((running, Fin.const(RUNNING)))
        failed = and_(at, result.is_(FAILURE))
        u.defer_reset(node, failures, failed)
        index = Fin.ite(failed, Fin.const(0), index)
        in_catch = Fin.ite(failed, Fin.const(True), in_catch)
        u.error(and_(at, result.is_(IDLE)), f"a child of {node.name} returned IDLE ({node.location})")
        skip = and_(at, result.is_(SKIPPED))
        skipped = Fin.ite(skip, skipped.map(lambda s: int(s) + 1), skipped)  # type: ignore[call-overload]
        index = Fin.ite(and_(at, result.in_((SKIPPED, SUCCESS))), Fin.const(i + 1), index)
        go = and_(go, not_(or_(running, failed)))
    u.flush(node, failures)
    u.defer_reset(node, pending, go)
    u.set_mem(uid, "idx", go, 0)
    u.set_mem(uid, "skipped", go, 0)
    u.set_mem(uid, "in_catch", go, False)
    returns.append((go, skipped.map(lambda s: SKIPPED if s == tries else SUCCESS)))
    catching = and_(g, in_catch.is_(True))
    result = u.execute(node.children[-1], catching)
    running = and_(catching, result.is_(RUNNING))
    u.set_mem(uid, "idx", running, 0)
    u.set_mem(uid, "skipped", running, skipped)
    u.set_mem(uid, "in_catch", running, True)
    returns.append((running, Fin.const(RUNNING)))
    finished = and_(catching, not_(result.is_(RUNNING)))
    u.defer_reset(node, pending, finished)
    u.flush(node, pending)
    u.set_mem(uid, "idx", finished, 0)
    u.set_mem(uid, "skipped", finished, skipped)
    u.set_mem(uid, "in_catch", finished, False)
    returns.append((finished, Fin.const(FAILURE)))
    return u.join(returns)


def halt_try_catch(u: Unrolling, node: Node, g: z3.BoolRef) -> None:
    uid = node.uid
    if u.bool_port(node, "catch_on_halt", "false"):
        catch = and_(g, u.mem(uid, "in_catch").is_(False), u.st(uid).in_((RUNNING, SUCCESS, FAILURE)))
        for i in range(len(node.children) - 1):
            u.halt_child(node, i, catch)
        result = u.execute(node.children[-1], catch)
        u.halt_child(node, len(node.children) - 1, and_(catch, result.is_(RUNNING)))
    u.set_mem(uid, "idx", g, 0)
    u.set_mem(uid, "skipped", g, 0)
    u.set_mem(uid, "in_catch", g, False)


def halt_if_then_else(u: Unrolling, node: Node, g: z3.BoolRef) -> None:
    u.set_mem(node.uid, "branch", g, 0)


def halt_switch(u: Unrolling, node: Node, g: z3.BoolRef) -> None:
    u.set_mem(node.uid, "running", g, -1)


TICKS: dict[str, Tick] = {"IfThenElse": tick_if_then_else, "WhileDoElse": tick_while_do_else,
                          "TryCatch": tick_try_catch, **{kind: tick_switch for kind in sorted(SWITCHES)}}
HALTS: dict[str, Halt] = {"IfThenElse": halt_if_then_else, "TryCatch": halt_try_catch,
                          **{kind: halt_switch for kind in sorted(SWITCHES)}}
