"""What Groot2 is told of the nodes' statuses, root tick by root tick.

carve publishes the statuses the nodes keep between root ticks: after tick k, exactly
the statuses of the run's trace at tick k (``statuses`` there holds the changes). The
status byte of an IDLE node also says what it was before it went back to IDLE (BT.CPP's
``IDLE_FROM_SUCCESS`` = 12 ...): the last status its own tick stored in that root tick
(a child of a Sequence that succeeded and was reset in the same tick: 12), else RUNNING
for a node halted in it, else the status it kept from the previous tick; a node that
stayed IDLE keeps its byte. A SKIPPED return is not stored (BT.CPP keeps the node IDLE).

The transitions are the trace's status changes: one per node whose kept status changed
in the tick, in uid order. What a node was only in the middle of a tick (a leaf
RUNNING, then SUCCESS in one tick, then reset) is not a transition, as it is not in the
trace; BT.CPP's publisher, which hears every ``setStatus``, records those too.
"""

from __future__ import annotations

from typing import Sequence

from carve.groot2.protocol import status_byte
from carve.runtime.status import IDLE, RUNNING, SKIPPED


class StatusBytes:
    """Every node's status byte and kept status (indexed by uid, 0 unused), updated after each root tick."""

    def __init__(self, nodes: int) -> None:
        self.kept = [IDLE] * (nodes + 1)
        self.bytes = bytearray(nodes + 1)

    def after_tick(self, status: Sequence[int], returned: Sequence[tuple[int, int]] = (),
                   halted: Sequence[int] = ()) -> list[tuple[int, int]]:
        """The statuses kept after a tick (``status``, indexed by uid), with what the tick
        did (an observing engine's ``returned`` and ``halted``); the changes, (uid, status)."""
        last: dict[int, int] = {}
        for uid, code in returned:
            if code != SKIPPED:
                last[uid] = code
        halted_now = set(halted)
        changes = []
        kept, out = self.kept, self.bytes
        for uid in range(1, len(kept)):
            now = status[uid]
            before = kept[uid]
            if now != IDLE:
                out[uid] = now
            else:
                previous = last.get(uid)
                if previous is None and uid in halted_now:
                    previous = RUNNING
                if previous is None and before != IDLE:
                    previous = before
                if previous is not None:
                    out[uid] = status_byte(IDLE, previous)
            if now != before:
                kept[uid] = now
                changes.append((uid, now))
        return changes
