"""Pure subtrees: answered once per world, then remembered.

A subtree is *pure* when every node in it is a control node or decorator that finishes
within the tick and resets itself when it does (Sequence, Fallback, their reactive
forms, Inverter, ForceSuccess/ForceFailure, AlwaysSuccess/AlwaysFailure, no scripts)
and every leaf is a condition whose contract answers by its ``returns`` alone (no
``requires``). Such a subtree never returns RUNNING, is found pristine (IDLE, initial
memory) whenever it is ticked, and what one tick of it does -- its status, the leaf
events, every node's return, the leaves' choice records -- is a function of the values
its conditions read. The binary-tree benchmark is one: 2,047 nodes of Fallbacks over
"counter equals i" conditions, walked up to the matching condition on every tick.

:class:`SubtreeMemo` wraps the runner at the top of a pure subtree. The first tick with
given read values runs the subtree and remembers what it appended to the machine's
records; later ticks with the same values append the same records without walking the
nodes. Whoever decides the leaves' answers must accept the remembered choices first
(``accept``): an exploration that records no single-option choice does, a replay does
when its recorded choices are the same; anything else walks the subtree as usual. A run
that leaves the subtree anything but pristine (a node type that keeps memory) is never
remembered.
"""

from __future__ import annotations

from typing import Callable, Hashable, Sequence

from carve.model.ir import Node
from carve.runtime.machine import Machine
from carve.runtime.nodes.base import Runner
from carve.runtime.nodes.decorators import ForceFailureRunner, ForceSuccessRunner, InverterRunner
from carve.runtime.nodes.leaves import AlwaysFailureRunner, AlwaysSuccessRunner, ExternalLeafRunner
from carve.runtime.nodes.sequences import (FallbackRunner, ReactiveFallbackRunner, ReactiveSequenceRunner,
                                           SequenceRunner)
from carve.runtime.status import IDLE
from carve.runtime.trace import LeafChoice

#: Runners of nodes that finish within the tick over children that do, and reset when they finish.
_PURE_CONTROLS = (SequenceRunner, FallbackRunner, ReactiveSequenceRunner, ReactiveFallbackRunner, InverterRunner,
                  ForceSuccessRunner, ForceFailureRunner, AlwaysSuccessRunner, AlwaysFailureRunner)

#: A subtree this small is not worth remembering (one condition already answers quickly).
MIN_NODES = 3

Label = tuple[Hashable, ...]
#: status, leaf events, node returns, starts, leaf starts, choice records and their labels
Entry = tuple[int, tuple[tuple[int, int], ...], tuple[tuple[int, int], ...], tuple[int, ...], tuple[bool, ...],
              tuple[LeafChoice, ...], tuple[Label, ...]]


def pure_subtrees(root: Runner, quick_reads: Callable[[Node], tuple[str, ...] | None]
                  ) -> list[tuple[Runner, list[Runner], tuple[str, ...]]]:
    """The maximal pure subtrees under ``root``: (top runner, the runners in it, the names its leaves read).

    ``quick_reads(leaf)`` is the names a leaf's answer is a function of, or None when
    the leaf is not a condition answering by its ``returns`` alone.
    """
    found: list[tuple[Runner, list[Runner], tuple[str, ...]]] = []

    def visit(runner: Runner) -> tuple[list[Runner], set[str]] | None:
        """The runners and reads of ``runner``'s subtree when it is pure; None otherwise."""
        parts = [visit(child) for child in runner.children]
        pure = all(part is not None for part in parts) and not runner.node.scripts
        reads: set[str] = set()
        if pure:
            if isinstance(runner, ExternalLeafRunner):
                leaf_reads = quick_reads(runner.node)
                pure = leaf_reads is not None
                reads.update(leaf_reads or ())
            else:
                pure = type(runner) in _PURE_CONTROLS
        if pure:
            runners = [runner]
            for part in parts:
                assert part is not None
                runners.extend(part[0])
                reads.update(part[1])
            return runners, reads
        for child, part in zip(runner.children, parts):
            if part is not None and len(part[0]) >= MIN_NODES:
                found.append((child, part[0], tuple(sorted(part[1]))))
        return None

    top = visit(root)
    if top is not None and len(top[0]) >= MIN_NODES:
        found.append((root, top[0], tuple(sorted(top[1]))))
    return found


class SubtreeMemo:
    """Wraps ``top``'s ``execute`` to answer from memory when ``reading()`` gives the values read.

    ``reading()`` returns the values the leaves read now, or None when the subtree must
    be walked (an unset name); the key also holds the top's status when ticked (an
    earlier pass may have left it done). ``records()`` is the list of leaf choice
    records the walk appends to; ``accept(labels)`` whether the decider of the leaves'
    answers takes the remembered choices (their labels, in order) as made.
    """

    def __init__(self, top: Runner, runners: Sequence[Runner], machine: Machine,
                 reading: Callable[[], Hashable | None], records: Callable[[], list[LeafChoice]],
                 accept: Callable[[tuple[Label, ...]], bool]) -> None:
        self.top = top
        self.machine = machine
        #: the subtree's nodes below the top, with the memory they start with
        self.initial = {runner.uid: runner.initial_memory() for runner in runners if runner is not top}
        self.reading = reading
        self.records = records
        self.accept = accept
        self.memo: dict[Hashable, Entry] = {}
        self.usable = True  # False once a walk left the subtree other than pristine
        self._walk = top.execute
        top.execute = self.execute

    def execute(self) -> int:
        values = self.reading() if self.usable else None
        if values is None:
            return self._walk()
        m = self.machine
        key = (m.status[self.top.uid], values)
        entry = self.memo.get(key)
        if entry is not None and self.accept(entry[6]):
            status, events, returned, started, leaf_starts, records, _ = entry
            m.events.extend(events)
            m.returned.extend(returned)
            m.started.extend(started)
            m.leaf_starts.extend(leaf_starts)
            self.records().extend(records)
            m.status[self.top.uid] = status
            return status
        marks = len(m.events), len(m.returned), len(m.started), len(m.leaf_starts), len(self.records())
        status = self._walk()
        if entry is None and self._pristine():
            records = tuple(self.records()[marks[4]:])
            self.memo[key] = (status, tuple(m.events[marks[0]:]), tuple(m.returned[marks[1]:]),
                              tuple(m.started[marks[2]:]), tuple(m.leaf_starts[marks[3]:]), records,
                              tuple(("leaf", r.uid, r.outcome, r.index) for r in records))
        elif entry is None:
            self.usable = False
        return status

    def _pristine(self) -> bool:
        status, memory = self.machine.status, self.machine.memory
        return all(status[uid] == IDLE and memory[uid] == start for uid, start in self.initial.items())
