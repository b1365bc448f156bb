"""What a root tick did, node by node: read from the executor's observing engine.

The executor ticks the tree with the real leaves on an observing
:class:`~carve.runtime.engine.Engine` (the monitors ask for one), so each root tick's
:class:`~carve.runtime.engine.TickResult` already says what the step function did
beyond the leaf events: every node's returns, the halts of RUNNING nodes, and which
nodes were ticked while IDLE (``started``). :class:`RecordingLeaves` sits between the
executor and the leaves and records, in order, each leaf call with its wall time and
copies of the blackboard as the call found and left it (a contract is about the entries at
the call, which the nodes before it in the tick may have written, as the engine has it);
:func:`observed_facts` puts the two together as the tick's :class:`TickFacts` (the
calls must be the result's leaf events, one for one, or :class:`FactsMismatch`).

The halt of the whole tree at the end of a run is not a root tick: :class:`Shadow`
replays its recorded halts on an observing engine of its own, from the state before it.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Callable, Mapping

from carve.model.ir import Tree
from carve.runtime.engine import Engine, TickResult
from carve.runtime.machine import HALTED, LeafContext, Leaves
from carve.runtime.state import TreeState, Value
from carve.runtime.status import IDLE, Status

_LETTER = {Status.SUCCESS: "S", Status.FAILURE: "F", Status.RUNNING: "R"}


class FactsMismatch(RuntimeError):
    """The recorded leaf calls are not the leaf events of the tick (or the engine did not observe)."""


@dataclass(frozen=True, slots=True)
class Answer:
    """One leaf call as the real leaves answered it: ``S F R`` for a tick, ``H`` for a halt."""

    uid: int
    outcome: str
    board: Mapping[str, Value]  # the blackboard (storage keys) when the call was made
    board_after: Mapping[str, Value]  # and when it returned
    seconds: float = 0.0  # wall time of the call [s]
    at_s: float = 0.0  # when the call was made, on the recording's clock [s]


@dataclass(frozen=True, slots=True)
class LeafCall:
    """One leaf call of a tick, and whether it started the leaf (found it IDLE)."""

    uid: int
    outcome: str  # S F R, or H (halted while RUNNING)
    started: bool  # ticked while IDLE
    seconds: float  # wall time of the real call [s]
    board: Mapping[str, Value]  # the blackboard (storage keys) when the call was made
    board_after: Mapping[str, Value]  # and when it returned
    at_s: float = 0.0  # when the real call was made, on the recording's clock [s]


@dataclass(frozen=True, slots=True)
class TickFacts:
    """One root tick (``tick`` from 1), or the halt of the whole tree after tick ``tick - 1``.

    ``returned`` holds every node's last return in the tick; ``ticked``, ``halted`` and
    ``started`` the nodes whose own tick ran, halted while RUNNING, ticked while IDLE;
    ``decided`` the nodes whose every return a pre-condition decided (returned, not ticked).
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
    decided: frozenset[int] = frozenset()
    skipped: frozenset[int] = frozenset()  # returned SKIPPED at least once in the tick

    @property
    def ticked(self) -> frozenset[int]:
        return frozenset(self.returned) - self.decided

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


class RecordingLeaves:
    """The executor's ``Leaves``: forwards to ``inner`` and records every call in order, with when
    it was made and its wall time, on ``clock`` [s], and copies of the blackboard before and after it.

    ``begin_tick``/``end_tick`` are passed on to ``inner`` when it has them.
    """

    def __init__(self, inner: Leaves, clock: Callable[[], float] = time.perf_counter) -> None:
        self.inner = inner
        self._clock = clock
        self._answers: list[Answer] = []
        self._begin: Callable[[], None] | None = getattr(inner, "begin_tick", None)
        self._end: Callable[[], None] | None = getattr(inner, "end_tick", None)

    def begin_tick(self) -> None:
        if self._begin is not None:
            self._begin()

    def end_tick(self) -> None:
        if self._end is not None:
            self._end()

    def tick(self, context: LeafContext) -> Status:
        board = dict(context.blackboard)
        start = self._clock()
        status = self.inner.tick(context)
        seconds = self._clock() - start
        letter = _LETTER.get(status)
        if letter is not None:  # anything else: the engine raises a TickError at the leaf
            self._answers.append(Answer(context.node.uid, letter, board, dict(context.blackboard), seconds, start))
        return status

    def halt(self, context: LeafContext) -> None:
        board = dict(context.blackboard)
        start = self._clock()
        self.inner.halt(context)
        self._answers.append(Answer(context.node.uid, "H", board, dict(context.blackboard), self._clock() - start,
                                    start))

    def take(self) -> list[Answer]:
        """The calls since the last ``take``, oldest first."""
        answers, self._answers = self._answers, []
        return answers


def observed_facts(tick: int, before: TreeState, after: TreeState, result: TickResult,
                   answers: list[Answer]) -> TickFacts:
    """Root tick ``tick`` from ``before`` (its clock set) to ``after``, as an observing engine saw it."""
    if not result.observed:
        raise FactsMismatch(f"tick {tick}: the executor's engine did not observe the nodes "
                            "(Executor(observe=True), or an observer with observes_nodes)")
    events = [event for events in result.raw_passes for event in events]
    if len(events) != len(answers):
        raise FactsMismatch(f"tick {tick}: {len(answers)} leaf calls were recorded for {len(events)} leaf events")
    calls: list[LeafCall] = []
    starts = iter(result.leaf_starts)
    for (uid, code), answer in zip(events, answers):
        outcome = _OUTCOMES[code]
        if answer.uid != uid or answer.outcome != outcome:
            raise FactsMismatch(f"tick {tick}: the leaf event {uid}:{outcome} was recorded as "
                                f"{answer.uid}:{answer.outcome}")
        calls.append(LeafCall(uid, outcome, code != HALTED and next(starts), answer.seconds, answer.board,
                              answer.board_after, answer.at_s))
    returned = dict(result.returned)
    passes = tuple(tuple((uid, _OUTCOMES[code]) for uid, code in events) for events in result.raw_passes)
    return TickFacts(tick, before.now_ms, int(result.status), before, after, tuple(calls), passes, returned,
                     frozenset(result.halted), frozenset(result.started), decided=frozenset(returned) - result.ticked,
                     skipped=result.skipped)


class _HaltReplay:
    """Leaves answering the recorded halts of a halt of the whole tree."""

    def __init__(self, answers: list[Answer]) -> None:
        self.answers = answers
        self.position = 0
        self.calls: list[LeafCall] = []

    def tick(self, context: LeafContext) -> Status:
        raise FactsMismatch(f"the halt of the tree ticks leaf {context.node.uid}")

    def halt(self, context: LeafContext) -> None:
        uid = context.node.uid
        if self.position >= len(self.answers):
            raise FactsMismatch(f"the replayed halt halts leaf {uid}, which the recorded halt did not")
        answer = self.answers[self.position]
        self.position += 1
        if answer.uid != uid or answer.outcome != "H":
            raise FactsMismatch(f"the replayed halt halts leaf {uid}; the recorded call was leaf {answer.uid} "
                                f"({answer.outcome})")
        self.calls.append(LeafCall(uid, "H", False, answer.seconds, answer.board, answer.board_after, answer.at_s))


class Shadow:
    """An observing engine of ``tree`` for what is not a root tick: initial states, and the halt of the tree."""

    def __init__(self, tree: Tree) -> None:
        self.tree = tree
        self.engine = Engine(tree, observe=True)

    def initial_state(self, entries: Mapping[str, Value]) -> TreeState:
        """The executor's initial state for these root-blackboard ``entries`` (names, not storage keys)."""
        return self.engine.initial_state({self.engine.storage_key(k): v for k, v in entries.items()})

    def halt(self, tick: int, before: TreeState, answers: list[Answer]) -> TickFacts:
        """Replay the halt of the whole tree that followed tick ``tick - 1``."""
        replay = _HaltReplay(answers)
        after, events = self.engine.halt_tree(before, replay)
        if replay.position != len(answers):
            raise FactsMismatch(f"the halt after tick {tick - 1} made calls the replay did not")
        passes = (tuple((event.uid, event.outcome) for event in events),) if events else ()
        halted = frozenset(call.uid for call in replay.calls)
        return TickFacts(tick, before.now_ms, IDLE, before, after, tuple(replay.calls), passes, {}, halted,
                         frozenset(), True)


_OUTCOMES = {int(Status.SUCCESS): "S", int(Status.FAILURE): "F", int(Status.RUNNING): "R", HALTED: "H"}
