"""Candidate invariants read off the tree's structure (to be filtered by Houdini).

Unreachable states (a RUNNING leaf under an IDLE parent, two RUNNING children of a
Sequence) make induction fail and cost PDR many lemmas. The tree tells which relations
BT.CPP's semantics keep between ticks; each is only a *candidate*: the engines keep the
largest subset that holds initially and is preserved by every transition (Houdini), so a
wrong guess costs time, never soundness.
"""

from __future__ import annotations

from typing import Mapping

import z3  # type: ignore[import-untyped]

from carve.model.ir import Node, Tree
from carve.runtime.status import FAILURE, IDLE, RUNNING, SUCCESS
from carve.translate import budget
from carve.translate.nodes.sequences import REACTIVE, SEQUENCES
from carve.translate.terms import and_, is_true, not_, or_

SINGLE_RUNNING = set(SEQUENCES) | set(REACTIVE) | {"IfThenElse", "WhileDoElse", "TryCatch", "RecoveryNode",
                                                    "RoundRobin"} | {f"Switch{n}" for n in range(2, 7)}


def candidates(tree: Tree, consts: Mapping[str, z3.ExprRef],
               statuses: Mapping[int, tuple[int, ...]]) -> list[z3.BoolRef]:
    """Relations between the state variables that the semantics usually keep
    (``statuses``: the values each node's stored status can take)."""
    out: list[z3.BoolRef] = []

    def st(node: Node) -> z3.ArithRef:
        return consts[f"st[{node.uid}]"]

    def mem(node: Node, field: str) -> z3.ExprRef | None:
        return consts.get(f"mem[{node.uid}].{field}")

    def is_status(node: Node, value: int) -> z3.BoolRef:
        values = statuses[node.uid]
        if value not in values:
            return z3.BoolVal(False)
        if len(values) == 1:
            return z3.BoolVal(True)
        return st(node) == value

    def running(node: Node) -> z3.BoolRef:
        return is_status(node, RUNNING)

    def idle(node: Node) -> z3.BoolRef:
        return is_status(node, IDLE)

    def implies(a: z3.BoolRef, b: z3.BoolRef) -> None:
        out.append(or_(not_(a), b))

    for node in tree.nodes:
        budget.check()
        kids = node.children
        for child in kids:
            implies(running(child), running(node))
            implies(idle(node), idle(child))
        if node.id in SINGLE_RUNNING:
            for i in range(len(kids)):
                for j in range(i + 1, len(kids)):
                    out.append(not_(and_(running(kids[i]), running(kids[j]))))
        idx = mem(node, "idx")
        if idx is not None and node.id in SEQUENCES:
            for i, child in enumerate(kids):
                implies(running(child), idx == i)
                implies(idx < i, idle(child))
            implies(idle(node), idx == 0)
        if idx is not None and node.id in ("PipelineSequence", "RecoveryNode", "RoundRobin"):
            # Nav2's: the index of the last (PipelineSequence) or only running child
            for i, child in enumerate(kids):
                implies(running(child), idx >= i if node.id == "PipelineSequence" else idx == i)
            if node.id == "RecoveryNode":
                implies(idx == 1, running(kids[1]))
        skipped = mem(node, "skipped")
        if skipped is not None:
            implies(idle(node), skipped == 0)
            if idx is not None:
                out.append(skipped <= idx)
        if node.id in ("Parallel", "ParallelAll"):
            successes = []
            failures = []
            for i, child in enumerate(kids):
                done = consts[f"mem[{node.uid}].done{i}"]
                assert isinstance(done, z3.BoolRef)
                implies(done, or_(is_status(child, SUCCESS), is_status(child, FAILURE)))
                implies(not_(done), or_(idle(child), running(child)))
                implies(idle(node), not_(done))
                successes.append(z3.If(and_(done, is_status(child, SUCCESS)), 1, 0))
                failures.append(z3.If(and_(done, is_status(child, FAILURE)), 1, 0))
            fail = consts[f"mem[{node.uid}].fail"]
            out.append(fail == z3.Sum(failures))
            succ = consts.get(f"mem[{node.uid}].succ")
            if succ is not None:
                out.append(succ == z3.Sum(successes))
        branch = mem(node, "branch")
        if branch is not None:
            implies(running(kids[0]), branch == 0)
            for b in range(1, len(kids)):
                implies(running(kids[b]), branch == b)
                implies(branch == b, running(kids[b]))
            implies(idle(node), branch == 0)
        switch = mem(node, "running")
        if switch is not None:
            for j, child in enumerate(kids):
                implies(running(child), switch == j)
                implies(switch == j, running(child))
        in_catch = mem(node, "in_catch")
        if in_catch is not None:
            assert isinstance(in_catch, z3.BoolRef)
            implies(running(kids[-1]), in_catch)
            for child in kids[:-1]:
                implies(running(child), not_(in_catch))
            implies(idle(node), not_(in_catch))
        failed = mem(node, "failed")
        if failed is not None:  # RoundRobin keeps its failures only while a child runs
            implies(failed > 0, running(node))
        if node.id in ("RateController", "SingleTrigger", "GoalUpdatedController"):
            # Nav2's decorators: memory cleared while IDLE; SingleTrigger has not fired while its child runs
            for field in ("waited", "fired", "goal", "goals"):
                value = mem(node, field)
                if value is not None:
                    implies(idle(node), not_(value) if isinstance(value, z3.BoolRef) else value == 0)
            fired = mem(node, "fired")
            if isinstance(fired, z3.BoolRef):
                implies(running(kids[0]), not_(fired))
        count = mem(node, "count")
        if count is not None:
            implies(idle(node), count == 0)
        stored = mem(node, "stored")
        if stored is not None:
            implies(not_(stored == IDLE), idle(kids[0]))
        started = mem(node, "started")
        armed = mem(node, "armed")
        rem = mem(node, "rem")
        if started is not None and node.id == "Precondition":
            assert isinstance(started, z3.BoolRef)
            implies(running(kids[0]), started)
            implies(idle(node), not_(started))
        if armed is not None:
            assert isinstance(armed, z3.BoolRef) and rem is not None
            implies(rem > 0, armed)
            if started is not None:
                assert isinstance(started, z3.BoolRef)
                implies(armed, started)
                implies(idle(node), not_(started))
            else:
                implies(armed, running(node))
    for name, const in consts.items():
        if name.startswith("runs["):
            uid = int(name[5:-1])
            implies(const > 0, running(tree.node(uid)))
        # a start is a tick; a success is one only without pre-conditions (_successIf decides one)
        if name.startswith("obs.started[") or (name.startswith("obs.succ[") and
                                               not tree.node(int(name[9:-1])).scripts):
            uid = int(name[name.index("[") + 1:-1])
            ticked = consts.get(f"obs.ticked[{uid}]")
            if ticked is not None:
                implies(const, ticked)
    if "wake" in consts:
        out.append(not_(consts["wake"]))
    for node in tree.nodes:  # nodes that are IDLE between ticks (a completed tree resets them)
        if len(statuses[node.uid]) > 1:
            out.append(idle(node))
    kept: list[z3.BoolRef] = []
    for c in out:
        if is_true(c):  # folded already (a constant status): no simplification needed
            continue
        c = z3.simplify(c)
        if not z3.is_true(c):
            kept.append(c)
    return kept


__all__ = ["candidates"]
