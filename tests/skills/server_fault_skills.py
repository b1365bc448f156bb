"""Skills and process targets for the server-side fault tests (leases, limits, terminate, auth)."""

from __future__ import annotations

import resource
import time
from multiprocessing.queues import Queue
from typing import Any

from carve.runtime.status import Status
from carve.skills.interface import NODE_ID_PARAM, Action, SkillError, thrift
from carve.skills.server import ThriftServer
from carve.skills.transport import Connection
from carve.skills.tick_server import Params, TickServer
from carve.skills.transport import Address
from tests.skills.example_skills import GoTo


class Busy(TickServer):
    """Polled: RUNNING until halted; each halt appends ``halted TARGET`` to the file ``log``.
    A halt of the target ``cursed`` raises (after it was logged)."""

    def __init__(self, log: str = "") -> None:
        super().__init__()
        self.log = log

    def on_tick(self, action: Action, params: Params) -> Status:
        return Status.RUNNING

    def on_halt(self, action: Action, params: Params) -> None:
        if self.log:
            with open(self.log, "a", encoding="utf-8") as log:
                log.write(f"halted {action.target} {params.get(NODE_ID_PARAM, '')}\n")
        if action.target == "cursed":
            raise RuntimeError("the brake of the cursed wheel is stuck")


def tick_and_hang(address: Address, target: str, params: dict[str, str], answers: Queue[Any]) -> None:
    """Process target: one tick of ``target`` on the server at ``address`` (with the process's
    secret, if any), its answer on ``answers``, then nothing (until killed)."""
    connection = Connection(thrift.BT_request, address, 2.0)
    try:
        answers.put(connection.client.request_tick(thrift.ActionID(target, "", 1), params))
    except SkillError as exc:
        answers.put(f"SkillError: {exc.message}")  # type: ignore[attr-defined]
    time.sleep(60)


def serve_go(ports: Queue[int], max_connections: int, idle_timeout_s: float, open_files: int | None) -> None:
    """Process target: serves GoTo with those limits (and at most ``open_files`` file
    descriptors, if given), putting its port on ``ports``."""
    if open_files is not None:
        _, hard = resource.getrlimit(resource.RLIMIT_NOFILE)
        resource.setrlimit(resource.RLIMIT_NOFILE, (open_files, hard))
    server = ThriftServer(thrift.BT_request, GoTo(), port=0, name="/go", secret=None,
                          max_connections=max_connections, idle_timeout_s=idle_timeout_s)
    ports.put(server.address.port)
    server.serve_forever()


class Hanging(TickServer):
    """Polled: the first tick of an action answers RUNNING; the next one hangs ``hang_s`` [s],
    then answers RUNNING (it started the work again). Each tick and halt appends a line to
    the file ``log`` (``tick TARGET``, ``halt TARGET``), when it begins."""

    def __init__(self, log: str, hang_s: float = 1.0) -> None:
        super().__init__()
        self.log = log
        self.hang_s = hang_s
        self.ticks: dict[Action, int] = {}

    def _write(self, line: str) -> None:
        with open(self.log, "a", encoding="utf-8") as log:
            log.write(line + "\n")

    def on_tick(self, action: Action, params: Params) -> Status:
        self._write(f"tick {action.target}")
        self.ticks[action] = self.ticks.get(action, 0) + 1
        if self.ticks[action] == 2:
            time.sleep(self.hang_s)
        return Status.RUNNING

    def on_halt(self, action: Action, params: Params) -> None:
        self._write(f"halt {action.target}")
