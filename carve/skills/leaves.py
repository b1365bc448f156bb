"""What remote and in-process skill leaves share: the requests a leaf tick makes.

For each tick of an external leaf, :class:`SkillLeaves` reads its ports ``serverPort``
(the server's name), ``target`` and ``resources``, and asks the server for
``request_tick_timed(ActionID(target, resources, uid), params)``. ``params`` are

1. the blackboard properties of ``target`` (``getData`` from the blackboard server,
   skipped when the leaf's server *is* the blackboard, or the target is empty). Between
   :meth:`SkillLeaves.begin_tick` and :meth:`SkillLeaves.end_tick` (the executor calls
   them around every root tick) each target is fetched once and the copy reused by the
   next leaves of the same target, until a leaf of the blackboard itself that may write
   (anything but a ``CheckCondition``: ``SetCondition``, ``ResetCondition``...) is
   ticked or halted: that empties the copies, so the next leaf sees the write as the
   blackboard has it. Writes that skill servers make to the blackboard on their own,
   during a root tick, are seen from the next root tick on;
2. the leaf's other ports, by name (over properties of the same name);
3. ``_node_id``: the leaf's registration ID (``CheckCondition``).

A halt of a RUNNING leaf sends ``request_halt`` with the ActionID and params of its
last tick. A call that gets no answer makes the leaf FAILURE for that tick and adds a
:class:`SkillFault` to ``faults``; each answered tick adds a :class:`TickTiming` to
``timings`` (both keep the last ``keep`` records; ``take_*`` empties them).

Subclasses give the transport: ``_request(server, method, *args)``, raising
:class:`CallFailed` when there is no answer.
"""

from __future__ import annotations

import time
from collections import deque
from typing import Any, Sequence

from carve.errors import CarveError
from carve.model.ir import PortKind, Tree
from carve.runtime.machine import LeafContext
from carve.runtime.registry import runner_factory
from carve.runtime.state import Value
from carve.runtime.status import Status
from carve.skills.blackboard import CONDITION_LEAVES
from carve.skills.faults import FaultKind, SkillFault, TickTiming
from carve.skills.interface import BT_HALTED, FROM_WIRE, NODE_ID_PARAM, thrift, wire_name
from carve.skills.registry import UnknownServer

#: Ports every skill leaf may have that are not passed in ``params``.
ROUTING_PORTS = ("serverPort", "target", "resources")

#: Records kept in ``faults`` and ``timings`` by default.
DEFAULT_KEEP = 10_000


class CallFailed(Exception):
    """A skill call that got no answer."""

    def __init__(self, kind: FaultKind, message: str, address: str = "") -> None:
        super().__init__(message)
        self.kind = kind
        self.message = message
        self.address = address


def port_text(value: Value | None) -> str:
    """A port value as the text BT.CPP would send (``true``/``false`` for booleans)."""
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    return str(value)


class SkillLeaves:
    """The runtime's ``Leaves`` over tick servers. Called by one executor thread at a time.

    ``blackboard`` is the blackboard server's name (None: no properties are fetched).
    """

    def __init__(self, blackboard: str | None, keep: int = DEFAULT_KEEP) -> None:
        self.blackboard = blackboard
        self.faults: deque[SkillFault] = deque(maxlen=keep)
        self.timings: deque[TickTiming] = deque(maxlen=keep)
        self._ports: dict[int, tuple[str, ...]] = {}
        self._sent: dict[int, tuple[str, Any, dict[str, str]]] = {}  # uid -> server, ActionID, params
        self._properties: dict[str, dict[str, str]] | None = None  # target -> properties, within a root tick

    # -- the transport ------------------------------------------------------------------

    def _request(self, server: str, method: str, *args: Any) -> Any:
        """``method(*args)`` on ``server``; raises CallFailed when there is no answer."""
        raise NotImplementedError

    def _tick_request(self, server: str, action: Any, params: dict[str, str]) -> tuple[Any, int | None, int | None]:
        """(ReturnStatus code, server received_ns, server answered_ns) of one tick."""
        reply = self._request(server, "request_tick_timed", action, params)
        return reply.status, reply.received_ns, reply.answered_ns

    def connect(self, servers: Sequence[str]) -> dict[str, str]:
        """Before the first tick: opens what calling ``servers`` needs, so that the first
        tick does not pay for it. What could not be opened, by server name, with the
        reason; those servers are tried again when first called. Nothing to open here."""
        return {}

    def names(self) -> tuple[str, ...]:
        """The server names this side knows."""
        raise NotImplementedError

    def address(self, server: str) -> str:
        """Where ``server`` was last reached, for messages ("" when never)."""
        raise NotImplementedError

    # -- Leaves -------------------------------------------------------------------------

    def begin_tick(self) -> None:
        """A root tick starts: targets' properties are fetched once until :meth:`end_tick`."""
        self._properties = {}

    def end_tick(self) -> None:
        """The root tick is over: every leaf fetches its target's properties again."""
        self._properties = None

    def tick(self, context: LeafContext) -> Status:
        node = context.node
        server = port_text(context.get_input("serverPort")).strip()
        if not server:
            raise CarveError(f"the leaf {node.name} does not name its skill server", node.location,
                             expected='a port serverPort="/module_name"')
        target = port_text(context.get_input("target"))
        resources = port_text(context.get_input("resources"))
        last = self._sent.get(node.uid)
        action = last[1] if last is not None and (last[1].target, last[1].resources) == (target, resources) \
            else thrift.ActionID(target, resources, node.uid)
        params: dict[str, str] = {}
        if server == self.blackboard:
            self._board_writes(node.id)
        elif target and self.blackboard is not None:
            fetched = self._target_properties(self.blackboard, target, context)
            if fetched is None:
                return Status.FAILURE
            params = fetched
        ports = self._ports.get(node.uid)
        if ports is None:
            ports = self._ports[node.uid] = tuple(p.name for p in node.ports if p.name not in ROUTING_PORTS)
        for port in ports:
            value = context.get_input(port)
            if value is not None:
                params[port] = port_text(value)
        params[NODE_ID_PARAM] = node.id
        self._sent[node.uid] = (server, action, params)
        sent_ns = time.time_ns()
        try:
            code, received_ns, answered_ns = self._tick_request(server, action, params)
        except CallFailed as failed:
            self._fault(failed, server, context, "tick", sent_ns)
            return Status.FAILURE
        self.timings.append(TickTiming(server, node.uid, code, sent_ns, received_ns, answered_ns, time.time_ns()))
        status = FROM_WIRE.get(code)
        if status is None:
            self._fault(CallFailed(FaultKind.BAD_STATUS, f"answered {wire_name(code)} to a tick", self.address(server)),
                        server, context, "tick", sent_ns)
            return Status.FAILURE
        return status

    def halt(self, context: LeafContext) -> None:
        last = self._sent.get(context.node.uid)
        if last is None:
            return
        server, action, params = last
        if server == self.blackboard:
            self._board_writes(context.node.id)
        start_ns = time.time_ns()
        try:
            code = self._request(server, "request_halt", action, params)
        except CallFailed as failed:
            self._fault(failed, server, context, "halt", start_ns)
            return
        if code != BT_HALTED:
            self._fault(CallFailed(FaultKind.BAD_STATUS, f"answered {wire_name(code)} to a halt", self.address(server)),
                        server, context, "halt", start_ns)

    def _target_properties(self, board: str, target: str, context: LeafContext) -> dict[str, str] | None:
        """A copy of the blackboard properties of ``target``; None (a fault recorded) without an answer."""
        cache = self._properties
        if cache is not None:
            cached = cache.get(target)
            if cached is not None:
                return dict(cached)
        start_ns = time.time_ns()
        try:
            properties = dict(self._request(board, "getData", target) or {})
        except CallFailed as failed:
            self._fault(failed, board, context, "getData", start_ns)
            return None
        if cache is not None:
            cache[target] = dict(properties)
        return properties

    def _board_writes(self, node_id: str) -> None:
        """A leaf of the blackboard is called: unless it only reads, the fetched properties are stale."""
        if self._properties and CONDITION_LEAVES.get(node_id, "") is not None:
            self._properties.clear()

    # -- records ------------------------------------------------------------------------

    def take_faults(self) -> list[SkillFault]:
        """The faults recorded since the last call, oldest first."""
        faults = list(self.faults)
        self.faults.clear()
        return faults

    def take_timings(self) -> list[TickTiming]:
        """The tick timings recorded since the last call, oldest first."""
        timings = list(self.timings)
        self.timings.clear()
        return timings

    def check(self, tree: Tree) -> None:
        """Before running: every skill leaf names a known server (CarveError at its line).

        The port may be written on the leaf or have a default in the TreeNodesModel; a
        ``serverPort`` that is a blackboard entry is checked when the leaf is ticked.
        """
        known = set(self.names())
        leaves = [node for node in tree.leaves if runner_factory(node.id) is None]
        for node in leaves:
            port = node.port("serverPort")
            model = tree.model(node.id)
            default = next((p.default for p in model.ports if p.name == "serverPort"), None) if model else None
            if port is None and default is None:
                raise CarveError(f"the leaf {node.name} does not name its skill server", node.location,
                                 expected='a port serverPort="/module_name"')
            name = port.text.strip() if port is not None else str(default).strip()
            if (port is None or port.kind is PortKind.LITERAL) and name not in known:
                raise UnknownServer(name, known, node.location)
        uses_board = [node for node in leaves if node.port("target") is not None]
        if self.blackboard is not None and self.blackboard not in known and uses_board:
            raise UnknownServer(self.blackboard, known, uses_board[0].location)

    def _fault(self, failed: CallFailed, server: str, context: LeafContext, call: str, start_ns: int) -> None:
        now_ns = time.time_ns()
        node = context.node
        self.faults.append(SkillFault(server, failed.address, node.uid, node.name, node.location, call, failed.kind,
                                      failed.message, (now_ns - start_ns) / 1e9, now_ns))
