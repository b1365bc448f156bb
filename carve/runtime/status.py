"""Node statuses, numbered as in BehaviorTree.CPP's NodeStatus."""

from __future__ import annotations

import enum


class Status(enum.IntEnum):
    IDLE = 0
    RUNNING = 1
    SUCCESS = 2
    FAILURE = 3
    SKIPPED = 4

    @property
    def letter(self) -> str:
        """The one-letter code of the conformance traces (S, F, R; K for SKIPPED)."""
        return _LETTERS[self]

    @property
    def completed(self) -> bool:
        return self is Status.SUCCESS or self is Status.FAILURE


_LETTERS = {Status.IDLE: "I", Status.RUNNING: "R", Status.SUCCESS: "S", Status.FAILURE: "F", Status.SKIPPED: "K"}

# Plain ints for the hot path: IntEnum comparisons cost a lookup each.
IDLE, RUNNING, SUCCESS, FAILURE, SKIPPED = 0, 1, 2, 3, 4

_BY_NAME = {s.name: s for s in Status}


def parse_status(text: str) -> Status | None:
    """``"FAILURE"`` -> Status.FAILURE (BT.CPP's convertFromString<NodeStatus>)."""
    return _BY_NAME.get(text.strip().upper())
