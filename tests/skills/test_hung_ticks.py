"""A halt is not held up by a tick that does not answer, and a tick nobody waits for is not served.

Real server processes (``carve skills serve``'s :class:`Serving`) and real connections:
a skill whose tick hangs (``Hanging``) must still be halted when its client halts it,
or when the client is gone and the lease lapses; what the hung tick answers afterwards is
dropped, and halted again when it started something. A request that sat in the socket of
a stopped server while its client gave up is dropped when the server goes on.
"""

from __future__ import annotations

import os
import signal
import threading
import time
from pathlib import Path

import pytest

from carve.skills.interface import BT_HALTED, BT_RUNNING, SkillError, thrift
from carve.skills.serve import Serving, load_config
from carve.skills.transport import Address, Connection
from tests.skills.server_fault_skills import Hanging

HANG_S = 1.5
LEASE_S = 0.5
#: A process's scheduling on a busy machine.
MARGIN_S = 0.5


def _serve_hanging(tmp_path: Path, lease_s: float = 2.0) -> tuple[Serving, Path]:
    log = tmp_path / "skill.log"
    (tmp_path / "servers.yaml").write_text(
        f"nameserver: 0\nlease_s: {lease_s}\nservers:\n"
        f"  - {{name: /hanging, class: 'tests.skills.server_fault_skills:Hanging', "
        f"args: {{log: '{log}', hang_s: {HANG_S}}}}}\n")
    return Serving(load_config(tmp_path / "servers.yaml")), log


def _call(address: Address, method: str, timeout_s: float = 1.0) -> int:
    connection = Connection(thrift.BT_request, address, timeout_s)
    try:
        target = thrift.ActionID("kitchen", "", 1)
        call = getattr(connection.client, method)
        return int(call(target, {}) if method != "request_status" else call(target))
    finally:
        connection.close()


def _lines(log: Path) -> list[str]:
    return log.read_text().splitlines() if log.exists() else []


def _wait_for(predicate: object, limit_s: float) -> None:
    end = time.monotonic() + limit_s
    while not predicate():  # type: ignore[operator]
        assert time.monotonic() < end, f"not within {limit_s} s"
        time.sleep(0.01)


def _given_up_while_stopped(serving: Serving, method: str) -> None:
    """A request to a SIGSTOPped server: it waits in the socket until the client gives up
    and closes; then the server goes on (SIGCONT)."""
    pid = serving.processes["/hanging"].pid or 0
    os.kill(pid, signal.SIGSTOP)
    try:
        with pytest.raises(Exception):
            _call(serving.addresses["/hanging"], method, timeout_s=0.3)
    finally:
        os.kill(pid, signal.SIGCONT)


def test_a_halt_of_an_action_whose_tick_hangs_is_served_at_once_and_what_the_tick_started_later_is_halted_again(
        tmp_path: Path) -> None:
    serving, log = _serve_hanging(tmp_path)
    with serving:
        address = serving.addresses["/hanging"]
        assert _call(address, "request_tick") == BT_RUNNING
        with pytest.raises(Exception):  # the second tick hangs: the client's deadline ends it
            _call(address, "request_tick", timeout_s=0.3)
        start = time.monotonic()
        assert _call(address, "request_halt") == BT_HALTED  # not behind the hung tick
        assert time.monotonic() - start < 0.2 + MARGIN_S
        assert _lines(log) == ["tick kitchen", "tick kitchen", "halt kitchen"]
        assert _call(address, "request_status") == BT_HALTED  # while the tick still hangs
        # the hung tick answers RUNNING at last: it started the work again, so it is halted again
        _wait_for(lambda: len(_lines(log)) == 4, HANG_S + MARGIN_S)
        assert _lines(log)[3] == "halt kitchen"
        assert _call(address, "request_status") == BT_HALTED


def test_an_action_whose_tick_hangs_after_its_client_is_gone_is_halted_when_the_lease_lapses(tmp_path: Path) -> None:
    serving, log = _serve_hanging(tmp_path, lease_s=LEASE_S)
    with serving:
        address = serving.addresses["/hanging"]
        assert _call(address, "request_tick") == BT_RUNNING
        start = time.monotonic()
        with pytest.raises(Exception):  # the client gives up on the hung tick, and halts nothing
            _call(address, "request_tick", timeout_s=0.2)
        _wait_for(lambda: "halt kitchen" in _lines(log), LEASE_S + MARGIN_S)
        assert time.monotonic() - start < LEASE_S + MARGIN_S  # before the tick answers, 1.5 s in
        assert _lines(log) == ["tick kitchen", "tick kitchen", "halt kitchen"]


def test_a_tick_that_waited_in_a_stopped_servers_socket_while_its_client_gave_up_is_not_served(
        tmp_path: Path) -> None:
    serving, log = _serve_hanging(tmp_path)
    with serving:
        address = serving.addresses["/hanging"]
        _given_up_while_stopped(serving, "request_tick")
        time.sleep(0.3)  # the server reads the stale request, and sees its client closed
        assert _lines(log) == []  # the tick never reached the skill: nothing was started
        assert _call(address, "request_tick") == BT_RUNNING  # a client that waits is served
        assert _lines(log) == ["tick kitchen"]


def test_a_halt_that_waited_in_a_stopped_servers_socket_while_its_client_gave_up_is_served_all_the_same(
        tmp_path: Path) -> None:
    serving, log = _serve_hanging(tmp_path)
    with serving:
        address = serving.addresses["/hanging"]
        assert _call(address, "request_tick") == BT_RUNNING
        _given_up_while_stopped(serving, "request_halt")
        _wait_for(lambda: len(_lines(log)) == 2, MARGIN_S)  # stopping is always safe: it is served
        assert _lines(log) == ["tick kitchen", "halt kitchen"]
        assert _call(address, "request_status") == BT_HALTED


def test_a_late_answer_of_a_hung_tick_is_dropped_and_its_next_tick_is_served_again() -> None:
    skill = Hanging(log=os.devnull, hang_s=0.5)
    target = thrift.ActionID("kitchen", "", 1)
    assert skill.request_tick(target, {}) == BT_RUNNING
    errors: list[str] = []

    def hung_tick() -> None:
        try:
            skill.request_tick(target, {})
        except SkillError as exc:
            errors.append(exc.message)  # type: ignore[attr-defined]

    worker = threading.Thread(target=hung_tick)
    worker.start()
    time.sleep(0.05)
    assert skill.request_halt(target, {}) == BT_HALTED
    worker.join(2)
    assert errors == ["Hanging: this tick of the action 1 (target 'kitchen', resources '') answered RUNNING after "
                      "the action was halted; the answer is dropped; what it started was halted again"]
    assert skill.request_status(target) == BT_HALTED
    assert skill.request_tick(target, {}) == BT_RUNNING
