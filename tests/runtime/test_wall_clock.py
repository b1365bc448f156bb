"""Time accounting on the wall clock: the time is read again after every sleep, missed
periods are skipped (never caught up) and charged to the tick that overran, and a leaf's
wall-clock RUNNING bound counts from that leaf's own first tick.

Fake time where possible (a monotonic clock that moves only when slept on or when a
leaf says how long it took); one test on real time.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Mapping

from carve.model.properties_yaml import load_for_tree
from carve.model.xml_loader import load_tree_string
from carve.runtime.clock import WallClock
from carve.runtime.executor import Executor, RunSummary, TickRecord
from carve.runtime.machine import LeafContext, LeafEvent
from carve.runtime.monitoring.facts import RecordingLeaves
from carve.runtime.monitoring.run_monitor import MonitorSettings, RunMonitor
from carve.runtime.monitoring.verdicts import Violation
from carve.runtime.scripted import ScriptedLeaves, parse_script_text
from carve.runtime.status import Status
from carve.runtime.trace import TraceStep
from tests.runtime.test_monitors import CONTRACTS, SEED_WORLD, ActingLeaves, FakeWorld, _directory
from tests.runtime.trees import tree


class FakeTime:
    """A monotonic clock [s] that moves only when slept on or told to; ``oversleep[k]`` [s]
    is added to the k-th sleep (from 0), ``stall = (at_ms, s)`` to the first sleep that
    starts at ``at_ms`` or later: the process was not woken in time."""

    def __init__(self, oversleep: Mapping[int, float] | None = None,
                 stall: tuple[float, float] | None = None) -> None:
        self.now_s = 100.0
        self.slept: list[float] = []
        self.oversleep = dict(oversleep or {})
        self.stall = stall

    def monotonic(self) -> float:
        return self.now_s

    def sleep(self, seconds: float) -> None:
        extra = self.oversleep.get(len(self.slept), 0.0)
        if self.stall is not None and self.ms() >= self.stall[0]:
            extra, self.stall = extra + self.stall[1], None
        self.now_s += seconds + extra
        self.slept.append(round(seconds, 6))

    def ms(self) -> float:
        return round((self.now_s - 100.0) * 1000, 3)


class SlowLeaves:
    """Scripted leaves; ``took[(name, k)]`` [s]: the k-th call (from 1) of leaf ``name`` takes that long."""

    def __init__(self, inner: object, fake: FakeTime, took: Mapping[tuple[str, int], float]) -> None:
        self.inner = inner
        self.fake = fake
        self.took = took
        self.calls: dict[str, int] = {}
        self.at_ms: list[tuple[str, float]] = []  # (leaf, when it was ticked)

    def tick(self, context: LeafContext) -> Status:
        name = context.node.name
        self.calls[name] = self.calls.get(name, 0) + 1
        self.at_ms.append((name, self.fake.ms()))
        self.fake.now_s += self.took.get((name, self.calls[name]), 0.0)
        return self.inner.tick(context)  # type: ignore[attr-defined, no-any-return]

    def halt(self, context: LeafContext) -> None:
        self.inner.halt(context)  # type: ignore[attr-defined]


class Records:
    def __init__(self) -> None:
        self.records: list[TickRecord] = []

    def on_tick(self, record: TickRecord) -> None:
        self.records.append(record)

    def on_halt(self, tick: int, events: tuple[LeafEvent, ...]) -> None:
        pass


def _run(body: str, script: str, took: Mapping[tuple[str, int], float], period_ms: int = 100,
         stall: tuple[float, float] | None = None) -> tuple[list[TickRecord], RunSummary, FakeTime]:
    fake = FakeTime(stall=stall)
    records = Records()
    leaves = SlowLeaves(ScriptedLeaves(parse_script_text(script)), fake, took)
    summary = Executor(tree(body), leaves, period_ms, clock=WallClock(fake.monotonic, fake.sleep),
                       observers=[records]).run()
    return records.records, summary, fake


# --- the clock ------------------------------------------------------------------------------------

def test_the_clock_looks_at_the_time_again_after_it_sleeps_and_reports_a_tick_the_sleep_made_late() -> None:
    fake = FakeTime(oversleep={0: 0.027})  # the first sleep ends 27 ms late: 2.7 periods
    clock = WallClock(fake.monotonic, fake.sleep)
    assert clock.wait_for_tick(0, 10) == 0
    fake.now_s += 0.001
    assert clock.tick_done(0, 10) == 0  # tick 0 took 1 ms: it did not overran
    # due at 10 ms, woken at 37: the boundaries at 10, 20 and 30 ms passed (30 is 7 ms ago,
    # more than half a period): tick 1 waits for the one at 40 instead of running late
    assert clock.wait_for_tick(1, 10) == 3
    assert fake.slept == [0.009, 0.003] and clock.now_ms() == 40


def test_a_tick_that_overran_is_charged_the_periods_it_ran_past_and_the_next_waits_for_a_boundary() -> None:
    fake = FakeTime()
    clock = WallClock(fake.monotonic, fake.sleep)
    clock.wait_for_tick(0, 10)
    fake.now_s += 0.026  # tick 0 ran past the boundaries at 10 and 20 ms
    assert clock.tick_done(0, 10) == 2
    assert clock.wait_for_tick(1, 10) == 0  # charged already: not counted again
    assert fake.slept == [0.004] and clock.now_ms() == 30  # on the grid, not at 26 ms
    fake.now_s += 0.001
    assert clock.tick_done(1, 10) == 0 and clock.wait_for_tick(2, 10) == 0 and clock.now_ms() == 40


def test_a_tick_less_than_half_a_period_late_runs_at_once_later_ones_skip_to_the_next_boundary() -> None:
    fake = FakeTime()
    clock = WallClock(fake.monotonic, fake.sleep)
    clock.wait_for_tick(0, 10)
    fake.now_s += 0.014  # 4 ms past the boundary of tick 1: its own boundary still
    assert clock.tick_done(0, 10) == 0 and clock.wait_for_tick(1, 10) == 0
    assert fake.slept == [] and clock.now_ms() == 14 and round(clock.late_s(1, 10), 6) == 0.004
    fake.now_s += 0.012  # 26 ms: 6 ms past the boundary of tick 2, nearer to the next one
    assert clock.tick_done(1, 10) == 1 and clock.wait_for_tick(2, 10) == 0
    assert fake.slept == [0.004] and clock.now_ms() == 30


def test_a_tolerance_of_zero_is_the_strict_next_boundary_after_now() -> None:
    fake = FakeTime()
    clock = WallClock(fake.monotonic, fake.sleep, tolerance=0.0)
    clock.wait_for_tick(0, 10)
    fake.now_s += 0.0101  # 0.1 ms past the boundary of tick 1
    assert clock.tick_done(0, 10) == 1 and clock.wait_for_tick(1, 10) == 0 and clock.now_ms() == 20


# --- the executor on that clock -------------------------------------------------------------------

def test_the_periods_a_slow_tick_misses_are_charged_to_it_and_the_ticks_after_it_keep_the_grid() -> None:
    records, summary, _ = _run('<A name="go"/>', "go: R*5, S", {("go", 2): 0.26})
    # tick 2 (due at 100 ms) takes 260 ms: the boundaries at 200 and 300 ms pass with no tick
    assert [(r.tick, r.time_ms, r.overran_periods, r.late_periods) for r in records] == [
        (1, 0, 0, 0), (2, 100, 2, 0), (3, 400, 0, 0), (4, 500, 0, 0), (5, 600, 0, 0), (6, 700, 0, 0)]
    assert summary.missed_periods == 2 and records[1].missed_periods == 2


def test_a_delay_during_the_sleep_is_charged_to_the_tick_it_made_late_and_no_tick_runs_back_to_back() -> None:
    # the sleep before tick 3 ends 260 ms late (the process was stopped, or not scheduled)
    records, summary, _ = _run('<A name="go"/>', "go: R*5, S", {}, stall=(150.0, 0.26))
    assert [(r.tick, r.time_ms, r.overran_periods, r.late_periods) for r in records] == [
        (1, 0, 0, 0), (2, 100, 0, 0), (3, 500, 0, 3), (4, 600, 0, 0), (5, 700, 0, 0), (6, 800, 0, 0)]
    starts = [r.time_ms for r in records]
    assert min(b - a for a, b in zip(starts, starts[1:])) == 100  # never back to back
    assert summary.missed_periods == 3


def test_the_period_monitor_blames_the_tick_that_overran_and_says_how_long_it_took() -> None:
    fake = FakeTime()
    body = '<A name="go"/>'
    leaves = RecordingLeaves(SlowLeaves(ScriptedLeaves(parse_script_text("go: R*3, S")), fake, {("go", 2): 0.26}),
                             fake.monotonic)
    events: list[Violation] = []
    monitor = RunMonitor(tree(body), None, (), leaves, None, None, MonitorSettings(100, wall_clock=True),
                         on_violation=events.extend)
    monitor.start()
    Executor(tree(body), leaves, 100, clock=WallClock(fake.monotonic, fake.sleep), observers=[monitor]).run()
    assert [(e.monitor, e.tick) for e in events] == [("period", 2)]
    assert events[0].detail == ("tick 2 overran its period of 100 ms (it ran from 100 to 360 ms): 2 periods "
                                "skipped, no tick in them")


# --- a leaf's wall-clock RUNNING bound ------------------------------------------------------------

def _monitored(tmp_path: Path, body: str, script: str, took: Mapping[tuple[str, int], float],
               effects: Mapping[tuple[str, str], Mapping[str, object]], contracts: str = CONTRACTS,
               stall: tuple[float, float] | None = None) -> tuple[list[TraceStep], list[Violation], SlowLeaves]:
    """A run of ``body`` against the seed contracts (or ``contracts``) on fake wall time, every monitor on."""
    xml = load_tree_string(f'<root BTCPP_format="4"><BehaviorTree ID="Main">{body}</BehaviorTree></root>',
                           "mission.xml")
    (tmp_path / "mission.contracts.yaml").write_text(contracts)
    (tmp_path / "mission.yaml").write_text("contracts: [mission.contracts.yaml]\nproperties: []\n")
    with _directory(tmp_path):
        bound, props = load_for_tree("mission.yaml", xml)
    fake = FakeTime(stall=stall)
    world = FakeWorld(SEED_WORLD)
    slow = SlowLeaves(ActingLeaves(script, world, effects), fake, took)  # type: ignore[arg-type]
    leaves = RecordingLeaves(slow, fake.monotonic)
    events: list[Violation] = []
    monitor = RunMonitor(xml, bound, props.properties, leaves, None, world, MonitorSettings(100, wall_clock=True),
                         on_violation=events.extend)
    monitor.start()
    Executor(xml, leaves, 100, clock=WallClock(fake.monotonic, fake.sleep), observers=[monitor], max_ticks=10,
             advance_world=lambda dt_s: monitor.before_tick()).run()
    return list(monitor.steps), events, slow


def test_a_leaf_ticked_late_in_a_slow_tick_is_not_blamed_for_the_leaf_that_made_the_tick_slow(
        tmp_path: Path) -> None:
    # the condition takes 260 ms in tick 1, so the search (at most 3 RUNNING answers, 300 ms
    # on the wall clock) starts 260 ms into the tick; it answers RUNNING at 260, 300 and 400 ms
    # (the boundaries at 100 and 200 ms are skipped); counted from the tick's start, the third
    # answer would be 400 ms after it started
    body = ('<ReactiveSequence><CheckCondition name="found" target="bottle" flag="found" serverPort="/blackboard"/>'
            '<FindObject name="find" target="bottle"/></ReactiveSequence>')
    steps, events, slow = _monitored(tmp_path, body, "found: S *\nfind: R*3, S", {("found", 1): 0.26},
                                     {("find", "S"): {"bottle_visible": True}})
    assert [at for name, at in slow.at_ms if name == "find"] == [260.0, 300.0, 400.0, 500.0]
    assert [(e.monitor, e.tick) for e in events] == [("period", 1)]  # tick 1 overran, nothing else
    record = steps[-1].monitor("contract:find")
    assert record is not None and record.state == "satisfied" and steps[-1].root == "SUCCESS"


def test_a_leaf_still_running_past_its_wall_clock_bound_is_caught_counting_from_its_first_tick(
        tmp_path: Path) -> None:
    # the search's second tick takes 240 ms: at its third it has run 340 ms of its 300
    steps, events, slow = _monitored(tmp_path, '<FindObject name="find" target="bottle"/>', "find: R*3, S",
                                     {("find", 2): 0.24}, {("find", "S"): {"bottle_visible": True}})
    assert [at for name, at in slow.at_ms if name == "find"][:3] == [0.0, 100.0, 340.0]
    contract = [e for e in events if e.monitor == "contract:find"]
    assert [(e.tick, e.detail) for e in contract] == [
        (3, "find is still RUNNING 0.340 s after its first tick; its contract allows 3 periods (0.300 s)")]


def test_a_leaf_ticked_more_often_than_once_a_period_but_on_time_is_not_blamed_the_period_monitor_says_why(
        tmp_path: Path) -> None:
    # the condition takes 97 ms in tick 1, so the search starts 97 ms into it and its second
    # tick comes 3 ms later (tick 2 is on time): its 4th RUNNING answer, one more than its
    # contract's 3, comes 203 ms after its first tick, within the 300 ms it may run
    body = ('<ReactiveSequence><CheckCondition name="found" target="bottle" flag="found" serverPort="/blackboard"/>'
            '<FindObject name="find" target="bottle"/></ReactiveSequence>')
    steps, events, slow = _monitored(tmp_path, body, "found: S *\nfind: R*4, S", {("found", 1): 0.097},
                                     {("find", "S"): {"bottle_visible": True}})
    assert [at for name, at in slow.at_ms if name == "find"] == [97.0, 100.0, 200.0, 300.0, 400.0]
    assert [(e.monitor, e.tick, e.node) for e in events] == [("period", 4, "find")]
    assert events[0].detail == ("find answered RUNNING 4 times in a row, more than the 3 its contract allows, within "
                                "0.203 s of its first tick (3 periods are 0.300 s): the executor did not tick it once "
                                "a period (the skill kept its contract in time), so this run left the model that "
                                "proofs assume")
    record = steps[-1].monitor("contract:find")
    assert record is not None and record.state == "satisfied" and steps[-1].root == "SUCCESS"


#: A skill that takes at least two ticks (and at most four).
WARMING = """world: {warm: {type: bool, initial: false}}
contracts:
  Warm: {kind: action, running: {min_ticks: 2, max_ticks: 4}, outcomes: [{status: SUCCESS, effects: {warm: true}}]}
"""


def test_a_leaf_that_answers_in_fewer_ticks_because_periods_were_missed_is_not_blamed_one_that_is_quick_is(
        tmp_path: Path) -> None:
    # the sleep before tick 2 ends 260 ms late: the heater's second tick comes 400 ms after
    # its first, so its one RUNNING answer spans more than the two periods it needs
    _, events, slow = _monitored(tmp_path, '<Warm name="heat"/>', "heat: R, S", {}, {("heat", "S"): {"warm": True}},
                                 contracts=WARMING, stall=(50.0, 0.26))
    assert [at for name, at in slow.at_ms if name == "heat"] == [0.0, 400.0]
    assert [(e.monitor, e.tick) for e in events] == [("period", 2), ("period", 2)]
    assert events[0].detail.startswith("heat answered SUCCESS after 1 RUNNING answer, fewer than the 2 its contract "
                                       "needs, 0.400 s after its first tick: the executor did not tick it")
    # on time, the same answers are the skill's own
    _, events, _ = _monitored(tmp_path, '<Warm name="heat"/>', "heat: R, S", {}, {("heat", "S"): {"warm": True}},
                              contracts=WARMING)
    assert [(e.monitor, e.tick, e.detail) for e in events] == [
        ("contract:heat", 2, "heat answered SUCCESS after 1 RUNNING answer; its contract needs at least 2")]


def test_a_stop_asked_while_the_clock_waits_ends_the_wait_and_no_further_tick_runs() -> None:
    fake = FakeTime()
    executor: Executor

    class StopWhileWaiting:
        def __init__(self) -> None:
            self.ticks = 0

        def tick(self, context: LeafContext) -> Status:
            self.ticks += 1
            return Status.RUNNING

        def halt(self, context: LeafContext) -> None:
            pass

    def sleep(seconds: float) -> None:
        fake.sleep(seconds)
        if fake.ms() >= 50:  # a signal 50 ms into the wait for tick 2 (due at 1000 ms)
            executor.request_stop("terminated (SIGTERM)")

    leaves = StopWhileWaiting()
    executor = Executor(tree('<A name="go"/>'), leaves, 1000, clock=WallClock(fake.monotonic, sleep), max_ticks=5)
    summary = executor.run()
    assert (summary.outcome, summary.ticks, leaves.ticks, summary.reason) == ("STOPPED", 1, 1, "terminated (SIGTERM)")
    assert fake.ms() == 50  # not at 1000 ms, when tick 2 was due


# --- real time ------------------------------------------------------------------------------------

def test_on_real_time_a_tick_that_overran_is_charged_its_periods_and_the_next_starts_on_the_grid() -> None:
    class Slow:
        def __init__(self) -> None:
            self.inner = ScriptedLeaves(parse_script_text("go: R*5, S"))
            self.calls = 0

        def tick(self, context: LeafContext) -> Status:
            self.calls += 1
            if self.calls == 2:
                time.sleep(0.110)  # tick 2 (due at 40 ms) runs to 150 ms: past the boundaries at 80 and 120
            return self.inner.tick(context)

        def halt(self, context: LeafContext) -> None:
            self.inner.halt(context)

    records = Records()
    summary = Executor(tree('<A name="go"/>'), Slow(), 40, clock=WallClock(), observers=[records]).run()
    assert [r.overran_periods for r in records.records] == [0, 2, 0, 0, 0, 0], records.records
    starts = [r.time_ms for r in records.records]
    assert 160 <= starts[2] < 160 + 20, starts  # at the boundary after the overrun, not at once
    assert all(b - a >= 20 for a, b in zip(starts, starts[1:])), starts  # never closer than half a period
    assert summary.missed_periods == 2 + sum(r.late_periods for r in records.records)
