"""Thrift over TCP: a threaded server that never drops a connection over a handler's
exception, and the client connection the skill leaves use.

thriftpy2's own server drops the connection when a handler raises an undeclared
exception and cannot listen on port 0; :class:`ThriftServer` wraps every handler
method so that any exception is answered as the declared ``SkillError``, and binds
its socket before serving, so ``port=0`` gives a free port known at once.
"""

from __future__ import annotations

import logging
import socket
import threading
import time
from typing import Any, Callable, NamedTuple

from thriftpy2 import protocol as _protocol
from thriftpy2 import transport as _transport
from thriftpy2.thrift import TApplicationException, TClient, TProcessor
from thriftpy2.transport import TTransportException

from carve.skills.interface import SkillError

logger = logging.getLogger(__name__)

#: How often the accept loop looks whether the server was closed, in [s].
_ACCEPT_POLL_S = 0.1
#: How long ``close`` waits for all the serving threads together, in [s].
_CLOSE_JOIN_S = 1.0

# thriftpy2's transports and protocols are untyped (the Cython ones where available).
_TRANSPORTS: Any = _transport.TBufferedTransportFactory()
_PROTOCOLS: Any = getattr(_protocol, "TBinaryProtocolFactory")()
_TSocket: Any = _transport.TSocket


class Address(NamedTuple):
    """Where a server listens."""

    host: str
    port: int

    def __str__(self) -> str:
        return f"{self.host}:{self.port}"


class ThriftServer:
    """Serves ``handler`` as the Thrift ``service`` on ``host:port``, a thread per connection.

    ``port=0`` takes a free port; ``address`` is the one bound. ``start()`` serves in a
    background thread, ``serve_forever()`` in the calling one, until ``close()``.
    """

    def __init__(self, service: Any, handler: object, host: str = "127.0.0.1", port: int = 0,
                 name: str | None = None) -> None:
        self.name = name or type(handler).__name__
        self._processor = TProcessor(service, _Guarded(service, handler, self.name))
        self._listener = socket.create_server((host, port))
        self._listener.settimeout(_ACCEPT_POLL_S)
        self.address = Address(host, self._listener.getsockname()[1])
        self._closed = threading.Event()
        self._connections: dict[socket.socket, threading.Thread] = {}
        self._lock = threading.Lock()
        self._thread: threading.Thread | None = None

    def start(self) -> ThriftServer:
        self._thread = threading.Thread(target=self.serve_forever, name=f"serve {self.name}", daemon=True)
        self._thread.start()
        return self

    def serve_forever(self) -> None:
        while not self._closed.is_set():
            try:
                connection, _ = self._listener.accept()
            except TimeoutError:
                continue
            except OSError:  # the listener was closed
                break
            connection.settimeout(None)
            connection.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            thread = threading.Thread(target=self._serve_connection, args=(connection,),
                                      name=f"{self.name} connection", daemon=True)
            with self._lock:
                self._connections[connection] = thread
            thread.start()

    def _serve_connection(self, connection: socket.socket) -> None:
        transport = _TRANSPORTS.get_transport(_TSocket(sock=connection))
        protocol = _PROTOCOLS.get_protocol(transport)
        try:
            while not self._closed.is_set():
                self._processor.process(protocol, protocol)
        except (TTransportException, OSError):
            pass  # the client went away
        except Exception:  # an undecodable request: nothing sensible can be answered
            logger.warning("%s: dropping a connection after an undecodable request", self.name, exc_info=True)
        finally:
            with self._lock:
                self._connections.pop(connection, None)
            transport.close()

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
            if thread is not threading.current_thread():
                thread.join(max(0.0, deadline - time.monotonic()))

    def __enter__(self) -> ThriftServer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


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
    def call(*args: Any) -> Any:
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


class Connection:
    """An open client connection to ``address``; every socket operation bounded by ``timeout_s`` [s].

    Raises ``OSError`` (ConnectionRefusedError, TimeoutError...) when the server cannot
    be reached. After a timeout or any transport error the connection must be closed:
    thriftpy2 would otherwise read the late reply as the answer to the next call.
    """

    def __init__(self, service: Any, address: Address, timeout_s: float) -> None:
        self.address = address
        sock = socket.create_connection(address, timeout=timeout_s)  # thriftpy2's open() hides the reason
        sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self._transport = _TRANSPORTS.get_transport(_TSocket(sock=sock))
        self.client = TClient(service, _PROTOCOLS.get_protocol(self._transport))

    def close(self) -> None:
        self._transport.close()
