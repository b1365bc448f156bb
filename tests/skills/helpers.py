"""Helpers for the skill tests: trees written inline, ticked through a Leaves."""

from __future__ import annotations

import socket
from dataclasses import dataclass, field
from typing import Any

from carve.model.ir import Node, Tree
from carve.model.xml_loader import load_tree_string
from carve.runtime.engine import Engine
from carve.runtime.machine import Leaves
from carve.runtime.state import Value
from carve.runtime.tick_trace import format_tick
from carve.skills.transport import Address, Connection


def tree(body: str) -> Tree:
    """A v4 document whose main tree is ``body``."""
    return load_tree_string(f'<root BTCPP_format="4"><BehaviorTree ID="Main">{body}</BehaviorTree></root>',
                            "mission.xml")


def run(tree_: Tree, leaves: Leaves, ticks: int, halt_after: int | None = None) -> list[str]:
    """The trace lines of ``ticks`` root ticks (then a halt of the whole tree after ``halt_after``)."""
    engine = Engine(tree_)
    state = engine.initial_state()
    lines = []
    for tick in range(1, ticks + 1):
        state, result = engine.step(state, leaves)
        lines.append(format_tick(tick, result))
        if tick == halt_after:
            state, events = engine.halt_tree(state, leaves)
            lines.append("HALT " + " ".join(str(e) for e in events))
    return lines


@dataclass
class Context:
    """A LeafContext over a node and port values set by the test."""

    node: Node
    ports: dict[str, Value] = field(default_factory=dict)
    now_ms: int = 0

    def get_input(self, port: str) -> Value | None:
        if port in self.ports:
            return self.ports[port]
        value = self.node.port(port)
        return value.text if value is not None else None

    def set_output(self, port: str, value: Value) -> None:
        self.ports[port] = value


def leaf(xml: str) -> Node:
    """The first leaf of a tree whose main tree is ``xml``."""
    return tree(xml).leaves[0]


def free_port() -> int:
    """A port nobody listens on (bound, then released)."""
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return int(probe.getsockname()[1])


def call(service: Any, address: Address, method: str, *args: Any) -> Any:
    """One call on a fresh connection (to look at a server from outside the leaves)."""
    connection = Connection(service, address, 1.0)
    try:
        return getattr(connection.client, method)(*args)
    finally:
        connection.close()
