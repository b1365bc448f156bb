"""Parallel and ParallelAll: children ticked in order, completed ones not re-ticked."""

from __future__ import annotations

from typing import Hashable

from carve.model.ir import Node
from carve.runtime.machine import Machine, TickError
from carve.runtime.nodes.base import Runner, as_int
from carve.runtime.status import FAILURE, IDLE, RUNNING, SKIPPED, SUCCESS


def threshold(value: int, count: int) -> int:
    """BT.CPP's reading of a threshold: a negative t means max(N + t + 1, 0)."""
    return max(count + value + 1, 0) if value < 0 else value


class ParallelRunner(Runner):
    """Memory: ``(completed child indices, successes, failures)``."""

    has_memory = True
    __slots__ = ("_success_port", "_failure_port")

    def __init__(self, node: Node, machine: Machine, children: list[Runner]) -> None:
        super().__init__(node, machine, children)
        self._success_port = machine.port_reader(node, "success_count", "-1")
        self._failure_port = machine.port_reader(node, "failure_count", "1")

    def initial_memory(self) -> Hashable:
        return ((), 0, 0)

    def tick(self) -> int:
        m = self.m
        count = len(self.children)
        success_value = as_int(self._success_port(), self.node, "success_count")
        required = threshold(success_value, count)
        max_failures = threshold(as_int(self._failure_port(), self.node, "failure_count"), count)
        if count < required or count < max_failures:
            raise TickError(f"{self.node.name}: a threshold is larger than its {count} children", self.node.location,
                            expected=f"success_count and failure_count <= {count}",
                            found=f"success_count={required}, failure_count={max_failures}")
        m.status[self.uid] = RUNNING
        done, successes, failures = m.memory[self.uid]
        completed = set(done)
        skipped = 0
        for index, child in enumerate(self.children):
            if index not in completed:
                result = child.execute()
                if result == SKIPPED:
                    skipped += 1
                elif result == SUCCESS:
                    completed.add(index)
                    successes += 1
                elif result == FAILURE:
                    completed.add(index)
                    failures += 1
                elif result != RUNNING:
                    raise self.child_returned_idle(child)
            if successes >= required or (success_value < 0 and successes + skipped >= required):
                return self._finish(SUCCESS)
            if count - failures < required or failures == max_failures:
                return self._finish(FAILURE)
        m.memory[self.uid] = (tuple(sorted(completed)), successes, failures)
        return SKIPPED if skipped == count else RUNNING

    def _finish(self, result: int) -> int:
        self.m.memory[self.uid] = ((), 0, 0)
        self.reset_children()
        return result

    def halt(self) -> None:
        self.m.memory[self.uid] = ((), 0, 0)
        super().halt()


class ParallelAllRunner(Runner):
    """Memory: ``(completed child indices, failures)``."""

    has_memory = True
    __slots__ = ("_max_failures",)

    def __init__(self, node: Node, machine: Machine, children: list[Runner]) -> None:
        super().__init__(node, machine, children)
        self._max_failures = machine.port_reader(node, "max_failures", "1")

    def initial_memory(self) -> Hashable:
        return ((), 0)

    def tick(self) -> int:
        m = self.m
        count = len(self.children)
        max_failures = threshold(as_int(self._max_failures(), self.node, "max_failures"), count)
        if count < max_failures:
            raise TickError(f"{self.node.name}: max_failures is larger than its {count} children", self.node.location,
                            expected=f"max_failures <= {count}", found=str(max_failures))
        m.status[self.uid] = RUNNING
        done, failures = m.memory[self.uid]
        completed = set(done)
        skipped = 0
        for index, child in enumerate(self.children):
            if index in completed:
                continue
            result = child.execute()
            if result == SUCCESS:
                completed.add(index)
            elif result == FAILURE:
                completed.add(index)
                failures += 1
            elif result == SKIPPED:
                skipped += 1
            elif result == IDLE:
                raise self.child_returned_idle(child)
        if skipped == count:
            m.memory[self.uid] = (tuple(sorted(completed)), failures)
            return SKIPPED
        if skipped + len(completed) >= count:
            self.reset_children()
            m.memory[self.uid] = ((), 0)
            return FAILURE if failures >= max_failures else SUCCESS
        m.memory[self.uid] = (tuple(sorted(completed)), failures)
        return RUNNING

    def halt(self) -> None:
        self.m.memory[self.uid] = ((), 0)
        super().halt()
