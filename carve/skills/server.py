"""carve's Thrift server: bounded, authenticated when it has a secret, and it keeps accepting.

:class:`ThriftServer` serves a handler as a Thrift service over TCP, as
``carve.skills.transport``'s server did, and besides:

- every handler exception is answered as the declared ``SkillError`` (the connection
  stays), a method the handler lacks as Thrift's UNKNOWN_METHOD;
- it binds before serving, so ``port=0`` gives a free port known at once, and its
  ``address`` is one a client can reach: for a server bound to ``0.0.0.0`` this
  computer's address (or ``advertise``), never ``0.0.0.0``;
- at most ``max_connections`` connections at once, each served by its own thread (so
  at most that many threads); a connection beyond the limit is closed at once, and
  logged. A connection on which nothing comes for ``idle_timeout_s`` [s] is closed;
- an error of ``accept()`` (EMFILE when the process is out of file descriptors, ENOBUFS...)
  does not stop it: it logs, waits (0.05 s, doubling up to 1 s) and accepts again;
- with a secret (:mod:`carve.skills.auth`: the process's by default), a connection
  serves nothing before the client proved it knows it; without one it may only listen
  on a loopback address (a SecretError otherwise);
- a request whose client closed its connection before the request was served (it gave
  up waiting: the server was stopped, or slow) is dropped unserved: a stale tick must
  not start the robot again after the client halted it on another connection. A request
  that stops something is served all the same (:func:`stops`).

:class:`Connection` is the client side: a connection that does the handshake when the
process has a secret.
"""

from __future__ import annotations

import errno
import logging
import select
import socket
import threading
import time
from typing import Any, Callable, Literal

from thriftpy2 import protocol as _protocol
from thriftpy2 import transport as _transport
from thriftpy2.thrift import TApplicationException, TProcessor
from thriftpy2.transport import TTransportException

from carve.skills import auth
from carve.skills.interface import SkillError
from carve.skills.transport import Address

logger = logging.getLogger(__name__)

#: The most connections a server serves at once (one thread each).
MAX_CONNECTIONS = 64
#: A connection on which no request comes for this long is closed, in [s].
IDLE_TIMEOUT_S = 300.0
#: How often the accept loop looks whether the server was closed, in [s].
_ACCEPT_POLL_S = 0.1
#: How long ``close`` waits for all the serving threads together, in [s].
_CLOSE_JOIN_S = 1.0
#: The wait after a failed accept: the first, and the longest (it doubles), in [s].
_BACKOFF_FIRST_S, _BACKOFF_MAX_S = 0.05, 1.0
#: A repeated warning (refused connections, accept errors) is logged at most this often, in [s].
_WARN_EVERY_S = 10.0

# thriftpy2's transports and protocols are untyped (the Cython ones where available).
_TRANSPORTS: Any = _transport.TBufferedTransportFactory()
_PROTOCOLS: Any = getattr(_protocol, "TBinaryProtocolFactory")()
_TSocket: Any = _transport.TSocket

#: ``secret=PROCESS``: the process's secret (:func:`carve.skills.auth.process_secret`).
PROCESS: Literal["process"] = "process"
Secret = bytes | None | Literal["process"]


class _Warnings:
    """Warnings of one kind, logged at most every ``_WARN_EVERY_S`` with how many were not."""

    def __init__(self) -> None:
        self._last = -_WARN_EVERY_S
        self._quiet = 0
        self._lock = threading.Lock()

    def warn(self, message: str, *args: object) -> None:
        now = time.monotonic()
        with self._lock:
            if now - self._last < _WARN_EVERY_S:
                self._quiet += 1
                return
            quiet, self._quiet, self._last = self._quiet, 0, now
        logger.warning(message + (f" ({quiet} more like it not logged)" if quiet else ""), *args)


class ThriftServer:
    """Serves ``handler`` as the Thrift ``service`` on ``host:port`` (see the module).

    ``start()`` serves in a background thread, ``serve_forever()`` in the calling one,
    until ``close()``. ``refused``, ``accept_errors`` and ``timed_out`` count what
    happened; ``connections`` is how many are open.
    """

    def __init__(self, service: Any, handler: object, host: str = "127.0.0.1", port: int = 0,
                 name: str | None = None, *, secret: Secret = PROCESS, max_connections: int = MAX_CONNECTIONS,
                 idle_timeout_s: float = IDLE_TIMEOUT_S, handshake_timeout_s: float = auth.HANDSHAKE_TIMEOUT_S,
                 advertise: str | None = None) -> None:
        self.name = name or type(handler).__name__
        self.secret = auth.process_secret() if secret == PROCESS else secret
        assert not isinstance(self.secret, str)
        auth.check_binding(host, self.secret, self.name)
        if max_connections < 1:
            raise ValueError(f"max_connections must be at least 1, not {max_connections}")
        self.max_connections = max_connections
        self.idle_timeout_s = idle_timeout_s
        self.handshake_timeout_s = handshake_timeout_s
        self._processor = TProcessor(service, _Guarded(service, handler, self.name))
        family = socket.AF_INET6 if ":" in host else socket.AF_INET
        self._listener = socket.create_server((host.strip("[]"), port), family=family, backlog=128)
        self._listener.settimeout(_ACCEPT_POLL_S)
        self.bound = Address(host, self._listener.getsockname()[1])
        self.address = Address(auth.reachable_host(host, advertise), self.bound.port)
        self.refused = 0
        self.accept_errors = 0
        self.timed_out = 0
        self._closed = threading.Event()
        self._connections: dict[socket.socket, threading.Thread] = {}
        self._lock = threading.Lock()
        self._thread: threading.Thread | None = None
        self._full = _Warnings()
        self._failing = _Warnings()
        self._strangers = _Warnings()

    @property
    def connections(self) -> int:
        with self._lock:
            return len(self._connections)

    def start(self) -> ThriftServer:
        self._thread = threading.Thread(target=self.serve_forever, name=f"serve {self.name}", daemon=True)
        self._thread.start()
        return self

    def serve_forever(self) -> None:
        backoff_s = 0.0
        while not self._closed.is_set():
            try:
                connection, peer = self._listener.accept()
            except TimeoutError:
                continue
            except OSError as exc:
                if self._closed.is_set() or exc.errno in (errno.EBADF, errno.EINVAL, errno.ENOTSOCK):
                    break  # the listener was closed
                self.accept_errors += 1
                backoff_s = min(max(2 * backoff_s, _BACKOFF_FIRST_S), _BACKOFF_MAX_S)
                self._failing.warn("%s: accept failed (%s); accepting again in %.2f s", self.name,
                                   exc.strerror or exc, backoff_s)
                self._closed.wait(backoff_s)
                continue
            backoff_s = 0.0
            self._admit(connection, peer)

    def _admit(self, connection: socket.socket, peer: Any) -> None:
        with self._lock:
            full = len(self._connections) >= self.max_connections
            if not full:
                thread = threading.Thread(target=self._serve_connection, args=(connection, peer),
                                          name=f"{self.name} connection", daemon=True)
                self._connections[connection] = thread
        if full:
            self.refused += 1
            self._full.warn("%s: refused a connection from %s: %d connections are open, the most it serves",
                            self.name, _peer(peer), self.max_connections)
            _close(connection)
            return
        try:
            connection.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            thread.start()
        except (OSError, RuntimeError) as exc:  # no thread can be started: as if refused
            with self._lock:
                self._connections.pop(connection, None)
            self.refused += 1
            self._full.warn("%s: refused a connection from %s: %s", self.name, _peer(peer), exc)
            _close(connection)

    def _serve_connection(self, connection: socket.socket, peer: Any) -> None:
        transport = None
        try:
            connection.settimeout(self.idle_timeout_s if self.secret is None else self.handshake_timeout_s)
            refused = auth.server_handshake(connection, self.secret, self.name)
            if refused == auth.CLOSED_AT_ONCE:
                return
            if refused is not None:
                self._strangers.warn("%s: closed a connection from %s: %s", self.name, _peer(peer), refused)
                return
            connection.settimeout(self.idle_timeout_s)
            transport = _TRANSPORTS.get_transport(_TSocket(sock=connection))
            protocol = _PROTOCOLS.get_protocol(transport)
            _serving.connection = connection
            while not self._closed.is_set():
                self._processor.process(protocol, protocol)
        except TimeoutError:
            self.timed_out += 1
            logger.info("%s: closed the connection from %s: nothing came for %s s", self.name, _peer(peer),
                        self.idle_timeout_s if transport is not None or self.secret is None
                        else self.handshake_timeout_s)
        except (TTransportException, OSError):
            pass  # the client went away
        except Exception:  # an undecodable request: nothing sensible can be answered
            logger.warning("%s: dropping a connection after an undecodable request", self.name, exc_info=True)
        finally:
            with self._lock:
                self._connections.pop(connection, None)
            if transport is not None:
                transport.close()
            else:
                _close(connection)

    def close(self) -> None:
        """Stops accepting, closes every connection and waits (bounded) for the threads."""
        self._closed.set()
        self._listener.close()
        with self._lock:
            connections = dict(self._connections)
        for connection in connections:
            try:
                connection.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass
        deadline = time.monotonic() + _CLOSE_JOIN_S
        for thread in [*connections.values(), *([self._thread] if self._thread else [])]:
            if thread is not threading.current_thread() and thread.ident is not None:
                thread.join(max(0.0, deadline - time.monotonic()))

    def __enter__(self) -> ThriftServer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _peer(peer: Any) -> str:
    return f"{peer[0]}:{peer[1]}" if isinstance(peer, tuple) and len(peer) >= 2 else str(peer)


def _close(connection: socket.socket) -> None:
    try:
        connection.close()
    except OSError:
        pass


#: The connection the current thread serves (read by :func:`_guard`).
_serving = threading.local()


class ClientGone(TTransportException):
    """The client closed its connection before its request was served: nobody reads the answer."""


def stops(api: str) -> bool:
    """Whether the method ``api`` stops something (``request_halt``, ``request_terminate``, a
    name ending in ``_stop``): served even when its client is gone, as stopping is always safe."""
    return api in ("request_halt", "request_terminate") or api.endswith("_stop")


def _client_closed(connection: socket.socket | None) -> bool:
    """Whether the peer of ``connection`` closed it (its end of stream is there to read)."""
    if connection is None:
        return False
    try:
        readable, _, _ = select.select([connection], [], [], 0)
        return bool(readable) and connection.recv(1, socket.MSG_PEEK) == b""
    except (OSError, ValueError):
        return True


class _Guarded:
    """The handler's methods of ``service``, answering every exception as a SkillError.

    A method the handler lacks answers Thrift's UNKNOWN_METHOD, as a server built from
    an older interface would.
    """

    def __init__(self, service: Any, handler: object, name: str) -> None:
        for api in service.thrift_services:
            method = getattr(handler, api, None)
            setattr(self, api, _guard(api, method, name) if method is not None else _unknown(api, name))


def _guard(api: str, method: Callable[..., Any], name: str) -> Callable[..., Any]:
    stopping = stops(api)

    def call(*args: Any) -> Any:
        if not stopping and _client_closed(getattr(_serving, "connection", None)):
            logger.info("%s: dropped a %s request whose client had closed its connection", name, api)
            raise ClientGone(TTransportException.END_OF_FILE, f"the client of {api} is gone")
        try:
            return method(*args)
        except SkillError:
            raise
        except Exception as exc:
            logger.warning("%s.%s raised", name, api, exc_info=True)
            raise SkillError(f"{name}: {api} raised {type(exc).__name__}: {exc}") from None

    return call


def _unknown(api: str, name: str) -> Callable[..., Any]:
    def call(*args: Any) -> Any:
        raise TApplicationException(TApplicationException.UNKNOWN_METHOD, f"{name} does not implement {api}")

    return call
