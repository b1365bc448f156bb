"""The wire format of Groot2's monitoring protocol (BehaviorTree.CPP 4's ``Groot2Publisher``).

Every exchange is one ZeroMQ request-reply of several frames, on the publisher's REP
socket (its server port; it also binds port + 1, a PUB socket that only ever announces
reached breakpoints). Integers are little-endian, as BT.CPP copies them from memory.

- A **request** starts with a 6-byte header: protocol id (``2``), request type (one ASCII
  byte, :class:`RequestType`), a 32-bit request id the client picks. BLACKBOARD,
  TOGGLE_RECORDING and the hook requests carry a second frame.
- A **reply** starts with the request's header echoed (protocol set to 2) followed by the
  16-byte UUID of the tree, then the answer's frame(s). An **error reply** is the frames
  ``error`` and a message instead.
- **STATUS**: 3 bytes per node, its uid (``uint16``) and its status byte: the NodeStatus
  (0 IDLE, 1 RUNNING, 2 SUCCESS, 3 FAILURE, 4 SKIPPED), except that a node that went
  back to IDLE says what it was before: 10 + that status (12: IDLE after SUCCESS).
- **GET_TRANSITIONS**: 9 bytes per status change recorded since the last request: the
  microseconds since recording started (the low 6 bytes of a ``uint64``), the uid
  (``uint16``), the new status (the plain NodeStatus, 0 for IDLE).
- **TOGGLE_RECORDING** ``start`` answers the publisher's wall clock, microseconds since
  the epoch, as decimal text (the transitions count from it); ``stop`` answers nothing.
- **BLACKBOARD**: the second frame names blackboards, ``;``-separated; the answer is a
  MessagePack map from each known name to its entries (:mod:`carve.groot2.msgpack`).
"""

from __future__ import annotations

import enum
import struct
from dataclasses import dataclass
from typing import Iterable, Sequence

from carve.runtime.status import IDLE, SKIPPED

#: ``kProtocolID``: the first byte of every header.
PROTOCOL_ID = 2
#: A request header's size, and a reply header's (the tree's UUID follows the request's).
REQUEST_HEADER_SIZE = 6
UUID_SIZE = 16
REPLY_HEADER_SIZE = REQUEST_HEADER_SIZE + UUID_SIZE
#: An IDLE node's status byte is this plus the status it had before it went back to IDLE.
IDLE_FROM = 10
#: The first frame of an error reply.
ERROR = b"error"

_HEADER = struct.Struct("<BBI")  # protocol, type, request id
_STATUS = struct.Struct("<HB")  # uid, status byte
_TRANSITION = struct.Struct("<HB")  # after the 6 timestamp bytes: uid, status
TIMESTAMP_BYTES = 6
TRANSITION_SIZE = TIMESTAMP_BYTES + _TRANSITION.size
_TIMESTAMP_LIMIT = 1 << (8 * TIMESTAMP_BYTES)


class RequestType(enum.IntEnum):
    """What a request asks (``BT::Monitor::RequestType``): one ASCII byte each."""

    FULLTREE = ord("T")  # the tree's XML
    STATUS = ord("S")  # every node's status byte
    BLACKBOARD = ord("B")  # the named blackboards' entries
    HOOK_INSERT = ord("I")  # breakpoints and status substitutions...
    HOOK_REMOVE = ord("R")
    BREAKPOINT_REACHED = ord("N")  # (published on the PUB socket, never requested)
    BREAKPOINT_UNLOCK = ord("U")
    HOOKS_DUMP = ord("D")
    REMOVE_ALL_HOOKS = ord("A")  # ...Groot2 sends it before disconnecting
    DISABLE_ALL_HOOKS = ord("X")
    TOGGLE_RECORDING = ord("r")  # start or stop recording transitions
    GET_TRANSITIONS = ord("t")  # the transitions recorded since the last request


class ProtocolError(ValueError):
    """Bytes that do not follow the protocol."""


@dataclass(frozen=True, slots=True)
class RequestHeader:
    """The first frame of a request (6 bytes); ``type`` is a raw byte, not always a known :class:`RequestType`."""

    type: int
    request_id: int
    protocol: int = PROTOCOL_ID

    def encode(self) -> bytes:
        return _HEADER.pack(self.protocol, self.type, self.request_id)

    @staticmethod
    def decode(frame: bytes) -> RequestHeader:
        if len(frame) != REQUEST_HEADER_SIZE:
            raise ProtocolError(f"a request header has {REQUEST_HEADER_SIZE} bytes, not {len(frame)}")
        protocol, kind, request_id = _HEADER.unpack(frame)
        return RequestHeader(kind, request_id, protocol)

    @property
    def known_type(self) -> RequestType | None:
        try:
            return RequestType(self.type)
        except ValueError:
            return None


@dataclass(frozen=True, slots=True)
class ReplyHeader:
    """The first frame of a reply (22 bytes): the request's header, then the tree's UUID."""

    request: RequestHeader
    tree_uuid: bytes

    def encode(self) -> bytes:
        if len(self.tree_uuid) != UUID_SIZE:
            raise ProtocolError(f"a tree UUID has {UUID_SIZE} bytes, not {len(self.tree_uuid)}")
        echoed = RequestHeader(self.request.type, self.request.request_id, PROTOCOL_ID)
        return echoed.encode() + self.tree_uuid

    @staticmethod
    def decode(frame: bytes) -> ReplyHeader:
        if len(frame) != REPLY_HEADER_SIZE:
            raise ProtocolError(f"a reply header has {REPLY_HEADER_SIZE} bytes, not {len(frame)}")
        return ReplyHeader(RequestHeader.decode(frame[:REQUEST_HEADER_SIZE]), bytes(frame[REQUEST_HEADER_SIZE:]))


def error_reply(message: str) -> list[bytes]:
    """The frames of an error reply."""
    return [ERROR, message.encode("utf-8")]


def is_error_reply(frames: Sequence[bytes]) -> bool:
    return bool(frames) and frames[0] == ERROR


# --- status bytes ------------------------------------------------------------------------

def status_byte(status: int, before_idle: int | None = None) -> int:
    """The byte of a node's ``status``; an IDLE node that was ``before_idle`` before says so (10 + it)."""
    if status == IDLE and before_idle is not None and before_idle != IDLE:
        return IDLE_FROM + before_idle
    return status


def split_status_byte(byte: int) -> tuple[int, int | None]:
    """(status, the status before IDLE or None): the inverse of :func:`status_byte`."""
    if IDLE_FROM <= byte <= IDLE_FROM + SKIPPED:
        return IDLE, byte - IDLE_FROM
    if 0 <= byte <= SKIPPED:
        return byte, None
    raise ProtocolError(f"{byte} is not a status byte")


def encode_statuses(statuses: Iterable[tuple[int, int]]) -> bytes:
    """The STATUS answer: (uid, status byte) pairs, in the publisher's order."""
    return b"".join(_STATUS.pack(uid, byte) for uid, byte in statuses)


def decode_statuses(buffer: bytes) -> list[tuple[int, int]]:
    if len(buffer) % _STATUS.size:
        raise ProtocolError(f"a STATUS answer has 3 bytes per node; {len(buffer)} bytes is not that")
    return [(uid, byte) for uid, byte in _STATUS.iter_unpack(buffer)]


# --- transitions -------------------------------------------------------------------------

@dataclass(frozen=True, slots=True)
class Transition:
    """A status change: ``status`` (a plain NodeStatus) of node ``uid``, ``time_us`` after recording started."""

    time_us: int
    uid: int
    status: int


def encode_transitions(transitions: Iterable[Transition]) -> bytes:
    """The GET_TRANSITIONS answer (a timestamp past 6 bytes wraps, as BT.CPP's does)."""
    return b"".join((t.time_us % _TIMESTAMP_LIMIT).to_bytes(TIMESTAMP_BYTES, "little") +
                    _TRANSITION.pack(t.uid, t.status) for t in transitions)


def decode_transitions(buffer: bytes) -> list[Transition]:
    if len(buffer) % TRANSITION_SIZE:
        raise ProtocolError(f"a GET_TRANSITIONS answer has {TRANSITION_SIZE} bytes per transition; "
                            f"{len(buffer)} bytes is not that")
    out = []
    for offset in range(0, len(buffer), TRANSITION_SIZE):
        time_us = int.from_bytes(buffer[offset:offset + TIMESTAMP_BYTES], "little")
        uid, status = _TRANSITION.unpack_from(buffer, offset + TIMESTAMP_BYTES)
        out.append(Transition(time_us, uid, status))
    return out
