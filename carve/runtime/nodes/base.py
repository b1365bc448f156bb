"""The base runner: BT.CPP's executeTick (pre/post-conditions), halting, child resets.

A runner is created once per node when a tree is compiled. Its node memory lives in
``machine.memory[uid]`` (never in attributes), so a state can be saved and restored
without asking each runner.

Hooks for subclasses:

- ``tick()`` runs when the node is ticked and no pre-condition decided; it returns
  the node's status. It may tick its children through ``child.execute()``.
- ``halt()`` runs when a parent halts this node (only while it is RUNNING) and when
  the whole tree is halted; it must reset the node's memory as BT.CPP's halt does,
  halt its RUNNING children, and leave the node IDLE. It must not tick anything.
- ``initial_memory()`` is the memory of a node that has never been ticked.
- ``shift_clock(memory, by_ms)``, for node types with ``reads_clock`` (their memory holds
  times on ``machine.now_ms``), runs between root ticks, never during one: it returns the
  memory as it reads on a clock set back by ``by_ms``, every time in it saturated where
  the node can no longer tell times apart. Every later tick must go exactly as it would
  from ``memory`` on the clock that was not set back: the closed system of
  :mod:`carve.check.system` keeps its clock at 0 this way and stays finite. It must not
  read or write the machine.
"""

from __future__ import annotations

from typing import Callable, ClassVar, Hashable

from carve.errors import CarveError
from carve.model.expr import ScriptError, compile_program, to_bool
from carve.model.ir import Node
from carve.runtime.machine import Machine, ScopeEnvironment, TickError
from carve.runtime.state import Value
from carve.runtime.status import FAILURE, IDLE, RUNNING, SKIPPED, SUCCESS

Script = Callable[[ScopeEnvironment], Value]


def as_bool(value: Value, node: Node, what: str) -> bool:
    """A script result cast to bool as BT.CPP's ``Any::cast<bool>()`` does."""
    try:
        return to_bool(value)
    except ValueError as fault:
        raise TickError(f"{what} of {node.name}: {fault}", node.location, expected="a boolean") from None


def port_bool(value: Value | None, node: Node, port: str) -> bool:
    """A port read as bool (BT.CPP's ``convertFromString<bool>``)."""
    if isinstance(value, bool):
        return value
    text = str(value).strip()
    if text in ("true", "True", "TRUE", "1"):
        return True
    if text in ("false", "False", "FALSE", "0"):
        return False
    raise TickError(f"port '{port}' of {node.name} is not a boolean", node.location, expected="true or false",
                    found=repr(value))


def as_int(value: Value | None, node: Node, port: str) -> int:
    """A port value read as an integer (literal text or a blackboard entry)."""
    if isinstance(value, bool):
        return int(value)
    if isinstance(value, int):
        return value
    if isinstance(value, float) and value.is_integer():
        return int(value)
    if isinstance(value, str):
        try:
            return int(value.strip(), 0)
        except ValueError:
            pass
    raise TickError(f"port '{port}' of {node.name} is not an integer", node.location, expected="an integer",
                    found=repr(value))


class Runner:
    """One node of a compiled tree."""

    #: Node types that keep memory (indices, counters, timers) between ticks.
    has_memory: ClassVar[bool] = False
    #: Node types that read ``machine.now_ms`` and keep times in their memory; they
    #: implement ``shift_clock``.
    reads_clock: ClassVar[bool] = False

    __slots__ = ("node", "uid", "m", "children", "env", "_pre", "_while", "_post", "_on_halted", "execute")

    def __init__(self, node: Node, machine: Machine, children: list[Runner]) -> None:
        self.node = node
        self.uid = node.uid
        self.m = machine
        self.children = children
        self.env = ScopeEnvironment(machine, node.scope)
        self._pre: list[tuple[str, Script]] = []
        self._while: Script | None = None
        self._post: dict[str, Script] = {}
        self._on_halted: Script | None = None
        for script in node.scripts:
            compiled: Script = compile_program(script.program)
            if script.attribute == "_onHalted":
                self._on_halted = compiled
            elif script.attribute.startswith("_on") or script.attribute == "_post":
                self._post[script.attribute] = compiled
            else:
                self._pre.append((script.attribute, compiled))
                if script.attribute == "_while":
                    self._while = compiled
        order = ("_failureIf", "_successIf", "_skipIf", "_while")
        self._pre.sort(key=lambda item: order.index(item[0]))
        self.execute: Callable[[], int] = self._execute_scripted if node.scripts else self._execute_plain

    def observe(self, starts: bool = False) -> None:
        """Record every status this node returns in ``machine.returned`` (slower); with
        ``starts``, also each tick that finds it IDLE in ``machine.started``."""
        inner = self.execute
        returned = self.m.returned
        uid = self.uid

        def execute() -> int:
            status = inner()
            returned.append((uid, status))
            return status

        if not starts:
            self.execute = execute
            return
        self.m.noting_starts = True
        if self.node.scripts:  # a pre-condition may decide: _execute_scripted notes the start
            self.execute = execute
            return
        started = self.m.started
        node_status = self.m.status

        def execute_noting_starts() -> int:
            if node_status[uid] == IDLE:
                started.append(uid)
            return execute()

        self.execute = execute_noting_starts

    def initial_memory(self) -> Hashable:
        return None

    def tick(self) -> int:
        raise NotImplementedError

    def shift_clock(self, memory: Hashable, by_ms: int) -> Hashable:
        """``memory`` on a clock set back by ``by_ms`` [ms] (see the module docstring)."""
        raise NotImplementedError(f"{type(self).__name__} declares reads_clock but cannot shift its clock")

    def halt(self) -> None:
        """ControlNode::halt: reset the children (halting RUNNING ones), become IDLE."""
        self.reset_children()
        self.m.status[self.uid] = IDLE

    # --- BT.CPP TreeNode::executeTick -------------------------------------------------

    def _execute_plain(self) -> int:
        status = self.tick()
        if status != SKIPPED:
            self.m.status[self.uid] = status
        return status

    def _execute_scripted(self) -> int:
        current = self.m.status[self.uid]
        decided: int | None = None
        if current == IDLE:
            for attribute, script in self._pre:
                holds = as_bool(self._run(script, attribute), self.node, attribute)
                if attribute == "_while":
                    if not holds:
                        decided = SKIPPED
                        break
                elif holds:
                    decided = {"_failureIf": FAILURE, "_successIf": SUCCESS, "_skipIf": SKIPPED}[attribute]
                    break
        elif current == RUNNING and self._while is not None:
            if not as_bool(self._run(self._while, "_while"), self.node, "_while"):
                self.halt_node()
                decided = SKIPPED
        m = self.m
        if m.observing:
            if decided is not None:
                m.decided.append(self.uid)
            elif current == IDLE and m.noting_starts:
                m.started.append(self.uid)
        status = self.tick() if decided is None else decided
        if status == SUCCESS or status == FAILURE:
            on_done = self._post.get("_onSuccess" if status == SUCCESS else "_onFailure")
            if on_done is not None:
                self._run(on_done, "_onSuccess" if status == SUCCESS else "_onFailure")
            always = self._post.get("_post")
            if always is not None:
                self._run(always, "_post")
        if status != SKIPPED:
            self.m.status[self.uid] = status
        return status

    def _run(self, script: Script, attribute: str) -> Value:
        try:
            return script(self.env)
        except ScriptError as exc:
            raise TickError(f"{attribute} of {self.node.name}: {exc.message}", self.node.location) from None
        except KeyError as exc:
            raise TickError(f"{attribute} of {self.node.name} uses the entry {exc}, which is not set",
                            self.node.location) from None

    # --- halting ------------------------------------------------------------------------

    def halt_node(self) -> None:
        """TreeNode::haltNode: halt, then run ``_onHalted``."""
        if self.m.observing and self.m.status[self.uid] == RUNNING:
            self.m.halted.append(self.uid)
        self.halt()
        if self._on_halted is not None:
            self._run(self._on_halted, "_onHalted")

    def halt_child(self, index: int) -> None:
        """ControlNode::haltChild: halt the child if RUNNING, then reset it to IDLE."""
        child = self.children[index]
        if self.m.status[child.uid] == RUNNING:
            child.halt_node()
        self.m.status[child.uid] = IDLE

    def reset_children(self) -> None:
        status = self.m.status
        for child in self.children:
            if status[child.uid] == RUNNING:
                child.halt_node()
            status[child.uid] = IDLE

    def child_returned_idle(self, child: Runner) -> TickError:
        return TickError(f"{child.node.name} returned IDLE to {self.node.name}", child.node.location,
                         expected="RUNNING, SUCCESS, FAILURE or SKIPPED")


class DecoratorRunner(Runner):
    """A node with one child, which BT.CPP resets after every tick that completes it."""

    __slots__ = ("child",)

    def __init__(self, node: Node, machine: Machine, children: list[Runner]) -> None:
        super().__init__(node, machine, children)
        self.child = children[0]
        inner = self.execute

        def execute() -> int:
            status = inner()
            child_status = self.m.status[self.child.uid]
            if child_status == SUCCESS or child_status == FAILURE:
                self.m.status[self.child.uid] = IDLE
            return status

        self.execute = execute

    def reset_child(self) -> None:
        self.halt_child(0)


class RunnerError(CarveError):
    """A runner cannot be built for a node (bad port value, missing registration)."""
