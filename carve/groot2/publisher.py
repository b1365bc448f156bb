"""The Groot2 server of a run: ``carve run --groot2 [PORT]``, as BT.CPP 4's ``Groot2Publisher``.

:class:`Groot2Publisher` binds a ZeroMQ REP socket on PORT (default 1667) and a PUB
socket on PORT + 1, on every interface, as BT.CPP does (Groot2 and btview find a robot's
tree there), and answers on a thread of its own:

- FULLTREE: the tree's XML with BT.CPP's uids (:mod:`carve.groot2.tree_xml`);
- STATUS: every node's status byte after the last root tick published, in BT.CPP's order
  (:mod:`carve.groot2.instances`, :mod:`carve.groot2.statuses`): the trace's statuses;
- BLACKBOARD: the named instances' blackboards, as BT.CPP's ``ExportBlackboardToJSON``
  gives them (the entries an instance stores itself; one created but never written is
  null), in MessagePack;
- TOGGLE_RECORDING / GET_TRANSITIONS: every status change of the trace from ``start``
  on, kept until asked for (the last 1,000, as BT.CPP keeps), each timed when its tick
  was published;
- HOOKS_DUMP: no hooks (``[]``); REMOVE_ALL_HOOKS and DISABLE_ALL_HOOKS: done (there are
  none). Breakpoints and status substitutions are not supported: HOOK_INSERT,
  HOOK_REMOVE and BREAKPOINT_UNLOCK get the protocol's error reply, and the PUB socket
  never sends (it announces reached breakpoints only);
- anything else: the error reply.

It is a :class:`~carve.runtime.executor.TickObserver`: after each root tick (and after
the halt of the tree at the end) the tick loop hands it the new state, from which it
builds an immutable snapshot and swaps it in; the server thread reads only snapshots, so
a client never slows the ticks down. :meth:`close` stops the thread and frees both ports.
"""

from __future__ import annotations

import threading
import time
import uuid
from collections import deque
from dataclasses import dataclass
from typing import Mapping, Sequence

from carve.errors import CarveError
from carve.groot2 import DEFAULT_PORT, INSTALL_HINT
from carve.groot2.instances import Instance, instances
from carve.groot2.msgpack import Packable, pack
from carve.groot2.protocol import (REQUEST_HEADER_SIZE, ReplyHeader, RequestHeader, RequestType, Transition,
                                   encode_statuses, encode_transitions, error_reply)
from carve.groot2.statuses import StatusBytes
from carve.groot2.tree_xml import fulltree_xml
from carve.model.ir import Tree
from carve.runtime.engine import Engine
from carve.runtime.executor import TickRecord
from carve.runtime.machine import LeafContext, LeafEvent
from carve.runtime.state import TreeState, Value
from carve.runtime.status import IDLE, Status

try:
    import zmq
except ImportError:  # the error says how to install it when a publisher is made
    zmq = None  # type: ignore[assignment]

#: How many transitions are kept for GET_TRANSITIONS (BT.CPP's bound): older ones are dropped.
MAX_TRANSITIONS = 1000
#: How long the server waits for a request before it looks whether it must stop, in [ms].
POLL_MS = 100
#: How long a reply may wait to be sent (BT.CPP's send timeout), in [ms].
SEND_TIMEOUT_MS = 1000

_HOOKS = "carve publishes a run; it does not support breakpoints nor status substitutions (Groot2's hooks)"


@dataclass(frozen=True, slots=True)
class Snapshot:
    """What the server answers from: the state after root tick ``tick`` (0: none yet)."""

    tick: int
    status_bytes: bytes  # indexed by uid (0 unused)
    blackboard: tuple[tuple[str, Value], ...]  # storage key, value (see carve.runtime.state)


class Groot2Publisher:
    """A run's Groot2 server on ``port`` and ``port + 1`` (see the module's docstring).

    ``host``: the interface to bind, ``*`` (every one, BT.CPP's choice) by default.
    Raises :class:`CarveError` when pyzmq is missing or a port cannot be bound.
    """

    #: The executor's engine must say what each node returned and which were halted (the status bytes read it).
    observes_nodes = True

    def __init__(self, tree: Tree, port: int = DEFAULT_PORT, host: str = "*",
                 max_transitions: int = MAX_TRANSITIONS) -> None:
        if zmq is None:
            raise CarveError("--groot2 needs pyzmq, which is not installed", expected=INSTALL_HINT)
        if not 0 < port < 65535:
            raise CarveError(f"--groot2 {port}: not a port Groot2Publisher can use (it binds the port and the next)",
                             expected="a port from 1 to 65534")
        self.tree = tree
        self.port = port
        self._instances = instances(tree)
        self._by_name: dict[str, Instance] = {instance.name: instance for instance in self._instances}
        self._order = tuple(uid for instance in self._instances for uid in instance.uids)
        self._xml = fulltree_xml(tree).encode("utf-8")
        self._uuid = uuid.uuid4().bytes
        self._statuses = StatusBytes(len(tree.nodes))
        self._engine = Engine(tree)  # the initial state, and the halt of the tree replayed
        self._created = self._engine.resolver.created
        self._state = self._engine.initial_state()
        self._lock = threading.Lock()  # the transitions and the recording flag
        self._snapshot = Snapshot(0, bytes(self._statuses.bytes), self._state.blackboard)
        self._recording = False
        self._recording_start = 0.0
        self._transitions: deque[Transition] = deque(maxlen=max_transitions)
        self._stop = threading.Event()
        self._lingering = threading.Event()
        self._context = zmq.Context()
        self._server = self._socket(zmq.REP, host, port)
        self._announcer = self._socket(zmq.PUB, host, port + 1)  # breakpoints only: it never sends here
        self._thread = threading.Thread(target=self._serve, name=f"groot2 publisher :{port}", daemon=True)
        self._thread.start()

    def _socket(self, kind: int, host: str, port: int) -> zmq.Socket[bytes]:
        socket: zmq.Socket[bytes] = self._context.socket(kind)
        socket.setsockopt(zmq.LINGER, 0)
        socket.setsockopt(zmq.SNDTIMEO, SEND_TIMEOUT_MS)
        try:
            socket.bind(f"tcp://{host}:{port}")
        except zmq.ZMQError as exc:
            socket.close(0)
            self._close_sockets()
            raise CarveError(f"--groot2 {self.port}: cannot bind port {port} ({exc})",
                             expected=f"ports {self.port} and {self.port + 1} free (another publisher, or "
                                      "another carve run --groot2, may hold them): --groot2 OTHER_PORT") from None
        return socket

    # -- TickObserver: on the executor's thread; builds a snapshot, never waits for a client ---------------

    def on_tick(self, record: TickRecord) -> None:
        """After root tick ``record.tick`` (on the executor's thread, after the monitor wrote its
        trace line): publish the statuses and blackboard it left. It takes no socket and waits
        for no client: the snapshot is built from the record and swapped in."""
        result = record.result
        changes = self._statuses.after_tick(record.state.status, result.returned, result.halted)
        self._publish(record.tick, record.state, changes)

    def on_halt(self, tick: int, events: tuple[LeafEvent, ...]) -> None:
        """After the halt of the whole tree that followed tick ``tick`` (on the executor's thread):
        every node IDLE. The halt is replayed from the last state on the publisher's own engine
        (it ticks no leaf and calls none: the executor's leaves were halted already), and
        published as tick ``tick + 1``, as the trace has it."""
        try:
            state, _ = self._engine.halt_tree(self._state, _Unticked())
        except Exception:  # the end of a run must not fail here: what a halt leaves, every node IDLE
            state = TreeState((IDLE,) * len(self._state.status), self._state.memory, self._state.blackboard)
        self._publish(tick + 1, state, self._statuses.after_tick(state.status))

    def _publish(self, tick: int, state: TreeState, changes: Sequence[tuple[int, int]]) -> None:
        self._state = state
        snapshot = Snapshot(tick, bytes(self._statuses.bytes), state.blackboard)
        now = time.monotonic()
        with self._lock:
            self._snapshot = snapshot
            if self._recording and changes:
                at_us = int((now - self._recording_start) * 1_000_000)
                self._transitions.extend(Transition(at_us, uid, status) for uid, status in changes)

    @property
    def published_tick(self) -> int:
        """The root tick whose statuses STATUS answers now (0: before the first)."""
        return self._snapshot.tick

    # -- the end -------------------------------------------------------------------------------

    def linger(self, seconds: float) -> None:
        """Keep answering (the last snapshot) for ``seconds`` [s], or until :meth:`stop_lingering`."""
        if seconds > 0:
            self._lingering.wait(seconds)

    def stop_lingering(self) -> None:
        """Thread-safe, and safe from a signal handler: :meth:`linger` returns now."""
        self._lingering.set()

    def close(self) -> None:
        """Stop the server thread and free both ports (idempotent)."""
        self._lingering.set()
        self._stop.set()
        if self._thread.is_alive() and self._thread is not threading.current_thread():
            self._thread.join()

    def __enter__(self) -> Groot2Publisher:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- the server thread ------------------------------------------------------------------------

    def _serve(self) -> None:
        poller = zmq.Poller()
        poller.register(self._server, zmq.POLLIN)
        try:
            while not self._stop.is_set():
                if not poller.poll(POLL_MS):
                    continue
                try:
                    frames = self._server.recv_multipart()
                except zmq.ZMQError:
                    continue
                try:
                    reply = self.answer(frames)
                except Exception as exc:  # a request that breaks the answer must not stop the server
                    reply = error_reply(f"carve: {type(exc).__name__}: {exc}")
                try:
                    self._server.send_multipart(reply)
                except zmq.ZMQError:
                    continue  # the client went away
        finally:
            self._close_sockets()

    def _close_sockets(self) -> None:
        for name in ("_server", "_announcer"):
            socket = getattr(self, name, None)
            if socket is not None:
                socket.close(0)
        self._context.term()

    def answer(self, frames: Sequence[bytes]) -> list[bytes]:
        """The reply to one request (its frames), from the current snapshot."""
        if not frames or len(frames[0]) != REQUEST_HEADER_SIZE:
            return error_reply("wrong request header")
        header = RequestHeader.decode(bytes(frames[0]))
        head = ReplyHeader(header, self._uuid).encode()
        kind = header.known_type
        snapshot = self._snapshot
        if kind is RequestType.FULLTREE:
            return [head, self._xml]
        if kind is RequestType.STATUS:
            return [head, encode_statuses((uid, snapshot.status_bytes[uid]) for uid in self._order)]
        if kind in (RequestType.BLACKBOARD, RequestType.TOGGLE_RECORDING) and len(frames) != 2:
            return error_reply("must be 2 parts message")
        if kind is RequestType.BLACKBOARD:
            return [head, pack(self._blackboards(bytes(frames[1]).decode("utf-8", "replace"), snapshot))]
        if kind is RequestType.TOGGLE_RECORDING:
            return [head, *self._toggle_recording(bytes(frames[1]))]
        if kind is RequestType.GET_TRANSITIONS:
            with self._lock:
                taken = list(self._transitions)
                self._transitions.clear()
            return [head, encode_transitions(taken)]
        if kind is RequestType.HOOKS_DUMP:
            return [head, b"[]"]
        if kind in (RequestType.REMOVE_ALL_HOOKS, RequestType.DISABLE_ALL_HOOKS):
            return [head]
        if kind in (RequestType.HOOK_INSERT, RequestType.HOOK_REMOVE, RequestType.BREAKPOINT_UNLOCK):
            return error_reply(_HOOKS)
        return error_reply("Request not recognized")

    def _toggle_recording(self, command: bytes) -> list[bytes]:
        if command == b"start":
            with self._lock:
                self._recording = True
                self._recording_start = time.monotonic()
                self._transitions.clear()
            return [str(time.time_ns() // 1000).encode("ascii")]
        if command == b"stop":
            with self._lock:
                self._recording = False
        return []

    def _blackboards(self, names: str, snapshot: Snapshot) -> dict[str, Packable]:
        dump: dict[str, Packable] = {}
        for name in names.split(";"):
            instance = self._by_name.get(name)
            if instance is not None:
                dump[name] = _entries(snapshot.blackboard, self._created, instance.scope)
        return dump


def _entries(blackboard: Sequence[tuple[str, Value]], created: frozenset[str], scope: int) -> dict[str, Packable]:
    """The entries the blackboard of ``scope`` stores itself (0: the root's), by key; one created but not written: null."""
    values: Mapping[str, Value] = dict(blackboard)
    out: dict[str, Packable] = {}
    for storage in sorted(set(values) | created):
        owner, key = _split(storage)
        if owner == scope:
            out[key] = values.get(storage)
    return out


def _split(storage: str) -> tuple[int, str]:
    """(scope, key) of a storage key: ``"<subtree uid>:<key>"``, else a root entry."""
    head, colon, key = storage.partition(":")
    if colon and head.isdigit():
        return int(head), key
    return 0, storage


class _Unticked:
    """The leaves of a replayed halt: a halt ticks no leaf, and halting one changes nothing the publisher shows."""

    def tick(self, context: LeafContext) -> Status:
        raise RuntimeError(f"a halt of the tree ticked leaf {context.node.uid}")

    def halt(self, context: LeafContext) -> None:
        pass
