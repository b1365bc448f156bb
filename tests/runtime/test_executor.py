"""The executor: fixed-period ticking, lock-step world, clean stops that halt skills."""

from __future__ import annotations

import threading

import pytest

from carve.runtime.clock import WallClock
from carve.runtime.executor import Executor, TickRecord
from carve.runtime.machine import EndlessTick, LeafEvent
from carve.runtime.scripted import ScriptedLeaves, parse_script_text
from tests.runtime.trees import tree


class Recorder:
    def __init__(self) -> None:
        self.lines: list[str] = []
        self.halts: list[str] = []

    def on_tick(self, record: TickRecord) -> None:
        self.lines.append(f"{record.tick}@{record.time_ms} {record.result.status.name} "
                          + " ".join(str(e) for e in record.result.events))

    def on_halt(self, tick: int, events: tuple[LeafEvent, ...]) -> None:
        self.halts.append(" ".join(str(e) for e in events))


def test_executor_ticks_until_the_root_completes_on_simulated_time() -> None:
    recorder = Recorder()
    body = '<Sequence><A name="go"/><A name="grasp"/></Sequence>'
    summary = Executor(tree(body), ScriptedLeaves(parse_script_text("go: R, R, S\ngrasp: S")),
                       observers=[recorder]).run()
    assert recorder.lines == ["1@0 RUNNING go:R", "2@100 RUNNING go:R", "3@200 SUCCESS go:S grasp:S"]
    assert (summary.outcome, summary.ticks, summary.simulated_s, summary.missed_periods) == ("SUCCESS", 3, 0.2, 0)


def test_executor_advances_the_world_by_one_period_before_each_later_tick() -> None:
    steps: list[float] = []
    Executor(tree('<A name="go"/>'), ScriptedLeaves(parse_script_text("go: R, R, S")), period_ms=50,
             advance_world=steps.append).run()
    assert steps == [0.05, 0.05]


def test_reaching_max_ticks_halts_the_running_skills() -> None:
    recorder = Recorder()
    summary = Executor(tree('<A name="go"/>'), ScriptedLeaves(parse_script_text("go: R")), max_ticks=3,
                       observers=[recorder]).run()
    assert summary.outcome == "MAX_TICKS" and recorder.halts == ["go:H"]


def test_a_stop_request_ends_the_run_after_the_current_tick_and_halts_the_tree() -> None:
    recorder = Recorder()

    class StopAtTwo(Recorder):
        def on_tick(self, record: TickRecord) -> None:
            if record.tick == 2:
                executor.request_stop("monitor asked to halt")

    executor = Executor(tree('<A name="go"/>'), ScriptedLeaves(parse_script_text("go: R")),
                        observers=[recorder, StopAtTwo()])
    summary = executor.run()
    assert (summary.outcome, summary.ticks, summary.reason) == ("STOPPED", 2, "monitor asked to halt")
    assert recorder.halts == ["go:H"]


def test_the_wall_clock_holds_the_tick_period() -> None:
    summary = Executor(tree('<A name="go"/>'), ScriptedLeaves(parse_script_text("go: R*5, S")), period_ms=20,
                       clock=WallClock()).run()
    assert summary.ticks == 6 and summary.missed_periods == 0 and 0.09 <= summary.wall_s < 0.5


def test_the_same_run_twice_gives_the_same_ticks() -> None:
    def run() -> list[str]:
        recorder = Recorder()
        body = '<ReactiveSequence><C name="ok"/><Timeout msec="300"><A name="go"/></Timeout></ReactiveSequence>'
        Executor(tree(body), ScriptedLeaves(parse_script_text("ok: S\ngo: R")), observers=[recorder],
                 max_ticks=6).run()
        return recorder.lines

    assert run() == run() == ["1@0 RUNNING ok:S go:R", "2@100 RUNNING ok:S go:R", "3@200 RUNNING ok:S go:R",
                              "4@300 FAILURE go:H ok:S"]


def test_executor_can_run_off_the_main_thread() -> None:
    result: list[str] = []
    thread = threading.Thread(target=lambda: result.append(
        Executor(tree('<A name="go"/>'), ScriptedLeaves(parse_script_text("go: S"))).run().outcome))
    thread.start()
    thread.join(5)
    assert result == ["SUCCESS"]


def test_on_the_wall_clock_the_garbage_collector_runs_between_ticks_only_and_is_back_after_the_run() -> None:
    import gc

    class During(Recorder):
        enabled: list[bool] = []

        def on_tick(self, record: TickRecord) -> None:
            self.enabled.append(gc.isenabled())

    assert gc.isenabled()
    wall, simulated = During(), During()
    wall.enabled, simulated.enabled = [], []
    Executor(tree('<A name="go"/>'), ScriptedLeaves(parse_script_text("go: R*3, S")), period_ms=10, clock=WallClock(),
             observers=[wall]).run()
    assert wall.enabled == [False] * 4 and gc.isenabled() and gc.get_freeze_count() == 0
    Executor(tree('<A name="go"/>'), ScriptedLeaves(parse_script_text("go: R, S")), observers=[simulated]).run()
    assert simulated.enabled == [True, True]


def test_a_tick_that_never_returns_is_reported_and_leaves_nothing_running() -> None:
    # move starts RUNNING in tick 2; in the same tick the retry re-ticks a grasp that fails at
    # once, forever: BT.CPP hangs there, carve stops and halts what the tick had started
    recorder = Recorder()
    body = ('<Sequence><A name="wait"/><Parallel success_count="2"><A name="move"/><RetryUntilSuccessful '
            'num_attempts="-1"><A name="grasp"/></RetryUntilSuccessful></Parallel></Sequence>')
    executor = Executor(tree(body), ScriptedLeaves(parse_script_text("wait: S\nmove: R *\ngrasp: F *")),
                        observers=[recorder])
    with pytest.raises(EndlessTick, match="this tick does not return: tickOnce re-ticked the tree"):
        executor.run()
    assert recorder.halts == ["move:H"]
