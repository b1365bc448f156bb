"""The working area of one tree while it is ticked, and what leaves see of it.

:class:`Machine` holds the mutable arrays the node runners read and write during a
tick (statuses, node memory, blackboard, clock, wake-up flag, events). The pure step
function in :mod:`carve.runtime.engine` loads a :class:`TreeState` into it, ticks, and
saves the result: the machine never outlives a step as far as callers can tell.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Callable, Hashable, Mapping, Protocol

from carve.errors import CarveError
from carve.model.expr import convert_assigned
from carve.model.ir import Node, PortKind
from carve.model.semantics import Semantics
from carve.runtime.blackboard import ScopeResolver
from carve.runtime.state import Value
from carve.runtime.status import Status

if TYPE_CHECKING:
    from carve.runtime.nodes.base import Runner

#: Event code of a RUNNING leaf that was halted (the other codes are statuses).
HALTED = -1


class TickMode(enum.Enum):
    """BT.CPP's two ways of ticking the root."""

    ONCE = "once"  # Tree::tickOnce(): re-tick while RUNNING and a wake-up was signalled
    EXACTLY = "exactly"  # Tree::tickExactlyOnce(): one pass
    ROOT = "root"  # BT.CPP 3.8's Tree::tickRoot(): one pass (3.8 has no wake-up re-ticks)

    @property
    def label(self) -> str:
        return {"once": "tickOnce", "exactly": "tickExactlyOnce", "root": "tickRoot"}[self.value]

    @staticmethod
    def for_semantics(semantics: Semantics, requested: TickMode | None = None) -> TickMode:
        """The tick mode of a tree of ``semantics``: BT.CPP 3.8 has only tickRoot, 4.10
        tickOnce (the default) and tickExactlyOnce."""
        allowed = (TickMode.ROOT,) if semantics is Semantics.BTCPP_3_8 else (TickMode.ONCE, TickMode.EXACTLY)
        if requested is None:
            return allowed[0]
        if requested not in allowed:
            raise CarveError(f"{semantics.label} has no {requested.label}",
                             expected=" or ".join(f"{m.value} ({m.label})" for m in allowed), found=requested.value,
                             choices=tuple(m.value for m in allowed))
        return requested


class TickError(CarveError):
    """The tree cannot be ticked further (BT.CPP would throw), at a node's XML line."""


class EndlessTick(TickError):
    """A tickOnce that re-ticked the tree more times than the engine allows: BT.CPP would
    never return from it."""


#: Called at the end of every iteration of one execution of an in-tick loop (BT.CPP 3.8's
#: Repeat and RetryUntilSuccessful go on to the next cycle in the same tick) with the
#: loop's own state; raises when the loop would never end. See :meth:`Machine.watch_loop`.
LoopWatch = Callable[[Hashable], None]


class LeafContext(Protocol):
    """What a leaf's behaviour may read and write while it is ticked or halted."""

    @property
    def node(self) -> Node: ...

    @property
    def now_ms(self) -> int: ...

    @property
    def blackboard(self) -> Mapping[str, Value]:
        """Every entry of the tree, by storage key, as it is now (the monitors read it)."""
        ...

    def get_input(self, port: str) -> Value | None: ...

    def set_output(self, port: str, value: Value) -> None: ...


class Leaves(Protocol):
    """Where external leaves' results come from: a script, a skill, a checker's choice.

    ``tick`` runs when the tree ticks an external leaf and must return RUNNING, SUCCESS
    or FAILURE (never IDLE); ``halt`` runs when a RUNNING leaf is halted. Neither may
    tick or halt other nodes.
    """

    def tick(self, context: LeafContext) -> Status: ...

    def halt(self, context: LeafContext) -> None: ...


@dataclass(frozen=True, slots=True)
class LeafEvent:
    """An external leaf was ticked (``outcome`` S/F/R) or halted while RUNNING (H)."""

    uid: int
    name: str
    outcome: str

    def __str__(self) -> str:
        return f"{self.name}:{self.outcome}"


class Machine:
    """Mutable arrays shared by the runners of one compiled tree."""

    def __init__(self, resolver: ScopeResolver, enums: dict[str, int]) -> None:
        self.status: list[int] = []
        self.memory: list[Any] = []  # per node: hashable data whose shape the node type decides
        self.blackboard: dict[str, Value] = {}
        self.now_ms = 0
        self.wake_up = False
        self.events: list[tuple[int, int]] = []
        self.leaves: Leaves | None = None
        self.resolver = resolver
        self.enums = enums
        self.runners: list[Runner] = []
        #: With ``observing``, every node's returns (uid, status) and halts of RUNNING
        #: nodes (uid) in the current root tick, for property observables.
        self.observing = False
        self.returned: list[tuple[int, int]] = []
        self.halted: list[int] = []
        #: With ``observing``: one entry per execution whose result a pre-condition decided
        #: (``_failureIf _successIf _skipIf _while``): the node's own tick did not run.
        self.decided: list[int] = []
        #: With ``observing`` and starts: the nodes whose own tick ran while they were
        #: IDLE, and per leaf tick event (halts aside), whether it found the leaf IDLE.
        self.started: list[int] = []
        self.leaf_starts: list[bool] = []
        self.noting_starts = False
        #: Iterations of one in-tick loop taken to mean that it never ends.
        self.max_loop_iterations = 10_000
        #: ``watch_loop(node)`` starts watching one execution of an in-tick loop of that
        #: node. The runtime counts its iterations; the explicit engine replaces it to tell
        #: when the loop comes back to where it was (then it can go on forever).
        self.watch_loop: Callable[[Node], LoopWatch] = self._count_iterations

    def _count_iterations(self, node: Node) -> LoopWatch:
        iterations = 0
        limit = self.max_loop_iterations

        def watch(_: Hashable) -> None:
            nonlocal iterations
            iterations += 1
            if iterations >= limit:
                raise EndlessTick(f"this tick does not return: {node.name} went round its loop {limit} times in "
                                  "one tick, the most carve allows (BT.CPP 3.8 goes on until the loop ends, "
                                  "forever if it never does)", node.location,
                                  expected="a loop whose child stops finishing at once (e.g. no Repeat or "
                                           "RetryUntilSuccessful of -1 over a child that finishes at once)")

        return watch

    def signal_wake_up(self) -> None:
        self.wake_up = True

    def port_reader(self, node: Node, name: str, default: str | None = None,
                    unset_is_none: bool = False) -> Callable[[], Value | None]:
        """A function returning the port's current value (None when unset and no default).

        An entry that is not set is an error (BT.CPP's ``getInput`` fails and the node
        throws), or None with ``unset_is_none`` (for nodes that go on without the value)."""
        value = node.port(name)
        if value is None:
            return lambda: default
        if value.kind is PortKind.LITERAL:
            text = value.text
            return lambda: text
        assert value.key is not None
        key = self.resolver.resolve(node.scope, "@" + value.key if value.kind is PortKind.ROOT_ENTRY else value.key)
        board = self.blackboard

        def read() -> Value | None:
            if key not in board:
                if unset_is_none:
                    return None
                raise TickError(f"port '{name}' of {node.name} reads the entry '{value.text}', which is not set",
                                node.location)
            return board[key]

        return read

    def storage_key(self, node: Node, name: str) -> str | None:
        """The entry a port writes to (``{key}``), or None for a literal port."""
        value = node.port(name)
        if value is None or value.key is None:
            return None
        return self.resolver.resolve(node.scope, "@" + value.key if value.kind is PortKind.ROOT_ENTRY else value.key)


class ScopeEnvironment:
    """The script language's view of one blackboard scope."""

    __slots__ = ("_machine", "_scope")

    def __init__(self, machine: Machine, scope: int) -> None:
        self._machine = machine
        self._scope = scope

    def get(self, key: str) -> Value:
        return self._machine.blackboard[self._machine.resolver.resolve(self._scope, key)]

    def set(self, key: str, value: Value, create: bool) -> None:
        """Store as BT.CPP does: an existing entry keeps its type (ValueError if it cannot)."""
        board = self._machine.blackboard
        storage = self._machine.resolver.resolve(self._scope, key)
        current = board.get(storage)
        if current is None and not create and storage not in self._machine.resolver.created:
            raise KeyError(key)
        board[storage] = value if current is None or type(current) is type(value) else convert_assigned(
            current, value, self._machine.enums.get)

    def enum_value(self, name: str) -> int | None:
        return self._machine.enums.get(name)
