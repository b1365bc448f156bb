"""The starter properties file of a tree: outcomes, recoveries reachable, termination.

What carve adds on its own is not repeated: ``resource_exclusion`` (no resource held by
two RUNNING leaves: two motions of the base, two clearings of one costmap) and
``contract_preconditions`` (no leaf starts while its contract's ``requires`` is false).
"""

from __future__ import annotations

import json
import re

from carve.model.contracts import ContractSet
from carve.model.ir import Node, Tree
from carve.model.observables import resolve_node
from carve.runtime.registry import runner_factory

#: Nodes whose last child is the recovery: reaching it shows the recovery is not dead code.
RECOVERY_PARENTS = ("Fallback", "ReactiveFallback", "FallbackStar", "RecoveryNode")
_NOT_NAME = re.compile(r"[^A-Za-z0-9_]+")


class Aliases:
    """Formula names for the nodes the properties observe (instance names such as
    ``ClearGlobalCostmap-Context`` are not names, and are often shared)."""

    def __init__(self, tree: Tree) -> None:
        self.tree = tree
        self.taken = {node.name for node in tree.nodes}
        self.entries: dict[str, str] = {}
        self.by_uid: dict[int, str] = {}

    def of(self, node: Node) -> str:
        known = self.by_uid.get(node.uid)
        if known is not None:
            return known
        base = f"n{node.uid}_" + (_NOT_NAME.sub("_", node.name).strip("_") or node.id)
        alias = base
        while alias in self.taken or alias in self.entries:
            alias += "_"
        self.entries[alias] = node.path if resolve_node(self.tree, node.path) == node.uid else str(node.uid)
        self.by_uid[node.uid] = alias
        return alias


def _describe(node: Node) -> str:
    named = f' "{node.name}"' if node.name != node.id else ""
    return f"{node.id}{named} (line {node.location.line})" if node.location else f"{node.id}{named}"


def starter_properties(tree: Tree, tree_file: str, properties_file: str, contracts_file: str, library: ContractSet,
                       custom: frozenset[str]) -> str:
    """The text of the starter properties file for ``tree`` (read from ``tree_file``),
    naming ``contracts_file``.

    ``custom``: the leaf IDs that got a permissive contract (they may run forever, as
    the library's actions without ``max_ticks`` may).
    """
    aliases = Aliases(tree)
    body: list[str] = []
    body += ["  - name: can_succeed",
             "    description: \"Some run of the tree ends in SUCCESS (the mission can be done at all).\"",
             "    reachable: root == SUCCESS",
             "  - name: can_fail",
             "    description: \"Some run ends in FAILURE (the retries are bounded, the tree can give up).\"",
             "    reachable: root == FAILURE"]
    for node in tree.nodes:
        if node.id in RECOVERY_PARENTS and len(node.children) >= 2:
            last = node.children[-1]
            alias = aliases.of(last)
            text = f"The last child of {_describe(node)}, {_describe(last)}, runs in some run (no dead recovery)."
            body += [f"  - name: recovery_{node.uid}_reachable",
                     f"    description: {json.dumps(text)}",
                     f"    reachable: ticked({alias})"]
    runners = _runnable_actions(tree, library, custom)
    body += ["  # Every run ends, SUCCESS or FAILURE, under the assumption that no action stays",
             "  # RUNNING forever (each ends, or is halted or restarted, again and again). Nav2's",
             "  # documentation bounds no action's duration, so this is an assumption, not a promise:",
             "  # give your contracts max_ticks (time_allowance / period) and delete the fairness lines",
             "  # to prove it outright. Delete the property if the tree is meant to run forever.",
             "  - name: ends",
             "    description: \"Every run ends in SUCCESS or FAILURE, if no action runs forever.\"",
             "    termination: true"]
    if runners:
        body.append("    fairness:")
        for leaf in runners:
            alias = aliases.of(leaf)
            body.append(f'      - infinitely_often: "!running({alias}) || started({alias})"')
    lines = [f"# Starter properties for {tree_file} (written by carve init; edit freely).",
             f"# Check them: carve verify {tree_file} {properties_file}",
             "# The schema is documented in carve/model/properties_yaml.py. carve adds two",
             "# properties itself: resource_exclusion (no resource, such as the base or a costmap,",
             "# held by two RUNNING leaves at once) and contract_preconditions.",
             f"contracts: [{contracts_file}]"]
    if aliases.entries:
        lines.append("nodes:  # names for the nodes the formulas observe")
        lines += [f"  {alias}: {json.dumps(target)}" for alias, target in
                  sorted(aliases.entries.items(), key=lambda item: int(item[0][1:].split("_")[0]))]
    lines.append("properties:")
    return "\n".join(lines + body) + "\n"


def _runnable_actions(tree: Tree, library: ContractSet, custom: frozenset[str]) -> list[Node]:
    """The external action leaves that may stay RUNNING forever under their contract."""
    found = []
    for leaf in tree.leaves:
        if runner_factory(leaf.id, tree.semantics) is not None or runner_factory(leaf.id) is not None:
            continue
        template = library.template(leaf.id)
        if template is not None:
            if template.can_run and template.max_ticks is None:
                found.append(leaf)
        elif leaf.id in custom and leaf.category.value == "Action":
            found.append(leaf)
    return found
