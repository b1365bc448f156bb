"""The executor: ticks the runtime core at a fixed period until the tree is done.

One loop drives one tree: wait for the tick to be due (simulated or wall clock), let the
world advance (a physics step, in lock-step with simulated time), tick the root through
the pure step function, and tell every observer (trace writer, monitors) what happened.
On the wall clock the ticks run on a grid of period boundaries; a boundary that passes
with no tick started is a missed period, skipped rather than caught up, so two ticks never
run back to back (at least half a period apart; see :mod:`carve.runtime.clock`). Missed
periods are charged to the tick that overran (``TickRecord.overran_periods``: it was still
running at the next boundary) or, when no tick did (the process was delayed while it
slept), to the tick that started late (``TickRecord.late_periods``).
A stop request (Ctrl-C, SIGTERM, SIGHUP, a monitor asking to halt) ends the loop after the
current tick, or while it waits for the next one (within 50 ms, and that tick is not run),
and halts the whole tree, so every RUNNING skill is told to stop; how long a halt may wait
for a skill's acknowledgement is the leaves' business (their ``timeout_s``). ``timeout``,
systemd, ``docker stop`` and CI cancellation stop a process with SIGTERM, a closed
terminal with SIGHUP: on the main thread, the executor takes those as it takes Ctrl-C.

On the wall clock, Python's cyclic garbage collector is kept off the ticks
(``quiet_gc``): a full collection of a long run's heap takes tens to hundreds of
milliseconds, many periods. Automatic collection is off during the run; what was
allocated since the last collection is collected between two ticks when the next one
is not due for a while, and what survives is frozen (``gc.freeze``), so no collection
ever walks the whole heap. Reference counting frees everything else as usual; cyclic
garbage made of objects that survived a tick is freed only after the run.

The tick is computed once: observers that need to know what every node did (the
runtime monitors) read it from the executor's own engine, which then observes
(``observe``, or an observer with a true ``observes_nodes``). Leaves with a
``begin_tick()`` and ``end_tick()`` (skill leaves, which keep their targets' blackboard
properties for one root tick) are told when each root tick starts and ends.
"""

from __future__ import annotations

import gc
import threading
import time
from dataclasses import dataclass, field
from typing import Callable, Protocol, Sequence

from carve.model.ir import Tree
from carve.runtime.clock import Clock, SimulatedClock, WallClock
from carve.runtime.engine import Engine, TickResult
from carve.runtime.machine import LeafEvent, Leaves, TickError, TickMode
from carve.runtime.state import TreeState, Value
from carve.runtime.status import Status
from carve.runtime.stop_signals import OnStopSignals


@dataclass(frozen=True, slots=True)
class TickRecord:
    """One executed root tick, as observers see it."""

    tick: int  # from 1
    time_ms: int  # the clock when the tick started, in [ms]
    wall_s: float  # wall time the tick took, in [s]
    result: TickResult
    state: TreeState  # the tree's state after the tick
    overran_periods: int = 0  # period boundaries this tick was still running at, skipped after it
    late_periods: int = 0  # periods skipped before this tick though no tick overran (the wait did)
    world_s: float = 0.0  # wall time of the world's step before the tick (advance_world), in [s]
    start_late_s: float = 0.0  # how long after its period boundary the tick started (wall clock), in [s]
    end_ms: int | None = None  # the clock when the tick ended, in [ms] (None: not read)

    @property
    def missed_periods(self) -> int:
        """The periods the wall clock skipped, charged to this tick (see carve.runtime.clock)."""
        return self.overran_periods + self.late_periods


class TickObserver(Protocol):
    """Told about each tick. Hooks run on the executor's thread, in order, after the
    tick; they must not tick or halt the tree (ask for it with ``executor.request_stop``).

    An observer whose ``observes_nodes`` attribute is true gets records of an observing
    engine (``record.result.returned``, ``halted``, ``started``, ``leaf_starts``)."""

    def on_tick(self, record: TickRecord) -> None: ...

    def on_halt(self, tick: int, events: tuple[LeafEvent, ...]) -> None: ...


@dataclass(frozen=True, slots=True)
class RunSummary:
    outcome: str  # SUCCESS, FAILURE, SKIPPED, or STOPPED / MAX_TICKS when it did not finish
    ticks: int
    simulated_s: float  # clock time at the end, in [s]
    wall_s: float
    missed_periods: int  # periods in which no tick started: a tick or a wait overran (wall clock only)
    reason: str = ""
    max_start_late_s: float = 0.0  # the latest a tick started after its period boundary (wall clock), in [s]


@dataclass
class Executor:
    """Runs ``tree`` with ``leaves`` every ``period_ms`` [ms] (default 100 ms = 10 Hz).

    ``advance_world(dt_s)`` is called before every tick but the first with the time
    since the previous tick, in [s]: the hook a simulator uses to stay in lock-step.
    ``initial_entries`` are root-blackboard entries set before the first tick.
    ``observe``: the engine records what every node did (see :class:`TickObserver`).
    ``quiet_gc``: the garbage collector runs between ticks only (see the module's
    docstring); None (default): on the wall clock.
    """

    tree: Tree
    leaves: Leaves
    period_ms: int = 100
    mode: TickMode | None = None  # None: the default of the tree's semantics
    clock: Clock = field(default_factory=SimulatedClock)
    observers: Sequence[TickObserver] = ()
    max_ticks: int | None = None
    advance_world: Callable[[float], None] | None = None
    initial_entries: dict[str, Value] = field(default_factory=dict)
    observe: bool = False
    quiet_gc: bool | None = None
    _stop: threading.Event = field(default_factory=threading.Event, init=False)
    _stop_reason: str = field(default="", init=False)

    def request_stop(self, reason: str = "stop requested") -> None:
        """Thread-safe: end the run after the current tick and halt the tree."""
        self._stop_reason = self._stop_reason or reason
        self._stop.set()

    def run(self) -> RunSummary:
        observe = self.observe or any(getattr(o, "observes_nodes", False) for o in self.observers)
        engine = Engine(self.tree, observe=observe, starts=observe)
        state = engine.initial_state({engine.storage_key(k): v for k, v in self.initial_entries.items()})
        begin_tick = getattr(self.leaves, "begin_tick", None)
        end_tick = getattr(self.leaves, "end_tick", None)
        if begin_tick is None or end_tick is None:
            begin_tick = end_tick = None
        start_s = time.perf_counter()
        missed = 0
        max_late_s = 0.0
        tick = 0
        outcome = "MAX_TICKS"
        quiet_gc = self.quiet_gc if self.quiet_gc is not None else isinstance(self.clock, WallClock)
        with _interrupts_request_stop(self), _QuietCollector(quiet_gc) as collector:
            while self.max_ticks is None or tick < self.max_ticks:
                if self._stop.is_set():
                    outcome = "STOPPED"
                    break
                late = self.clock.wait_for_tick(tick, self.period_ms, self._stop.is_set)
                if self._stop.is_set():  # asked while it waited: the tick is not run
                    missed += late
                    outcome = "STOPPED"
                    break
                world_start = time.perf_counter()
                start_late_s = self.clock.late_s(tick, self.period_ms) if isinstance(self.clock, WallClock) else 0.0
                max_late_s = max(max_late_s, start_late_s)
                if tick and self.advance_world is not None:
                    self.advance_world(self.period_ms / 1000)
                world_s = time.perf_counter() - world_start
                now_ms = self.clock.now_ms()
                tick_start = time.perf_counter()
                if begin_tick is not None:
                    begin_tick()
                try:
                    state, result = engine.step(state.with_time(now_ms), self.leaves, self.mode)
                except TickError:  # BT.CPP would throw (or hang): nothing the tick started keeps running
                    events = engine.halt_after_error(self.leaves)
                    for observer in self.observers:
                        observer.on_halt(tick, events)
                    raise
                finally:
                    if end_tick is not None:
                        end_tick()
                wall_s = time.perf_counter() - tick_start
                end_ms = self.clock.now_ms()
                overran = self.clock.tick_done(tick, self.period_ms)
                missed += late + overran
                tick += 1
                record = TickRecord(tick, now_ms, wall_s, result, state, overran, late, world_s, start_late_s,
                                    end_ms)
                for observer in self.observers:
                    observer.on_tick(record)
                if result.status is not Status.RUNNING:
                    outcome = result.status.name
                    break
                if collector.enabled and isinstance(self.clock, WallClock):
                    collector.between_ticks(self.clock.seconds_until(tick, self.period_ms))
            if outcome in ("STOPPED", "MAX_TICKS"):
                state, events = engine.halt_tree(state, self.leaves)
                for observer in self.observers:
                    observer.on_halt(tick, events)
        return RunSummary(outcome, tick, self.clock.now_ms() / 1000, time.perf_counter() - start_s, missed,
                          self._stop_reason, max_late_s)


class _QuietCollector:
    """While ``enabled``: no automatic garbage collection; young objects collected between ticks, survivors frozen."""

    #: A collection between ticks needs at least this much time before the next tick, in [s].
    SLACK_S = 0.002

    def __init__(self, enabled: bool) -> None:
        self.enabled = enabled
        self._was_enabled = False

    def __enter__(self) -> _QuietCollector:
        if self.enabled:
            self._was_enabled = gc.isenabled()
            gc.disable()
            gc.freeze()  # no collection here: the clock is already running
        return self

    def between_ticks(self, slack_s: float) -> None:
        """``slack_s`` [s] until the next tick is due: collect what the last ticks left, if there is time."""
        if slack_s > self.SLACK_S:
            gc.collect(0)
            gc.freeze()

    def __exit__(self, *exc: object) -> None:
        if self.enabled:
            gc.unfreeze()
            if self._was_enabled:
                gc.enable()


class _interrupts_request_stop(OnStopSignals):
    """While running on the main thread, Ctrl-C (SIGINT), SIGTERM and SIGHUP ask for a clean
    stop (:data:`~carve.runtime.stop_signals.STOP_SIGNALS`); a second one while the tree
    halts changes nothing (the halt is bounded by the leaves' timeouts)."""

    def __init__(self, executor: Executor) -> None:
        self._executor = executor

    def on_signal(self, reason: str) -> None:
        self._executor.request_stop(reason)
