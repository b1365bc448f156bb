"""RestoreConfig: a decorator that puts a blackboard entry back when its child is done.

CMU's CaBot wraps parts of its navigation trees in ``RestoreConfig``: the child changes
a configuration (there, ROS parameters of ``node_name``), and when the child is over the
old configuration is restored, whether the child succeeded, failed or was halted. This
plugin gives carve that node over one blackboard entry:

- When the node is ticked while IDLE it saves the value of ``entry`` (or that it is
  unset), then ticks the child. While the child runs, the node runs.
- When the child succeeds or fails, the saved value is written back (the entry is unset
  again if it was unset) and the node returns the child's status.
- When the node is halted, its child is halted first (its halt may change the entry),
  then the saved value is written back.
- A skipped child skips the node; nothing was saved that needs restoring.

Use it with ``carve ... --plugin examples/plugins/restore_config.py``; carve's
``docs/plugins.md`` explains the API.
"""

from __future__ import annotations

from typing import Hashable

from carve.plugins import (
    FAILURE, IDLE, RUNNING, SKIPPED, SUCCESS, DecoratorRunner, Machine, Node, NodeType, Runner, RunnerError,
    inout_port, input_port,
)


class RestoreConfigRunner(DecoratorRunner):
    """Memory: None while IDLE; while active, ``(was set, saved value)`` of the entry."""

    has_memory = True
    __slots__ = ("_entry",)

    def __init__(self, node: Node, machine: Machine, children: list[Runner]) -> None:
        super().__init__(node, machine, children)
        key = machine.storage_key(node, "entry")
        if key is None:  # checked once, when the tree is compiled, not at every tick
            port = node.port("entry")
            raise RunnerError(f"the entry of {node.name} is not a blackboard entry", node.location,
                              expected='entry="{key}"', found=port.text if port is not None else None)
        self._entry = key

    def initial_memory(self) -> Hashable:
        return None

    def tick(self) -> int:
        m = self.m
        board = m.blackboard
        if m.status[self.uid] == IDLE:
            m.memory[self.uid] = (self._entry in board, board.get(self._entry))
        m.status[self.uid] = RUNNING
        result = self.child.execute()
        if result == SUCCESS or result == FAILURE:
            self._restore()
        elif result == SKIPPED:
            m.memory[self.uid] = None  # the node stays IDLE: its memory is an IDLE node's
        elif result != RUNNING:
            raise self.child_returned_idle(self.child)
        return result

    def halt(self) -> None:
        super().halt()  # halts the running child, then the node is IDLE
        self._restore()

    def _restore(self) -> None:
        saved = self.m.memory[self.uid]
        if saved is None:
            return
        was_set, value = saved
        if was_set:
            self.m.blackboard[self._entry] = value
        else:
            self.m.blackboard.pop(self._entry, None)
        self.m.memory[self.uid] = None


CARVE_NODES = [
    NodeType(
        id="RestoreConfig",
        category="decorator",
        runner=RestoreConfigRunner,
        ports=[
            inout_port("entry", description="the blackboard entry to restore, e.g. {max_speed}", required=True),
            input_port("node_name", "", "the configured node (CaBot's port; carve does not read it)"),
        ],
        description="ticks its child, then restores the entry to its value before the child started",
    ),
]
