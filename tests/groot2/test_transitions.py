"""Recording: GET_TRANSITIONS returns every status change of the run's trace, none missed, and the run cleans up."""

from __future__ import annotations

import io
import json
import threading
import time
from pathlib import Path

import pytest

from carve.groot2.protocol import RequestType, decode_transitions
from carve.runtime.executor import TickRecord
from carve.runtime.machine import LeafEvent
from carve.runtime.run import Run, RunOptions, RunResult
from carve.runtime.trace import read_jsonl
from tests.groot2.helpers import Client, free_port_pair, needs_zmq

pytestmark = pytest.mark.groot2
ROOT = Path(__file__).resolve().parents[2]


def _ended(trace: Path) -> bool:
    lines = trace.read_text().splitlines() if trace.exists() else []
    return any(line.endswith("}") and json.loads(line).get("kind") == "end" for line in lines)


def test_get_transitions_after_recording_returns_every_status_change_of_the_trace(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    needs_zmq()
    monkeypatch.chdir(ROOT)
    port = free_port_pair()
    trace = tmp_path / "run.jsonl"
    # 7 ticks of a 10-tick mission: the halt at --max-ticks is one more step of the trace
    the_run = Run(RunOptions("trees/fetch_bottle.xml", robot="kinematic", trace_out=str(trace), quiet=True,
                             max_ticks=7, groot2_port=port, groot2_linger_s=60.0), io.StringIO(), io.StringIO())
    the_run.prepare()

    def start_recording(run: Run) -> None:  # once the publisher is up, before the first tick
        with Client(port) as client:
            assert client.request(RequestType.TOGGLE_RECORDING, b"start")[0].isdigit()

    the_run.setup = start_recording
    results: list[RunResult] = []

    def execute() -> None:
        with the_run:
            results.append(the_run.execute())

    thread = threading.Thread(target=execute)
    thread.start()
    try:
        deadline = time.monotonic() + 60
        while not _ended(trace) and time.monotonic() < deadline:
            time.sleep(0.02)
        assert _ended(trace), "the run did not end"
        with Client(port) as client:  # the run is over; the publisher lingers
            transitions = decode_transitions(client.request(RequestType.GET_TRANSITIONS)[0])
            assert client.request(RequestType.GET_TRANSITIONS) == [b""]  # taken once
    finally:
        assert the_run.groot2 is not None
        the_run.groot2.stop_lingering()
        thread.join(30)
    assert not thread.is_alive() and results[0].summary.outcome == "MAX_TICKS"
    steps = read_jsonl(trace).steps
    assert steps[-1].tick == 8 and steps[-1].root == "IDLE"  # the halt
    changes = [(uid, status) for step in steps[1:] for uid, status in step.statuses]
    assert len(changes) >= 20
    assert [(t.uid, ("IDLE", "RUNNING", "SUCCESS", "FAILURE", "SKIPPED")[t.status]) for t in transitions] == changes
    times = [t.time_us for t in transitions]
    assert times == sorted(times)


class Crash:
    """An observer that breaks the run at tick 2."""

    def on_tick(self, record: TickRecord) -> None:
        if record.tick == 2:
            raise RuntimeError("an observer broke")

    def on_halt(self, tick: int, events: tuple[LeafEvent, ...]) -> None:
        pass


def test_a_run_that_breaks_closes_the_publisher_and_frees_its_ports(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    needs_zmq()
    monkeypatch.chdir(ROOT)
    port = free_port_pair()
    the_run = Run(RunOptions("trees/fetch_bottle.xml", robot="kinematic", trace_out=str(tmp_path / "run.jsonl"),
                             quiet=True, groot2_port=port, groot2_linger_s=60.0), io.StringIO(), io.StringIO())
    the_run.prepare()
    the_run.observers.append(Crash())
    with pytest.raises(RuntimeError, match="an observer broke"):
        with the_run:
            the_run.execute()
    assert not any(t.name.startswith("groot2") for t in threading.enumerate())
    import socket

    for free in (port, port + 1):
        with socket.socket() as probe:
            probe.bind(("0.0.0.0", free))
