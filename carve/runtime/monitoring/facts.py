"""What a root tick did, node by node: recorded leaf answers, replayed on an observing engine.

The executor ticks the tree with the real leaves. :class:`RecordingLeaves` sits between
the two and records, in order, each leaf's answer (and the outputs it wrote) and each
halt, with its wall time. After the tick, :class:`Shadow` replays those answers on its
own observing :class:`~carve.runtime.engine.Engine` from the same state: the step
function is pure, so it goes through the very same states, and on the way it learns
what the executor's engine does not record: every node's returns, the halts of RUNNING
nodes, and which nodes were ticked while IDLE (``started``). The replayed state must
equal the executor's; if it does not, something was not deterministic and the shadow
says so (:class:`ShadowDiverged`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Callable, Mapping

from carve.model.ir import Node, Tree
from carve.runtime.engine import Engine, TickResult
from carve.runtime.machine import LeafContext, Leaves, TickMode
from carve.runtime.state import TreeState, Value
from carve.runtime.status import IDLE, Status

_LETTER = {Status.SUCCESS: "S", Status.FAILURE: "F", Status.RUNNING: "R"}
_STATUS = {"S": Status.SUCCESS, "F": Status.FAILURE, "R": Status.RUNNING}


class ShadowDiverged(RuntimeError):
    """The replayed tick did not reach the executor's state."""


@dataclass(frozen=True, slots=True)
class Answer:
    """One leaf call as the real leaves answered it: ``S F R`` for a tick, ``H`` for a halt."""

    uid: int
    outcome: str
    outputs: tuple[tuple[str, Value], ...] = ()  # ports the leaf wrote, in order
    seconds: float = 0.0  # wall time of the call [s]


@dataclass(frozen=True, slots=True)
class LeafCall:
    """One leaf call of a tick, with what the replay learnt: whether it started the leaf."""

    uid: int
    outcome: str  # S F R, or H (halted while RUNNING)
    started: bool  # ticked while IDLE
    seconds: float  # wall time of the real call [s]


@dataclass(frozen=True, slots=True)
class TickFacts:
    """One root tick (``tick`` from 1), or the halt of the whole tree after tick ``tick - 1``.

    ``returned`` holds every node's last return in the tick; ``ticked``, ``halted`` and
    ``started`` the nodes ticked, halted while RUNNING, ticked while IDLE.
    """

    tick: int
    time_ms: int
    root: int  # the status the root returned (IDLE for a halt of the tree)
    before: TreeState
    after: TreeState
    calls: tuple[LeafCall, ...]
    passes: tuple[tuple[tuple[int, str], ...], ...]  # per pass, (uid, outcome) of leaf events
    returned: Mapping[int, int]
    halted: frozenset[int]
    started: frozenset[int]
    is_halt: bool = False

    @property
    def ticked(self) -> frozenset[int]:
        return frozenset(self.returned)

    def status(self, uid: int) -> int:
        """``status(n)``: the last return in this tick, else RUNNING if it is RUNNING, else IDLE."""
        last = self.returned.get(uid)
        if last is not None:
            return last
        return int(Status.RUNNING) if self.after.status[uid] == Status.RUNNING else IDLE

    def running(self, uid: int) -> bool:
        return self.after.status[uid] == Status.RUNNING


def initial_facts(state: TreeState) -> TickFacts:
    """The facts of the state before the first tick: nothing ticked, root IDLE."""
    return TickFacts(0, state.now_ms, IDLE, state, state, (), (), {}, frozenset(), frozenset())


class _RecordingContext:
    """A leaf's context that also records the outputs the leaf writes."""

    __slots__ = ("_inner", "outputs")

    def __init__(self, inner: LeafContext) -> None:
        self._inner = inner
        self.outputs: list[tuple[str, Value]] = []

    @property
    def node(self) -> Node:
        return self._inner.node

    @property
    def now_ms(self) -> int:
        return self._inner.now_ms

    def get_input(self, port: str) -> Value | None:
        return self._inner.get_input(port)

    def set_output(self, port: str, value: Value) -> None:
        self._inner.set_output(port, value)
        self.outputs.append((port, value))


class RecordingLeaves:
    """The executor's ``Leaves``: forwards to ``inner`` and records every call in order.

    Only a leaf with a port bound to a blackboard entry can write one, so only such a
    leaf gets a context that records its outputs (the others cost one dict lookup).
    """

    def __init__(self, inner: Leaves, clock: Callable[[], float] = time.perf_counter) -> None:
        self.inner = inner
        self._clock = clock
        self._answers: list[Answer] = []
        self._writes: dict[int, bool] = {}  # uid -> the leaf has a port bound to an entry (it may write)

    def tick(self, context: LeafContext) -> Status:
        node = context.node
        writes = self._writes.get(node.uid)
        if writes is None:
            writes = self._writes[node.uid] = any(port.key is not None for port in node.ports)
        recording = _RecordingContext(context) if writes else None
        start = self._clock()
        status = self.inner.tick(recording if recording is not None else context)
        seconds = self._clock() - start
        letter = _LETTER.get(status)
        if letter is not None:  # anything else: the engine raises a TickError at the leaf
            outputs = tuple(recording.outputs) if recording is not None else ()
            self._answers.append(Answer(node.uid, letter, outputs, seconds))
        return status

    def halt(self, context: LeafContext) -> None:
        start = self._clock()
        self.inner.halt(context)
        self._answers.append(Answer(context.node.uid, "H", (), self._clock() - start))

    def take(self) -> list[Answer]:
        """The calls since the last ``take``, oldest first."""
        answers, self._answers = self._answers, []
        return answers


class _Replay:
    """Leaves answering recorded calls, noting whether each tick found its leaf IDLE."""

    def __init__(self, answers: list[Answer], status: list[int]) -> None:
        self.answers = answers
        self.position = 0
        self.status = status
        self.calls: list[LeafCall] = []

    def _next(self, uid: int, kind: str) -> Answer:
        if self.position >= len(self.answers):
            raise ShadowDiverged(f"the replay {kind}s leaf {uid}, which the recorded tick did not")
        answer = self.answers[self.position]
        self.position += 1
        if answer.uid != uid or (answer.outcome == "H") != (kind == "halt"):
            raise ShadowDiverged(f"the replay {kind}s leaf {uid}; the recorded call was leaf {answer.uid} "
                                 f"({answer.outcome})")
        return answer

    def tick(self, context: LeafContext) -> Status:
        uid = context.node.uid
        started = self.status[uid] == IDLE
        answer = self._next(uid, "tick")
        for port, value in answer.outputs:
            context.set_output(port, value)
        self.calls.append(LeafCall(uid, answer.outcome, started, answer.seconds))
        return _STATUS[answer.outcome]

    def halt(self, context: LeafContext) -> None:
        answer = self._next(context.node.uid, "halt")
        self.calls.append(LeafCall(answer.uid, "H", False, answer.seconds))


class Shadow:
    """An observing engine of ``tree`` that replays recorded ticks (see the module's docstring)."""

    def __init__(self, tree: Tree, mode: TickMode = TickMode.ONCE) -> None:
        self.tree = tree
        self.mode = mode
        self.engine = Engine(tree, observe=True)
        self._started: list[int] = []
        status = self.engine.machine.status
        started = self._started
        for runner in self.engine.runners:  # record the nodes ticked while IDLE
            inner = runner.execute

            def execute(inner: Callable[[], int] = inner, uid: int = runner.uid) -> int:
                if status[uid] == IDLE:
                    started.append(uid)
                return inner()

            runner.execute = execute

    def initial_state(self, entries: Mapping[str, Value]) -> TreeState:
        """The executor's initial state for these root-blackboard ``entries`` (names, not storage keys)."""
        return self.engine.initial_state({self.engine.storage_key(k): v for k, v in entries.items()})

    def step(self, tick: int, before: TreeState, answers: list[Answer], expected: TreeState) -> TickFacts:
        """Replay root tick ``tick`` from ``before`` (its clock already set); must reach ``expected``."""
        replay = _Replay(answers, self.engine.machine.status)
        self._started.clear()
        after, result = self.engine.step(before, replay, self.mode)
        self._check(replay, after, expected, f"tick {tick}")
        return self._facts(tick, before.now_ms, int(result.status), before, after, replay, result, False)

    def halt(self, tick: int, before: TreeState, answers: list[Answer]) -> TickFacts:
        """Replay the halt of the whole tree that followed tick ``tick - 1``."""
        replay = _Replay(answers, self.engine.machine.status)
        self._started.clear()
        after, events = self.engine.halt_tree(before, replay)
        if replay.position != len(answers):
            raise ShadowDiverged(f"the halt after tick {tick - 1} made calls the replay did not")
        passes = (tuple((event.uid, event.outcome) for event in events),) if events else ()
        halted = frozenset(call.uid for call in replay.calls)
        return TickFacts(tick, before.now_ms, IDLE, before, after, tuple(replay.calls), passes, {}, halted,
                         frozenset(), True)

    def _check(self, replay: _Replay, after: TreeState, expected: TreeState, what: str) -> None:
        if replay.position != len(replay.answers):
            raise ShadowDiverged(f"{what}: the replay made fewer leaf calls than the executor")
        if after != expected:
            raise ShadowDiverged(f"{what}: the replay reached another state than the executor")

    def _facts(self, tick: int, time_ms: int, root: int, before: TreeState, after: TreeState, replay: _Replay,
               result: TickResult, is_halt: bool) -> TickFacts:
        returned: dict[int, int] = {}
        for uid, status in result.returned:
            returned[uid] = status
        passes = tuple(tuple((uid, _OUTCOMES[code]) for uid, code in events) for events in result.raw_passes)
        return TickFacts(tick, time_ms, root, before, after, tuple(replay.calls), passes, returned,
                         frozenset(result.halted), frozenset(self._started), is_halt)


_OUTCOMES = {int(Status.SUCCESS): "S", int(Status.FAILURE): "F", int(Status.RUNNING): "R", -1: "H"}
