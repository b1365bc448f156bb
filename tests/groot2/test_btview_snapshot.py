"""A real ``carve run --groot2`` watched by a real client: ``btview snapshot`` shows the trace's statuses.

The run ticks every 1.5 s on the wall clock; the snapshot is taken between two trace
lines (the last tick of the trace is the same before and after it), so it shows the
tick of that line: the publisher serves a tick once its trace line is written.
"""

from __future__ import annotations

import importlib.util
import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.groot2.helpers import free_port_pair, needs_zmq

pytestmark = pytest.mark.groot2
ROOT = Path(__file__).resolve().parents[2]
#: A line of btview's tree: ``... name [ID] #uid   <glyph> STATUS`` or ``<glyph> was STATUS`` (IDLE after it).
_LINE = re.compile(r"#(\d+)\s+\S+\s+(was\s+)?(IDLE|RUNNING|SUCCESS|FAILURE|SKIPPED)\s*$")


def _last_tick(trace: Path) -> int:
    ticks = [0]
    for line in trace.read_text().splitlines() if trace.exists() else []:
        if line.endswith("}"):
            record = json.loads(line)
            if record.get("kind") == "tick":
                ticks.append(record["tick"])
    return max(ticks)


def _statuses_at(trace: Path, tick: int) -> dict[int, str]:
    statuses: dict[int, str] = {}
    for line in trace.read_text().splitlines():
        record = json.loads(line) if line.endswith("}") else {}
        if record.get("kind") == "tick" and record["tick"] <= tick:
            statuses.update({int(uid): status for uid, status in record["statuses"].items()})
    return statuses


def _shown(snapshot: str) -> dict[int, str]:
    shown = {}
    for line in snapshot.splitlines():
        match = _LINE.search(line)
        if match:
            shown[int(match.group(1))] = "IDLE" if match.group(2) else match.group(3)
    return shown


def test_btview_snapshot_shows_the_statuses_of_the_trace_at_the_tick_it_was_taken(tmp_path: Path) -> None:
    needs_zmq()
    if importlib.util.find_spec("btview") is None:
        pytest.skip("btview is not installed: pip install '.[test]'")
    port = free_port_pair()
    trace = tmp_path / "run.jsonl"
    run = subprocess.Popen([sys.executable, "-m", "carve.cli", "run", "trees/fetch_bottle.xml", "--robot", "kinematic",
                            "--realtime", "--period-ms", "1500", "--groot2", str(port), "--trace-out", str(trace),
                            "--quiet"], cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    snapshot, tick = "", -1
    try:
        for _ in range(8):
            deadline = time.monotonic() + 30
            while _last_tick(trace) < 3 and time.monotonic() < deadline and run.poll() is None:
                time.sleep(0.05)
            before = _last_tick(trace)
            taken = subprocess.run([sys.executable, "-m", "btview", "snapshot", "--port", str(port), "--uid",
                                    "--no-color", "--ascii", "--no-legend"], capture_output=True, text=True,
                                   timeout=60, env={**os.environ, "COLUMNS": "200"})
            assert taken.returncode == 0, taken.stdout + taken.stderr
            if _last_tick(trace) == before:
                snapshot, tick = taken.stdout, before
                break
    finally:
        run.send_signal(signal.SIGINT)  # Ctrl-C: the tree halts, the publisher closes
        out, err = run.communicate(timeout=60)
    assert tick >= 3, f"no snapshot between two ticks\n{snapshot}"
    assert "groot2: publishing the run on port" in err
    expected = _statuses_at(trace, tick)
    shown = _shown(snapshot)
    assert sorted(shown) == list(range(1, 13)), snapshot
    assert shown == {uid: expected.get(uid, "IDLE") for uid in shown}, f"tick {tick}:\n{snapshot}"
    assert "RUNNING" in shown.values()
    assert run.returncode in (0, 1) and "interrupted (Ctrl-C)" in out + err
