"""How wide a tick is, known before it is explored: a lower bound of its runs.

The explicit engine enumerates the runs of a tick one by one
(:meth:`carve.check.system.System.successors`). A leaf that is ticked on *every* run of
the first tick, and that can answer in several ways whatever the state (two outcomes
without a ``when`` guard, or an outcome and RUNNING), makes every run branch there, so
the first tick has at least the product of those leaves' option counts as runs; the
environment updates that may fire or not in every tick multiply it too. BehaVerify's
checklist is the extreme: every check is ticked every tick (its Fallback's backup always
succeeds), so 50 checks give 2^50 runs, which no enumeration finishes.

The bound looks at the first tick from the initial state only, through the node types
whose first tick it knows (Sequence, Fallback and their reactive forms, Inverter,
ForceSuccess/ForceFailure, AlwaysSuccess/AlwaysFailure, SubTree); below any other node,
or a node with scripts, no leaf counts as always ticked. It is a lower bound: the
explicit engine cannot do better than it, whatever else the tree does.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from carve.model.contracts import BoundModel, Contract, LeafKind
from carve.model.ir import Category, Node, Tree

#: Letters of what a node may return: SUCCESS, FAILURE, RUNNING, SKIPPED.
ANY = frozenset("SFRK")
_SEQUENCES = {"Sequence": ("S", "F"), "ReactiveSequence": ("S", "F"),
              "Fallback": ("F", "S"), "ReactiveFallback": ("F", "S")}
_SWAP = {"S": "F", "F": "S", "R": "R", "K": "K"}


@dataclass(frozen=True)
class TickWidth:
    """At least ``runs`` runs in the first tick; ``leaves``: the free leaves ticked in every one."""

    runs: int
    leaves: tuple[Node, ...]
    updates: int  # environment updates that may fire or not in every tick

    def describe(self) -> str:
        names = ", ".join(leaf.name for leaf in self.leaves[:3]) + (", ..." if len(self.leaves) > 3 else "")
        power = math.log2(self.runs) if self.runs > 1 else 0.0
        parts = [f"{len(self.leaves)} leaves ticked in every run, each free to answer in several ways "
                 f"({names})"] if self.leaves else []
        if self.updates:
            parts.append(f"{self.updates} environment updates that may fire or not")
        return f"the first tick alone has at least 2^{power:.0f} runs: " + " and ".join(parts)


def _leaf(contract: Contract | None, node: Node) -> tuple[int, frozenset[str]]:
    """A leaf's first tick: how many answers it has in every state, and what it may return."""
    if contract is None:
        if node.category is Category.CONDITION:
            return 2, frozenset("SF")
        return 3, frozenset("SFR")
    if contract.kind is LeafKind.CONDITION and contract.returns is not None:
        return 1, frozenset("SF")
    if contract.kind is LeafKind.CONDITION and not contract.outcomes:
        return 2, frozenset("SF")
    runs = contract.can_run and (contract.max_ticks is None or contract.max_ticks > 0)
    answers = contract.outcomes if contract.min_ticks == 0 else ()
    always = sum(1 for outcome in answers if outcome.when is None) + (1 if runs else 0)
    letters = {"S" if outcome.status == "SUCCESS" else "F" for outcome in answers} | ({"R"} if runs else set())
    if always == 0:
        letters.add("F")  # no outcome possible in some state: the leaf fails
    return max(always, 1), frozenset(letters)


def first_tick_width(tree: Tree, bound: BoundModel) -> TickWidth:
    """The lower bound of the first tick's runs (see the module)."""
    free: list[tuple[Node, int]] = []
    contracts = dict(bound.contracts)

    def visit(node: Node, ticked: bool) -> frozenset[str]:
        if node.external:
            options, letters = _leaf(contracts.get(node.uid), node)
            if ticked and options > 1:
                free.append((node, options))
            return letters
        known = not node.scripts
        kind = node.id
        if known and kind in _SEQUENCES:
            advance, stop = _SEQUENCES[kind]
            result: set[str] = set()
            reach, all_advance = ticked, True
            for child in node.children:
                letters = visit(child, reach)
                result |= letters - {advance}
                all_advance = all_advance and advance in letters
                reach = reach and letters == {advance}
            if all_advance:
                result.add(advance)
            return frozenset(result) if "K" not in result else ANY
        if known and kind in ("Inverter", "ForceSuccess", "ForceFailure") and len(node.children) == 1:
            letters = visit(node.children[0], ticked)
            if kind == "Inverter":
                return frozenset(_SWAP[letter] for letter in letters)
            done = "S" if kind == "ForceSuccess" else "F"
            return frozenset({done} | (letters & {"R", "K"}))
        if known and kind in ("AlwaysSuccess", "AlwaysFailure") and not node.children:
            return frozenset("S" if kind == "AlwaysSuccess" else "F")
        if known and node.category is Category.SUBTREE and len(node.children) == 1:
            return visit(node.children[0], ticked)
        for child in node.children:
            visit(child, False)
        return ANY

    visit(tree.root, True)
    updates = sum(1 for update in bound.world.updates if update.when is None and not update.always)
    runs = 2 ** updates
    for _, options in free:
        runs *= options
    return TickWidth(runs, tuple(node for node, _ in free), updates)
