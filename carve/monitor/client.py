"""A Groot2 client: one ZeroMQ REQ socket to an executor's Groot2Publisher (BT.CPP 4).

Each :meth:`Groot2Client.request` sends one request (:mod:`carve.groot2.protocol`) and
waits at most ``timeout_s`` for its reply, which must echo the request's header. A REQ
socket that timed out cannot send again (ZeroMQ's strict send/receive alternation), so
it is closed and a new one connected before the next request; a reply that comes late
to the old socket is dropped with it. Needs pyzmq (``pip install '.[groot2]'``).
"""

from __future__ import annotations

import itertools
from typing import Sequence

from carve.errors import CarveError
from carve.groot2 import INSTALL_HINT
from carve.groot2.protocol import (REPLY_HEADER_SIZE, ProtocolError, ReplyHeader, RequestHeader, RequestType,
                                   is_error_reply)

try:
    import zmq
except ImportError:  # the error says how to install it when a client is made
    zmq = None  # type: ignore[assignment]


class NoAnswer(Exception):
    """The executor did not answer in time (it stopped, or the network is down)."""


class Refused(Exception):
    """The executor answered with the protocol's error reply."""


class Groot2Client:
    """Requests to ``tcp://host:port``; raises :class:`NoAnswer`, :class:`Refused` or
    :class:`~carve.groot2.protocol.ProtocolError` (a reply that breaks the protocol)."""

    def __init__(self, host: str, port: int, timeout_s: float = 1.0) -> None:
        if zmq is None:
            raise CarveError("carve monitor needs pyzmq, which is not installed", expected=INSTALL_HINT)
        self.address = f"tcp://{host}:{port}"
        self.timeout_ms = max(1, int(timeout_s * 1000))
        self._ids = itertools.count(1)
        self._context = zmq.Context()
        self._socket: zmq.Socket[bytes] | None = None
        self.tree_uuid: bytes | None = None  # of the last reply

    def _connect(self) -> zmq.Socket[bytes]:
        if self._socket is None:
            socket: zmq.Socket[bytes] = self._context.socket(zmq.REQ)
            socket.setsockopt(zmq.LINGER, 0)
            socket.setsockopt(zmq.RCVTIMEO, self.timeout_ms)
            socket.setsockopt(zmq.SNDTIMEO, self.timeout_ms)
            socket.connect(self.address)
            self._socket = socket
        return self._socket

    def _drop(self) -> None:
        if self._socket is not None:
            self._socket.close(0)
            self._socket = None

    def request(self, kind: RequestType, *payload: bytes) -> list[bytes]:
        """The frames of the reply after its header."""
        header = RequestHeader(int(kind), next(self._ids) & 0xFFFFFFFF)
        socket = self._connect()
        try:
            socket.send_multipart([header.encode(), *payload])
            reply: Sequence[bytes] = socket.recv_multipart()
        except zmq.Again:
            self._drop()
            raise NoAnswer(f"no answer from {self.address} within {self.timeout_ms} ms") from None
        except zmq.ZMQError as exc:
            self._drop()
            raise NoAnswer(f"{self.address}: {exc}") from None
        frames = [bytes(frame) for frame in reply]
        if is_error_reply(frames):
            raise Refused(frames[1].decode("utf-8", "replace") if len(frames) > 1 else "(no message)")
        if not frames or len(frames[0]) != REPLY_HEADER_SIZE:
            raise ProtocolError(f"{self.address} answered {kind.name} without a {REPLY_HEADER_SIZE}-byte reply header")
        head = ReplyHeader.decode(frames[0])
        if head.request.type != header.type or head.request.request_id != header.request_id:
            raise ProtocolError(f"{self.address} answered another request (type {head.request.type}, id "
                                f"{head.request.request_id}) to {kind.name} id {header.request_id}")
        self.tree_uuid = head.tree_uuid
        return frames[1:]

    def close(self) -> None:
        self._drop()
        self._context.term()

    def __enter__(self) -> Groot2Client:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
