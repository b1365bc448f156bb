"""The executor's root ticks replayed on carve's engine, each checked against the stream.

carve's monitors read what every node did in a tick (returned, ticked, started, halted,
skipped), which the stream shows only in part: a node whose status did not change left
no transition. So each observed step (:mod:`.steps`) is replayed as one root tick of
carve's own engine (BT.CPP 4.10's semantics, :mod:`carve.runtime.engine`) whose external
leaves answer from the stream (:class:`StreamLeaves`): a leaf's next recorded status
in the step, or, when it has none left, the status it has (a RUNNING leaf answering
RUNNING again, a condition its result again: BT.CPP records no change then). The
replay is kept only if it shows what the executor did (:meth:`Follower.tick`):

- every recorded answer of every leaf was asked for, in order, and no leaf was asked
  for an answer it cannot have given silently (an IDLE leaf must change status);
- the leaves halted are the ones whose stream goes from RUNNING to IDLE;
- after the tick every node keeps the status the stream leaves it in, and the root
  returned what the stream says.

Otherwise the step raises :class:`StreamMismatch`: the executor did something carve's
model of BT.CPP does not (a BT.CPP 4.8-4.10 difference, a timer that fired at another
tick), or the steps were cut wrong (ticks slower than half a period). Everything the
monitors read then comes from a tick that did happen, node for node; what no replay
can recover is said where it matters (``carve monitor``'s notes).
"""

from __future__ import annotations

from collections import deque
from typing import Sequence

from carve.groot2.protocol import Transition
from carve.model.ir import Tree
from carve.runtime.engine import Engine
from carve.runtime.executor import TickRecord
from carve.runtime.machine import LeafContext, LeafEvent, TickMode
from carve.runtime.monitoring.facts import RecordingLeaves
from carve.runtime.state import TreeState, Value
from carve.runtime.status import IDLE, RUNNING, Status

_NAMES = ("IDLE", "RUNNING", "SUCCESS", "FAILURE", "SKIPPED")


class StreamMismatch(Exception):
    """A step that carve's engine does not reproduce."""


def status_name(code: int) -> str:
    return _NAMES[code] if 0 <= code < len(_NAMES) else str(code)


class StreamLeaves:
    """The external leaves of a replayed step: their answers are the stream's (see the module's docstring)."""

    def __init__(self, tree: Tree, status: list[int]) -> None:
        self.tree = tree
        self.status = status  # the engine's working statuses, as the tick goes
        self.answers: dict[int, deque[tuple[int, float]]] = {}
        self.halts: set[int] = set()
        self.halted: list[int] = []
        self.now_s = 0.0  # when the last answer was recorded, [s] since recording started

    def load(self, answers: dict[int, deque[tuple[int, float]]], halts: set[int], now_s: float) -> None:
        self.answers, self.halts, self.halted, self.now_s = answers, halts, [], now_s

    def _where(self, uid: int) -> str:
        node = self.tree.node(uid)
        return f"{node.name} ({node.location})"

    def tick(self, context: LeafContext) -> Status:
        uid = context.node.uid
        queue = self.answers.get(uid)
        if queue:
            code, self.now_s = queue.popleft()
            return Status(code)
        current = self.status[uid]
        if current != IDLE:
            return Status(current)  # the same answer again: BT.CPP records no change
        raise StreamMismatch(f"carve's model ticks {self._where(uid)}, which was IDLE, and the executor's stream "
                             "has no answer of it")

    def halt(self, context: LeafContext) -> None:
        uid = context.node.uid
        if uid not in self.halts:
            raise StreamMismatch(f"carve's model halts {self._where(uid)}; in the executor it was not halted")
        self.halted.append(uid)


class Follower:
    """carve's engine following the executor's ticks of ``tree`` (see the module's docstring)."""

    def __init__(self, tree: Tree, mode: TickMode) -> None:
        self.tree = tree
        self.mode = mode
        self.engine = Engine(tree, observe=True, starts=True)
        self.state: TreeState = self.engine.initial_state()
        self.external = frozenset(node.uid for node in tree.nodes if node.external)
        self.leaves = StreamLeaves(tree, self.engine.machine.status)
        self.recording = RecordingLeaves(self.leaves, clock=lambda: self.leaves.now_s)
        self.kept: list[int] = [IDLE] * (len(tree.nodes) + 1)  # what the stream left each node in
        self.ticks = 0

    def _where(self, uid: int) -> str:
        node = self.tree.node(uid)
        return f"{node.name} ({node.location})"

    def _load(self, transitions: Sequence[Transition], default_s: float) -> tuple[list[int], set[int]]:
        """Loads the leaves' answers; the statuses the stream leaves, and the leaves it halts."""
        kept = list(self.kept)
        answers: dict[int, deque[tuple[int, float]]] = {}
        halts: set[int] = set()
        for transition in transitions:
            uid, status = transition.uid, transition.status
            if not 1 <= uid < len(kept) or status > 4:
                raise StreamMismatch(f"a transition of uid {uid} to status {status}: no such node or status in "
                                     "the tree")
            if uid in self.external:
                if status != IDLE:
                    answers.setdefault(uid, deque()).append((status, transition.time_us / 1e6))
                elif kept[uid] == RUNNING:
                    halts.add(uid)
            kept[uid] = status
        self.leaves.load(answers, halts, default_s)
        return kept, halts

    def tick(self, transitions: Sequence[Transition], now_s: float, time_ms: int) -> TickRecord:
        """The next root tick, whose transitions are ``transitions``. ``now_s``: when it was, [s]
        since recording started; ``time_ms``: the clock its timers read, [ms] since the first tick."""
        kept, halts = self._load(transitions, now_s)
        tick = self.ticks + 1
        try:
            state, result = self.engine.step(self.state.with_time(time_ms), self.recording, self.mode)
        except StreamMismatch:
            self.recording.take()
            raise
        except Exception as exc:  # a tick that BT.CPP ran and carve's engine refuses (a TickError...)
            self.recording.take()
            raise StreamMismatch(f"carve's engine cannot replay it: {exc}") from None
        try:
            self._check(kept, halts, state, result.status, transitions)
        except StreamMismatch:
            self.recording.take()
            raise
        self.state, self.kept, self.ticks = state, kept, tick
        return TickRecord(tick, time_ms, 0.0, result, state)

    def snapshot(self) -> tuple[TreeState, tuple[int, ...], int]:
        """What :meth:`restore` goes back to: a tick replayed, then undone (its answers taken apart)."""
        return self.state, tuple(self.kept), self.ticks

    def restore(self, snapshot: tuple[TreeState, tuple[int, ...], int]) -> None:
        self.state, kept, self.ticks = snapshot
        self.kept = list(kept)

    def _check(self, kept: list[int], halts: set[int], state: TreeState, root: Status,
               transitions: Sequence[Transition]) -> None:
        for uid, queue in sorted(self.leaves.answers.items()):
            if queue:
                code, at_s = queue[0]
                raise StreamMismatch(f"{self._where(uid)} answered {status_name(code)} at {at_s * 1000:.1f} ms "
                                     "in the executor; carve's model does not tick it there")
        missing = sorted(halts - set(self.leaves.halted))
        if missing:
            raise StreamMismatch(f"{self._where(missing[0])} was halted in the executor; carve's model does not "
                                 "halt it")
        for uid in range(1, len(kept)):
            if state.status[uid] != kept[uid]:
                raise StreamMismatch(f"after the tick {self._where(uid)} is {status_name(kept[uid])} in the "
                                     f"executor, {status_name(state.status[uid])} in carve's model")
        expected = self._root_result(transitions)
        if expected is not None and int(root) != expected:
            raise StreamMismatch(f"the root returned {status_name(expected)} in the executor, {root.name} in "
                                 "carve's model")

    def _root_result(self, transitions: Sequence[Transition]) -> int | None:
        """What the root returned by the stream: its last status that is not IDLE, else the one it kept."""
        root = self.tree.root.uid
        for transition in reversed(transitions):
            if transition.uid == root and transition.status != IDLE:
                return transition.status
        return self.kept[root] if self.kept[root] == RUNNING else None

    def halt(self, transitions: Sequence[Transition], now_s: float) -> tuple[LeafEvent, ...]:
        """The executor halted the whole tree (``Tree::haltTree``): replay it; every node must end IDLE."""
        kept, halts = self._load(transitions, now_s)
        if any(status != IDLE for status in kept[1:]):
            uid = next(u for u in range(1, len(kept)) if kept[u] != IDLE)
            raise StreamMismatch(f"the tree was halted, but {self._where(uid)} is {status_name(kept[uid])} after it")
        try:
            state, events = self.engine.halt_tree(self.state, self.recording)
        except StreamMismatch:
            self.recording.take()
            raise
        missing = sorted(halts - set(self.leaves.halted))
        if missing:
            self.recording.take()
            raise StreamMismatch(f"{self._where(missing[0])} was halted in the executor; carve's model does not "
                                 "halt it")
        self.state, self.kept = state, kept
        return events

    def observe_blackboard(self, entries: dict[str, Value]) -> None:
        """The executor's blackboard entries (storage keys) replace the model's where they differ."""
        current = dict(self.state.blackboard)
        changed = {key: value for key, value in entries.items()
                   if key not in current or not _same(current[key], value)}
        if changed:
            self.state = self.state.with_entries(changed)


def _same(mine: Value, theirs: Value) -> bool:
    """Equal as BT.CPP's JSON gives them: its scripts store ``true`` as 1, ``1`` may be 1.0."""
    if isinstance(mine, str) or isinstance(theirs, str):
        return mine == theirs
    return bool(mine == theirs)
