"""Tick speed of carve's runtime core against py_trees, side by side in one process.

The tree: a Sequence of 100 groups, each a Fallback of a failing condition and a
Sequence of three succeeding actions (601 nodes, every node ticked every tick).
carve is measured through its pure step function (state loaded and saved every tick).
BT.CPP (C++) takes about 0.15 us per node per tick on this kind of machine; the goal is
at most 1.0 us for carve and at least 5x faster than py_trees.

    python benchmarks/tick_speed.py [--ticks N]
"""

from __future__ import annotations

import argparse
import time

import py_trees

from carve.model.xml_loader import load_tree_string
from carve.runtime.engine import Engine
from carve.runtime.machine import LeafContext, TickMode
from carve.runtime.status import Status

GROUPS = 100


def carve_xml() -> str:
    group = ('<Fallback><Condition ID="Check" name="c{i}"/><Sequence>'
             '<Action ID="Act" name="a{i}"/><Action ID="Act" name="b{i}"/><Action ID="Act" name="d{i}"/>'
             "</Sequence></Fallback>")
    body = "".join(group.format(i=i) for i in range(GROUPS))
    return f'<root BTCPP_format="4"><BehaviorTree ID="Main"><Sequence>{body}</Sequence></BehaviorTree></root>'


class ConstantLeaves:
    """Conditions fail, actions succeed, synchronously."""

    def tick(self, context: LeafContext) -> Status:
        return Status.FAILURE if context.node.id == "Check" else Status.SUCCESS

    def halt(self, context: LeafContext) -> None:
        return None


def time_carve(ticks: int) -> tuple[float, int]:
    tree = load_tree_string(carve_xml())
    engine = Engine(tree)
    leaves = ConstantLeaves()
    state = engine.initial_state()
    for _ in range(20):  # warm-up
        state, _ = engine.step(state, leaves, TickMode.ONCE)
    start = time.perf_counter()
    for _ in range(ticks):
        state, result = engine.step(state, leaves, TickMode.ONCE)
    elapsed = time.perf_counter() - start
    assert result.status is Status.SUCCESS and len(result.events) == 4 * GROUPS
    return elapsed, len(tree.nodes)


def py_trees_root() -> py_trees.behaviour.Behaviour:
    root = py_trees.composites.Sequence("root", memory=False)
    for i in range(GROUPS):
        actions = py_trees.composites.Sequence(f"s{i}", memory=False)
        actions.add_children([py_trees.behaviours.Success(f"{n}{i}") for n in "abd"])
        group = py_trees.composites.Selector(f"f{i}", memory=False)
        group.add_children([py_trees.behaviours.Failure(f"c{i}"), actions])
        root.add_child(group)
    return root


def time_py_trees(ticks: int) -> tuple[float, int]:
    root = py_trees_root()
    root.setup_with_descendants()
    for _ in range(20):
        root.tick_once()
    start = time.perf_counter()
    for _ in range(ticks):
        root.tick_once()
    elapsed = time.perf_counter() - start
    assert root.status == py_trees.common.Status.SUCCESS
    return elapsed, sum(1 for _ in root.iterate())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ticks", type=int, default=500)
    args = parser.parse_args()
    carve_s, carve_nodes = time_carve(args.ticks)
    py_s, py_nodes = time_py_trees(args.ticks)
    carve_us = carve_s / (args.ticks * carve_nodes) * 1e6
    py_us = py_s / (args.ticks * py_nodes) * 1e6
    print(f"tree: {carve_nodes} nodes (py_trees: {py_nodes}), {args.ticks} ticks, every node ticked every tick")
    print(f"carve    {carve_us:6.3f} us per node per tick  ({carve_s / args.ticks * 1e3:.3f} ms per tick)")
    print(f"py_trees {py_us:6.3f} us per node per tick  ({py_s / args.ticks * 1e3:.3f} ms per tick)")
    print(f"ratio    carve is {py_us / carve_us:.1f}x faster than py_trees (goal: >= 5x, <= 1.0 us)")


if __name__ == "__main__":
    main()
