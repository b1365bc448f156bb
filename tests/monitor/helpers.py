"""What the monitor tests share: a BT.CPP executor in a process of its own, and ``carve monitor`` attached to it."""

from __future__ import annotations

import json
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

import pytest

from tests.groot2.helpers import free_port_pair

ROOT = Path(__file__).resolve().parents[2]
CASES = Path(__file__).resolve().parent / "cases"


def needs_executor() -> None:
    """Skip (with the reason) when the executor or the client cannot run here."""
    pytest.importorskip("zmq", reason="pyzmq is not installed: pip install '.[test]' (or '.[groot2]')")
    pytest.importorskip("behaviortreepy", reason="behaviortreepy (BT.CPP 4.8.2) is not installed: pip install '.[test]'")


@dataclass
class Executor:
    """``tests/monitor/bt_process.py`` running TREE with SCRIPT, waiting for ``go`` before its first tick."""

    tree: Path
    script: Path
    log: Path
    period_ms: int = 100
    conditions: str = "Check"
    extra: tuple[str, ...] = ()
    port: int = field(default_factory=free_port_pair)
    process: subprocess.Popen[str] | None = None
    cout: IO[str] | None = None

    def start(self) -> Executor:
        command = [sys.executable, "-m", "tests.monitor.bt_process", str(self.tree), str(self.script), "--port",
                   str(self.port), "--period-ms", str(self.period_ms), "--conditions", self.conditions, "--log",
                   str(self.log), "--wait", "--linger-s", "30", *self.extra]
        self.cout = open(self.log.with_suffix(".cout"), "w")
        self.process = subprocess.Popen(command, cwd=ROOT, stdin=subprocess.PIPE, stdout=self.cout,
                                        stderr=subprocess.PIPE, text=True)
        assert self.process.stderr is not None
        line = self.process.stderr.readline()
        assert line.strip() == "ready", f"the executor did not start: {line}{self.process.stderr.read()}"
        return self

    def go(self) -> None:
        assert self.process is not None and self.process.stdin is not None
        self.process.stdin.write("go\n")
        self.process.stdin.flush()

    def ticks(self) -> list[dict[str, Any]]:
        return [json.loads(line) for line in self.log.read_text().splitlines()]

    def stop(self) -> None:
        """Ends the process (its stdin closed: no more lingering), killed if it does not end."""
        if self.process is not None:
            if self.process.stdin is not None:
                self.process.stdin.close()
            try:
                self.process.wait(10)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait(10)
            if self.process.stderr is not None:
                self.process.stderr.close()
        if self.cout is not None:
            self.cout.close()


@dataclass
class Monitored:
    exit_code: int
    out: str
    err: str


def monitor(executor: Executor, tree: Path, properties: Path, trace: Path, *options: str,
            go: bool = True) -> Monitored:
    """``carve monitor`` in a process of its own, attached before the executor's first tick (then ``go``)."""
    command = [sys.executable, "-m", "carve.cli", "monitor", f"groot2://127.0.0.1:{executor.port}", str(tree),
               str(properties), "--trace-out", str(trace), "--period-ms", str(executor.period_ms), *options]
    process = subprocess.Popen(command, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert process.stderr is not None
        first = process.stderr.readline()  # attached (or refused)
        if go:
            executor.go()
        out, err = process.communicate(timeout=60)
    finally:
        if process.poll() is None:
            process.kill()
            process.wait(10)
    return Monitored(process.returncode, out, first + err)
