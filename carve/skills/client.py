"""Skill leaves over the network: each leaf tick is a Thrift call to its tick server.

:class:`RemoteLeaves` keeps one connection per server name, opened at the address the
registry gives before the first tick (:meth:`RemoteLeaves.connect`) or on first use.
Every socket operation is bounded by ``timeout_s`` [s], so a server that is down or too
slow costs the tree at most about ``timeout_s`` per call and makes the leaf FAILURE for
that tick, with a :class:`~carve.skills.faults.SkillFault`.

After a timeout or a transport error the connection is closed (thriftpy2 would read
the late reply as the answer to the next call) and the server is not called again for
``retry_s`` [s]: meanwhile its calls fail at once (``UNAVAILABLE``), then the name is
resolved again and a new connection opened, so a restarted server is found even on a
new port. A server built from the seed interface, without ``request_tick_timed``, is
ticked with ``request_tick`` (its timings have no server timestamps).
"""

from __future__ import annotations

import time
from typing import Any, Sequence

from thriftpy2.thrift import TApplicationException
from thriftpy2.transport import TTransportException

from carve.errors import CarveError
from carve.skills.faults import FaultKind
from carve.skills.interface import SkillError, error_message, thrift
from carve.skills.leaves import DEFAULT_KEEP, CallFailed, SkillLeaves
from carve.skills.registry import Registry, UnknownServer
from carve.skills.transport import Address, Connection

#: Thrift application errors that mean the reply made no sense.
_BAD_REPLIES = {TApplicationException.MISSING_RESULT, TApplicationException.PROTOCOL_ERROR,
                TApplicationException.BAD_SEQUENCE_ID, TApplicationException.INVALID_MESSAGE_TYPE,
                TApplicationException.WRONG_METHOD_NAME}


class _Link:
    """One server name's connection, and when it may be tried again after a failure."""

    __slots__ = ("name", "service", "address", "connection", "retry_at", "failure", "timed")

    def __init__(self, name: str, service: Any) -> None:
        self.name = name
        self.service = service
        self.address: Address | None = None
        self.connection: Connection | None = None
        self.retry_at = 0.0  # time.monotonic() [s]
        self.failure = ""
        self.timed = True  # the server implements request_tick_timed


class RemoteLeaves(SkillLeaves):
    """The runtime's ``Leaves`` over tick servers found through ``registry``.

    ``blackboard`` names the blackboard server whose properties of each leaf's target
    are sent with its ticks (None: none are); ``timeout_s`` [s] bounds every socket
    operation; ``retry_s`` [s] is how long a server that failed is not called again.
    """

    def __init__(self, registry: Registry, *, blackboard: str | None = "/blackboard", timeout_s: float = 0.5,
                 retry_s: float = 1.0, keep: int = DEFAULT_KEEP) -> None:
        super().__init__(blackboard, keep)
        self.registry = registry
        self.timeout_s = timeout_s
        self.retry_s = retry_s
        self._links: dict[str, _Link] = {}

    def names(self) -> tuple[str, ...]:
        return self.registry.names()

    def address(self, server: str) -> str:
        link = self._links.get(server)
        return str(link.address) if link is not None and link.address is not None else ""

    def close(self) -> None:
        """Closes every connection (they reopen on the next call)."""
        for link in self._links.values():
            if link.connection is not None:
                link.connection.close()
                link.connection = None

    def __enter__(self) -> RemoteLeaves:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- transport ----------------------------------------------------------------------

    def connect(self, servers: Sequence[str]) -> dict[str, str]:
        """Opens the connection to each of ``servers`` that has none; the ones that failed, with why.

        A failure here does not hold the server back (no ``retry_s`` wait): its first
        call tries again, and the fault is that call's, at its tick.
        """
        failed: dict[str, str] = {}
        for server in servers:
            link = self._link(server)
            if link.connection is None:
                try:
                    self._connect(link)
                except CallFailed as failure:
                    failed[server] = failure.message
                    link.retry_at = 0.0
        return failed

    def _link(self, server: str) -> _Link:
        link = self._links.get(server)
        if link is None:
            service = thrift.BlackBoardWrapper if server == self.blackboard else thrift.BT_request
            link = self._links[server] = _Link(server, service)
        return link

    def _request(self, server: str, method: str, *args: Any) -> Any:
        link = self._link(server)
        connection = link.connection or self._connect(link)
        try:
            return getattr(connection.client, method)(*args)
        except Exception as exc:
            raise self._failed(link, connection, exc) from None

    def _failed(self, link: _Link, connection: Connection, exc: Exception) -> CallFailed:
        """What a call's exception means; drops the connection unless it is still in step."""
        where = str(connection.address)
        if isinstance(exc, SkillError):
            return CallFailed(FaultKind.SKILL_ERROR, error_message(exc), where)
        if isinstance(exc, TApplicationException):
            if exc.type == TApplicationException.UNKNOWN_METHOD:
                return CallFailed(FaultKind.UNKNOWN_METHOD, str(exc), where)
            if exc.type not in _BAD_REPLIES:
                return CallFailed(FaultKind.SKILL_ERROR, str(exc), where)
            kind, message = FaultKind.BAD_REPLY, str(exc)
        elif isinstance(exc, TimeoutError):
            kind, message = FaultKind.TIMEOUT, f"no answer within {self.timeout_s} s"
        elif isinstance(exc, (TTransportException, OSError)):
            kind, message = FaultKind.DISCONNECTED, _broken(exc)
        else:  # undecodable bytes: TProtocolException, struct.error, UnicodeDecodeError...
            kind, message = FaultKind.BAD_REPLY, f"the reply is not Thrift: {type(exc).__name__}: {exc}"
        self._drop(link, message)
        return CallFailed(kind, message, where)

    def _tick_request(self, server: str, action: Any, params: dict[str, str]) -> tuple[Any, int | None, int | None]:
        link = self._links.get(server)
        if link is None or link.timed:
            try:
                return super()._tick_request(server, action, params)
            except CallFailed as failed:
                if failed.kind is not FaultKind.UNKNOWN_METHOD:
                    raise
                self._links[server].timed = False
        return self._request(server, "request_tick", action, params), None, None

    def _connect(self, link: _Link) -> Connection:
        where = str(link.address) if link.address else ""
        wait_s = link.retry_at - time.monotonic()
        if wait_s > 0:
            raise CallFailed(FaultKind.UNAVAILABLE, f"{link.failure} (not called again for {wait_s:.2f} s)", where)
        try:
            link.address = self.registry.resolve(link.name)
        except UnknownServer as exc:
            self._drop(link, f"unknown server '{link.name}'")
            raise CallFailed(FaultKind.UNKNOWN_SERVER, str(exc), where) from None
        except CarveError as exc:  # the registry file is malformed or the name service is down
            self._drop(link, exc.message)
            raise CallFailed(FaultKind.UNREACHABLE, exc.message, where) from None
        try:
            link.connection = Connection(link.service, link.address, self.timeout_s)
        except OSError as exc:
            message = f"cannot connect to {link.address}: {exc.strerror or exc}"
            self._drop(link, message)
            raise CallFailed(FaultKind.UNREACHABLE, message, str(link.address)) from None
        return link.connection

    def _drop(self, link: _Link, failure: str) -> None:
        if link.connection is not None:
            link.connection.close()
            link.connection = None
        link.failure = failure
        link.retry_at = time.monotonic() + self.retry_s


def _broken(exc: Exception) -> str:
    """What a transport error during a call means, in words."""
    if isinstance(exc, TTransportException) and exc.type == TTransportException.END_OF_FILE:
        return "the server closed the connection during the call"
    detail = exc.strerror if isinstance(exc, OSError) and exc.strerror else getattr(exc, "message", None) or exc
    return f"the connection broke during the call: {detail}"
