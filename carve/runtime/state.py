"""The explicit state of a tree between root ticks: plain, hashable, comparable data."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Hashable, Mapping

Value = bool | int | float | str


@dataclass(frozen=True, slots=True)
class TreeState:
    """Everything a tree remembers between two root ticks.

    ``status`` and ``memory`` are indexed by node uid (index 0 is unused); ``memory``
    holds each node's own data (a sequence's child index, a counter, a timer's
    deadline), ``None`` for nodes without memory. ``blackboard`` lists the entries as
    sorted ``(storage key, value)`` pairs; a SubTree's private entries are stored under
    ``"<subtree uid>:<key>"``. ``now_ms`` is the time in [ms] the timers read;
    ``wake_up`` is BT.CPP's sticky wake-up signal.
    """

    status: tuple[int, ...]
    memory: tuple[Hashable, ...]
    blackboard: tuple[tuple[str, Value], ...]
    now_ms: int = 0
    wake_up: bool = False
    ticks: int = 0
    # Model checkers hash states millions of times; tuples do not cache their hash.
    _hash: int = field(default=0, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_hash", hash((self.status, self.memory, self.blackboard, self.now_ms,
                                                 self.wake_up, self.ticks)))

    def __hash__(self) -> int:
        return self._hash

    def __reduce__(self) -> tuple[type[TreeState], tuple[object, ...]]:
        # The cached hash is per process (string hashing is salted): rebuild on unpickle.
        return (TreeState, (self.status, self.memory, self.blackboard, self.now_ms, self.wake_up, self.ticks))

    def entry(self, key: str) -> Value | None:
        for name, value in self.blackboard:
            if name == key:
                return value
        return None

    def with_time(self, now_ms: int) -> TreeState:
        """The same state with the clock moved to ``now_ms`` [ms]."""
        return TreeState(self.status, self.memory, self.blackboard, now_ms, self.wake_up, self.ticks)

    def with_entries(self, entries: Mapping[str, Value]) -> TreeState:
        """The same state with these blackboard entries (storage keys) set."""
        merged = dict(self.blackboard)
        merged.update(entries)
        return TreeState(self.status, self.memory, tuple(sorted(merged.items())), self.now_ms, self.wake_up,
                         self.ticks)
