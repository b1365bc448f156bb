"""What the Groot2 tests share: free port pairs, a client of the protocol, skips with a reason."""

from __future__ import annotations

import random
import socket
from typing import Any, Sequence

import pytest

from carve.groot2.protocol import ReplyHeader, RequestHeader, RequestType, is_error_reply


def needs_zmq() -> Any:
    """The zmq module, or the test is skipped (CI installs it with the test extra)."""
    return pytest.importorskip("zmq", reason="pyzmq is not installed: pip install '.[groot2]' (or '.[test]')")


def free_port_pair() -> int:
    """A port that is free, and the next one too (a publisher binds both)."""
    for _ in range(50):
        with socket.socket() as probe:
            probe.bind(("127.0.0.1", 0))
            port = int(probe.getsockname()[1])
        if port >= 65534:
            continue
        try:
            with socket.socket() as first, socket.socket() as second:
                first.bind(("0.0.0.0", port))
                second.bind(("0.0.0.0", port + 1))
        except OSError:
            continue
        return port
    raise RuntimeError("no two consecutive free ports")


class Client:
    """A Groot2 client of ours (a REQ socket), for what btview does not ask."""

    def __init__(self, port: int, timeout_ms: int = 5000) -> None:
        zmq = needs_zmq()
        self.context = zmq.Context()
        self.socket = self.context.socket(zmq.REQ)
        self.socket.setsockopt(zmq.LINGER, 0)
        self.socket.setsockopt(zmq.RCVTIMEO, timeout_ms)
        self.socket.connect(f"tcp://127.0.0.1:{port}")

    def request(self, kind: RequestType | int, *payload: bytes) -> list[bytes]:
        """The reply's frames after the header; the header must echo the request's."""
        header = RequestHeader(int(kind), random.getrandbits(32))
        reply = self.raw([header.encode(), *payload])
        assert not is_error_reply(reply), reply
        head = ReplyHeader.decode(reply[0])
        assert head.request == header
        return reply[1:]

    def raw(self, frames: Sequence[bytes]) -> list[bytes]:
        self.socket.send_multipart(list(frames))
        return [bytes(frame) for frame in self.socket.recv_multipart()]

    def close(self) -> None:
        self.socket.close(0)
        self.context.term()

    def __enter__(self) -> Client:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
