"""Leaves: the built-in ones, and external leaves whose results come from outside."""

from __future__ import annotations

from typing import Mapping

from carve.model.expr import compile_program, parse_script
from carve.model.ir import Node, PortKind
from carve.runtime.machine import HALTED, Machine, TickError
from carve.runtime.nodes.base import Runner, as_bool, port_bool
from carve.runtime.state import Value
from carve.runtime.status import FAILURE, IDLE, RUNNING, SUCCESS, Status


#: What an external leaf may return, as the plain ints of the hot path.
_LEAF_RESULTS = {Status.RUNNING: RUNNING, Status.SUCCESS: SUCCESS, Status.FAILURE: FAILURE}


class AlwaysSuccessRunner(Runner):
    __slots__ = ()

    def tick(self) -> int:
        return SUCCESS


class AlwaysFailureRunner(Runner):
    __slots__ = ()

    def tick(self) -> int:
        return FAILURE


class ScriptRunner(Runner):
    """Script (always SUCCESS) and ScriptCondition (SUCCESS when the code is true)."""

    __slots__ = ("_code", "_condition")

    def __init__(self, node: Node, machine: Machine, children: list[Runner]) -> None:
        super().__init__(node, machine, children)
        port = node.port("code")
        assert port is not None  # the loader requires it
        if port.kind is not PortKind.LITERAL:
            raise TickError(f"the code of {node.name} must be written in the XML", node.location,
                            expected="a script", found=port.text)
        self._code = compile_program(parse_script(port.text, node.location))
        self._condition = node.id == "ScriptCondition"

    def tick(self) -> int:
        result = self._run(self._code, "code")
        if self._condition:
            return SUCCESS if as_bool(result, self.node, "code") else FAILURE
        return SUCCESS


def parse_as(current: Value, text: str, node: Node) -> Value:
    """``text`` read as a value of ``current``'s type, as BT.CPP's SetBlackboard parses a
    literal into the type of the entry it writes (``convertFromString``)."""
    try:
        if isinstance(current, bool):
            return port_bool(text, node, "value")
        if isinstance(current, int):
            return int(text.strip())
        if isinstance(current, float):
            return float(text.strip())
    except (TickError, ValueError):
        pass
    else:
        return text
    raise TickError(f"{node.name} cannot convert '{text}' to the type of the entry it writes", node.location,
                    expected=f"a {type(current).__name__} like the entry's value {current!r}", found=text)


class SetBlackboardRunner(Runner):
    """Copy ``value`` (a literal, or the entry ``{key}``) to the entry ``output_key``; a
    literal written into an entry of another type is parsed into that type."""

    __slots__ = ("_value", "_target")

    def __init__(self, node: Node, machine: Machine, children: list[Runner]) -> None:
        super().__init__(node, machine, children)
        self._value = machine.port_reader(node, "value")
        target = node.port("output_key")
        assert target is not None
        key = target.key if target.key is not None else target.text.strip()
        self._target = machine.resolver.resolve(node.scope, key)

    def tick(self) -> int:
        value = self._value()
        assert value is not None
        current = self.m.blackboard.get(self._target)
        if isinstance(value, str) and current is not None and not isinstance(current, str):
            value = parse_as(current, value, self.node)
        self.m.blackboard[self._target] = value
        return SUCCESS


class UnsetBlackboardRunner(Runner):
    __slots__ = ("_target",)

    def __init__(self, node: Node, machine: Machine, children: list[Runner]) -> None:
        super().__init__(node, machine, children)
        port = node.port("key")
        assert port is not None
        self._target = machine.resolver.resolve(node.scope, port.key or port.text.strip())

    def tick(self) -> int:
        self.m.blackboard.pop(self._target, None)
        return SUCCESS


class ExternalLeafRunner(Runner):
    """A leaf whose behaviour is not BT.CPP's: a skill, a script, a checker's choice.

    Its ticks and its halts while RUNNING are the events of a trace.
    """

    __slots__ = ("_readers", "_defaults", "_starts")

    def __init__(self, node: Node, machine: Machine, children: list[Runner], defaults: dict[str, str]) -> None:
        super().__init__(node, machine, children)
        self._defaults = defaults
        self._readers = {p.name: machine.port_reader(node, p.name) for p in node.ports}
        self._starts: list[bool] | None = None

    def observe(self, starts: bool = False) -> None:
        super().observe(starts)
        if starts:
            self._starts = self.m.leaf_starts

    # LeafContext
    @property
    def now_ms(self) -> int:
        return self.m.now_ms

    @property
    def blackboard(self) -> Mapping[str, Value]:
        return self.m.blackboard

    def get_input(self, port: str) -> Value | None:
        reader = self._readers.get(port)
        if reader is None:
            return self._defaults.get(port)
        return reader()

    def set_output(self, port: str, value: Value) -> None:
        key = self.m.storage_key(self.node, port)
        if key is None:
            raise TickError(f"{self.node.name} writes the port '{port}', which is not bound to an entry",
                            self.node.location, expected=f'{port}="{{key}}"')
        self.m.blackboard[key] = value

    def tick(self) -> int:
        leaves = self.m.leaves
        assert leaves is not None
        answer = leaves.tick(self)
        result = _LEAF_RESULTS.get(answer)
        if result is None:
            shown = answer.name if isinstance(answer, Status) else repr(answer)
            raise TickError(f"leaf {self.node.name} returned {shown}", self.node.location,
                            expected="RUNNING, SUCCESS or FAILURE")
        self.m.events.append((self.uid, result))
        if self._starts is not None:  # the node's status is set once the tick returns
            self._starts.append(self.m.status[self.uid] == IDLE)
        return result

    def halt(self) -> None:
        if self.m.status[self.uid] == RUNNING:
            leaves = self.m.leaves
            assert leaves is not None
            leaves.halt(self)
            self.m.events.append((self.uid, HALTED))
        self.m.status[self.uid] = IDLE
