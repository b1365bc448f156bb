"""What the skill leaves record for the runtime monitors: faults and tick timings.

A :class:`SkillFault` is a skill call that did not give the leaf an answer (the leaf
then returns FAILURE for that tick); a :class:`TickTiming` is one answered tick with its
propagation times. Times are wall-clock ``time.time_ns()`` in [ns]: the client's for
``sent_ns``/``replied_ns``, the server's for ``received_ns``/``answered_ns``. On one
machine they are one clock; across machines, the one-way delays are only as good as
the clocks' synchronisation, while ``latency_s`` and ``server_s`` are always exact.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import NamedTuple

from carve.errors import SourceLocation


class FaultKind(enum.Enum):
    """Why a skill call gave no answer."""

    UNKNOWN_SERVER = "unknown server"  # the registry has no such name
    UNREACHABLE = "unreachable"  # no connection (nobody listens, host down, registry down)
    UNAVAILABLE = "unavailable"  # failed recently; not retried until retry_s has passed
    TIMEOUT = "timeout"  # no answer within timeout_s
    DISCONNECTED = "disconnected"  # the connection broke during the call (server killed)
    BAD_REPLY = "bad reply"  # the bytes were not a Thrift reply
    UNKNOWN_METHOD = "unknown method"  # the server does not implement the method
    SKILL_ERROR = "skill error"  # the skill answered SkillError: its code raised
    BAD_STATUS = "bad status"  # answered, but not RUNNING/SUCCESS/FAILURE (or HALTED to a halt)


@dataclass(frozen=True, slots=True)
class SkillFault:
    """A skill call of one leaf that failed; the leaf returned FAILURE for that tick.

    ``server`` is the name the leaf called ("/navigation_module"), ``address`` where it
    was looked for ("" when not resolved), ``call`` the method ("tick", "halt",
    "getData" when the target's blackboard properties could not be fetched),
    ``latency_s`` [s] from the call to the failure, ``at_ns`` [ns] the client's
    wall clock when it failed.
    """

    server: str
    address: str
    uid: int
    leaf: str
    location: SourceLocation
    call: str
    kind: FaultKind
    message: str
    latency_s: float
    at_ns: int

    def __str__(self) -> str:
        where = f" at {self.address}" if self.address else ""
        return (f"{self.location}: {self.leaf} (uid {self.uid}): {self.call} of {self.server}{where} failed "
                f"({self.kind.value}, after {self.latency_s * 1000:.1f} ms): {self.message}")


class TickTiming(NamedTuple):
    """One answered tick: sent -> received by the server -> answered -> reply received.

    ``received_ns``/``answered_ns`` are None for a server without ``request_tick_timed``.
    ``status`` is the ReturnStatus code answered. (A tuple: one is made per tick.)
    """

    server: str
    uid: int
    status: int
    sent_ns: int
    received_ns: int | None
    answered_ns: int | None
    replied_ns: int

    @property
    def latency_s(self) -> float:
        """The client's round trip in [s]."""
        return (self.replied_ns - self.sent_ns) / 1e9

    @property
    def server_s(self) -> float | None:
        """How long the server took to answer, in [s] (its own clock)."""
        if self.received_ns is None or self.answered_ns is None:
            return None
        return (self.answered_ns - self.received_ns) / 1e9
