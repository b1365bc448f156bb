"""The starter contracts file of a tree: the Nav2 library, permissive contracts, entry types."""

from __future__ import annotations

import json
import textwrap
import re
from dataclasses import dataclass

from carve.init.library import NAV2_LIBRARY, known_ids, nav2_library
from carve.model.contracts_yaml import untyped_entries
from carve.model.ir import Category, Node, Tree
from carve.model.world import World
from carve.runtime.nodes.nav2 import ROBOT_SPEED, ROBOT_X, ROBOT_Y
from carve.runtime.registry import runner_factory

_IDENTIFIER = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
#: Root entries Nav2's decorators read the robot's state from (carve.runtime.nodes.nav2).
_ROBOT_ENTRIES = {"DistanceController": (ROBOT_X, ROBOT_Y), "SpeedController": (ROBOT_SPEED,)}


@dataclass(frozen=True)
class LeafTypes:
    """The external leaf types of a tree: those the library knows, and the others."""

    nav2: tuple[str, ...]
    custom: tuple[Node, ...]  # the first leaf of each other type

    @staticmethod
    def of(tree: Tree) -> LeafTypes:
        first: dict[str, Node] = {}
        for leaf in tree.leaves:
            if runner_factory(leaf.id, tree.semantics) is None and runner_factory(leaf.id) is None:
                first.setdefault(leaf.id, leaf)
        library = known_ids()
        return LeafTypes(tuple(i for i in first if i in library),
                         tuple(n for i, n in first.items() if i not in library))


def yaml_key(text: str) -> str:
    return text if _IDENTIFIER.match(text) else json.dumps(text)


def starter_contracts(tree: Tree, tree_file: str, types: LeafTypes) -> str:
    """The text of the starter contracts file for ``tree`` (read from ``tree_file``)."""
    lines = [f"# Starter contracts for {tree_file} (written by carve init; edit freely).",
             "# The schema is documented in carve/model/contracts_yaml.py.", ""]
    if types.nav2:
        lines += ["# The Nav2 nodes used here get the contracts of carve's Nav2 library: what Nav2's",
                  "# documentation promises, no duration bound, free outcomes:"]
        lines += textwrap.wrap(", ".join(types.nav2), 88, initial_indent="#   ", subsequent_indent="#   ")
        lines += ["# Read it (carve/contracts/nav2.yaml) and tighten it for your robot in a copy.",
                  f"include: [{NAV2_LIBRARY}]", ""]
    world = nav2_library().world if types.nav2 else World(())
    lines += _blackboard(tree, world)
    lines += _custom(tree, types.custom)
    return "\n".join(lines).rstrip("\n") + "\n"


def _blackboard(tree: Tree, world: World) -> list[str]:
    entries = list(untyped_entries(tree, world))
    robot = [key for node in tree.nodes for key in _ROBOT_ENTRIES.get(node.id, ()) if key not in entries]
    if not entries and not robot:
        return []
    lines = ["# Root-blackboard entries whose type carve cannot infer (C++ values such as a goal",
             "# pose or a path, passed between nodes). No contract here reads their value, so each",
             "# is declared with one value: carve does not track it. Give an entry a real type",
             "# (bool, enum, int) when a contract or property should read it. An entry that only",
             "# the navigator changes (a new goal) keeps its value here: GoalUpdatedController",
             "# and GoalUpdater then never see a change; the conditions read goal_updated instead.",
             "blackboard:"]
    for key in entries:
        lines.append(f"  {yaml_key(key)}: {{type: int, min: 0, max: 0, initial: 0}}")
    if robot:
        lines += ["  # The robot's position [m] and speed [m/s], which DistanceController and",
                  "  # SpeedController read (Nav2 reads TF and odometry). Nothing moves the robot in this",
                  "  # model: DistanceController ticks its child only when it starts, SpeedController",
                  "  # ticks it at min_rate. Model the motion (effects of FollowPath) to check more."]
        for key in dict.fromkeys(robot):
            lines.append(f"  {key}: {{type: int, min: 0, max: 0, initial: 0}}")
    return lines + [""]


def _custom(tree: Tree, leaves: tuple[Node, ...]) -> list[str]:
    if not leaves:
        return []
    lines = ["contracts:"]
    for leaf in leaves:
        condition = leaf.category is Category.CONDITION
        lines += [f"  # {leaf.id} (first used at {leaf.location}) is not a node carve's Nav2 library",
                  "  # knows: the most permissive contract, which promises nothing. Tighten it to what",
                  "  # the skill does: its outcomes and their world effects, running: {min_ticks, max_ticks},",
                  "  # the resources it holds, what it requires."]
        ports = _ports(tree, leaf.id)
        if ports:
            lines.append(f"  # Its ports (TreeNodesModel): {ports}.")
        lines.append(f"  {yaml_key(leaf.id)}:")
        if condition:
            lines += ["    kind: condition",
                      "    description: Answers SUCCESS or FAILURE freely (no returns).",
                      "    # returns: EXPR   # SUCCESS exactly when EXPR holds"]
        else:
            lines += ["    kind: action",
                      "    description: Answers SUCCESS or FAILURE after any number of RUNNING ticks.",
                      "    running: {min_ticks: 0}   # no max_ticks: it may run forever",
                      "    outcomes: [SUCCESS, FAILURE]"]
    return lines + [""]


def _ports(tree: Tree, leaf_id: str) -> str:
    model = tree.model(leaf_id)
    if model is None:
        return ""
    return ", ".join(f"{port.name} ({port.direction}{', ' + port.type if port.type else ''})" for port in model.ports)
