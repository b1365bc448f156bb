"""Skill leaves over the network, against real server processes on 127.0.0.1."""

from __future__ import annotations

import multiprocessing
import time
from pathlib import Path
from typing import Callable, Iterator

import pytest

from carve.errors import CarveError
from carve.runtime.status import Status
from carve.skills.client import RemoteLeaves
from carve.skills.faults import FaultKind
from carve.skills.interface import BT_HALTED, BT_RUNNING, BT_SUCCESS, thrift
from carve.skills.registry import FileRegistry, Registry, StaticRegistry, UnknownServer
from carve.skills.serve import Serving, load_config
from carve.skills.transport import Address
from tests.skills.example_skills import serve_garbage, serve_seed_interface
from tests.skills.helpers import Context, call, free_port, leaf, run, tree


@pytest.fixture
def leaves(registry: FileRegistry, served: Serving) -> Iterator[RemoteLeaves]:
    with RemoteLeaves(registry, timeout_s=0.5, retry_s=0.0) as remote:
        yield remote
    call(thrift.BlackBoardWrapper, served.addresses["/blackboard"], "resetData")


def test_a_tree_ticks_remote_skills_with_the_blackboard_properties_of_their_target(leaves: RemoteLeaves) -> None:
    mission = tree("""
      <Sequence>
        <GoTo serverPort="/go" target="kitchen" resources="base"/>
        <Fallback>
          <GoTo serverPort="/go" target="bedroom" resources="base"/>
          <Sequence>
            <SetCondition serverPort="/blackboard" target="bottle" flag="found"/>
            <CheckCondition serverPort="/blackboard" target="bottle" flag="found"/>
          </Sequence>
        </Fallback>
      </Sequence>""")
    leaves.check(mission)
    assert run(mission, leaves, 1) == ["1 SUCCESS GoTo:S GoTo:F SetCondition:S CheckCondition:S"]
    assert leaves.take_faults() == []


def test_an_async_remote_skill_runs_over_several_ticks_and_is_halted_with_the_tree(
        leaves: RemoteLeaves, served: Serving) -> None:
    mission = tree('<Walk serverPort="/walk" target="kitchen" resources="legs"/>')
    lines = []
    for _ in range(200):
        lines = run(mission, leaves, 1)
        if lines != ["1 RUNNING Walk:R"]:
            break
        time.sleep(0.01)
    assert lines == ["1 SUCCESS Walk:S"]
    assert run(mission, leaves, 1, halt_after=1) == ["1 RUNNING Walk:R", "HALT Walk:H"]
    status = call(thrift.BT_request, served.addresses["/walk"], "request_status", thrift.ActionID("kitchen", "legs", 1))
    assert status == BT_HALTED
    assert leaves.take_faults() == []


def test_every_answered_tick_records_its_propagation_timing(leaves: RemoteLeaves) -> None:
    before = time.time_ns()
    run(tree('<GoTo serverPort="/go" target="kitchen"/>'), leaves, 1)
    timings = leaves.take_timings()
    assert [(t.server, t.uid, t.status) for t in timings] == [("/go", 1, BT_SUCCESS)]
    timing = timings[0]
    assert timing.received_ns is not None and timing.answered_ns is not None
    assert before <= timing.sent_ns <= timing.received_ns <= timing.answered_ns <= timing.replied_ns
    assert 0 < timing.latency_s < 0.5 and timing.server_s is not None and 0 <= timing.server_s <= timing.latency_s
    assert leaves.take_timings() == []


def test_a_skill_server_killed_mid_action_fails_the_leaf_with_a_disconnected_fault(tmp_path: Path) -> None:
    (tmp_path / "one.yaml").write_text('nameserver: 0\nservers:\n'
                                       '  - {name: /walk, class: "tests.skills.example_skills:Walk", '
                                       'args: {duration_s: 30}}\n')
    with Serving(load_config(tmp_path / "one.yaml")) as serving:
        leaves = RemoteLeaves(StaticRegistry(serving.addresses), blackboard=None, retry_s=10.0)
        context = Context(leaf('<Walk serverPort="/walk" target="kitchen"/>'))
        assert leaves.tick(context) is Status.RUNNING
        serving.processes["/walk"].kill()
        serving.processes["/walk"].join(5.0)
        start = time.monotonic()
        assert leaves.tick(context) is Status.FAILURE
        assert leaves.tick(context) is Status.FAILURE
        leaves.halt(context)
        assert time.monotonic() - start < 1.0  # no call waited for a timeout
    first, second, halt = leaves.take_faults()
    assert (first.kind, first.server, first.uid, first.call) == (FaultKind.DISCONNECTED, "/walk", 1, "tick")
    assert first.message == "the server closed the connection during the call"
    assert first.address == str(serving.addresses["/walk"])
    assert (second.kind, halt.kind, halt.call) == (FaultKind.UNAVAILABLE, FaultKind.UNAVAILABLE, "halt")
    assert second.message.startswith("the server closed the connection during the call (not called again for")
    assert str(first).startswith("mission.xml:1: Walk (uid 1): tick of /walk at 127.0.0.1:")


def test_a_server_that_never_answers_fails_the_leaf_within_the_timeout(registry: Registry) -> None:
    leaves = RemoteLeaves(registry, timeout_s=0.2)
    start = time.monotonic()
    assert run(tree('<Nap serverPort="/sleeper"/>'), leaves, 1) == ["1 FAILURE Nap:F"]
    assert 0.2 <= time.monotonic() - start < 1.0
    (fault,) = leaves.take_faults()
    assert (fault.kind, fault.message) == (FaultKind.TIMEOUT, "no answer within 0.2 s")
    assert 0.2 <= fault.latency_s < 1.0


def test_a_late_reply_is_never_taken_for_the_answer_to_the_next_call(registry: Registry) -> None:
    leaves = RemoteLeaves(registry, blackboard=None, timeout_s=0.1, retry_s=0.0)
    context = Context(leaf('<Echo serverPort="/echo" answer="{answer}" delay_s="{delay_s}"/>'), {"answer": "SUCCESS", "delay_s": 0.3})
    assert leaves.tick(context) is Status.FAILURE
    time.sleep(0.3)  # the late SUCCESS has arrived on the old connection by now
    context.ports.update(answer="RUNNING", delay_s=0)
    assert leaves.tick(context) is Status.RUNNING
    assert [f.kind for f in leaves.take_faults()] == [FaultKind.TIMEOUT]


def test_a_skill_that_raises_fails_the_leaf_with_its_message_and_the_connection_survives(
        leaves: RemoteLeaves) -> None:
    mission = tree('<Explode serverPort="/explode"/>')
    assert run(mission, leaves, 2) == ["1 FAILURE Explode:F", "2 FAILURE Explode:F"]
    faults = leaves.take_faults()
    assert [(f.kind, f.message) for f in faults] == [
        (FaultKind.SKILL_ERROR, "/explode: on_tick raised RuntimeError: motor driver on fire")] * 2


def test_a_skill_answering_something_that_is_not_a_status_fails_the_leaf(leaves: RemoteLeaves) -> None:
    assert run(tree('<Garbage serverPort="/garbage"/>'), leaves, 1) == ["1 FAILURE Garbage:F"]
    (fault,) = leaves.take_faults()
    assert fault.kind is FaultKind.SKILL_ERROR
    assert fault.message == "/garbage: on_tick returned 'banana', expected SUCCESS, FAILURE or RUNNING"


def _process_serving(target: Callable[..., object], *args: object) -> tuple[multiprocessing.process.BaseProcess, int]:
    context = multiprocessing.get_context("spawn")
    ports = context.Queue()
    process = context.Process(target=target, args=(*args, ports), daemon=True)
    process.start()
    return process, ports.get(timeout=10)


def test_a_server_answering_bytes_that_are_not_thrift_fails_the_leaf_with_a_bad_reply() -> None:
    process, port = _process_serving(serve_garbage)
    try:
        leaves = RemoteLeaves(StaticRegistry({"/noise": Address("127.0.0.1", port)}), timeout_s=0.3)
        start = time.monotonic()
        assert run(tree('<Listen serverPort="/noise"/>'), leaves, 1) == ["1 FAILURE Listen:F"]
        assert time.monotonic() - start < 1.0
    finally:
        process.kill()
    (fault,) = leaves.take_faults()
    assert fault.kind is FaultKind.BAD_REPLY
    assert fault.message == "the reply is not Thrift: ProtocolError: invalid version -559087616"


def test_a_seed_interface_server_is_ticked_with_request_tick_and_a_bad_status_is_a_fault() -> None:
    old, old_port = _process_serving(serve_seed_interface, BT_RUNNING)
    odd, odd_port = _process_serving(serve_seed_interface, 42)
    try:
        registry = StaticRegistry({"/old": Address("127.0.0.1", old_port), "/odd": Address("127.0.0.1", odd_port)})
        leaves = RemoteLeaves(registry, blackboard=None)
        mission = tree('<Parallel success_count="2"><Old serverPort="/old"/><Odd serverPort="/odd"/></Parallel>')
        assert run(mission, leaves, 2) == ["1 FAILURE Old:R Odd:F Old:H", "2 FAILURE Old:R Odd:F Old:H"]
    finally:
        old.kill()
        odd.kill()
    assert [(f.server, f.address, f.kind, f.message) for f in leaves.take_faults()] == [
        ("/odd", f"127.0.0.1:{odd_port}", FaultKind.BAD_STATUS, "answered 42 (not a ReturnStatus) to a tick")] * 2
    timings = leaves.take_timings()
    assert len(timings) == 4 and all(t.received_ns is None and t.server_s is None for t in timings)


class CountingRegistry(FileRegistry):
    """Counts name lookups: the client looks a name up once per connection it opens."""

    lookups = 0

    def resolve(self, name: str) -> Address:
        self.lookups += 1
        return super().resolve(name)


def test_connect_opens_the_connections_before_the_first_tick_and_the_ticks_reuse_them(
        registry: FileRegistry) -> None:
    counting = CountingRegistry(registry.path)
    with RemoteLeaves(counting, timeout_s=0.5) as remote:
        assert remote.connect(["/go", "/blackboard"]) == {}
        assert counting.lookups == 2 and remote.address("/go") == str(registry.resolve("/go"))
        assert run(tree('<GoTo serverPort="/go" target="kitchen"/>'), remote, 1) == ["1 SUCCESS GoTo:S"]
        assert counting.lookups == 2 and remote.take_faults() == []


def test_a_server_unreachable_at_connect_is_reported_and_tried_again_at_its_first_tick() -> None:
    address = Address("127.0.0.1", free_port())
    leaves = RemoteLeaves(StaticRegistry({"/ghost": address}), blackboard=None, retry_s=60.0)
    assert leaves.connect(["/ghost"]) == {"/ghost": f"cannot connect to {address}: Connection refused"}
    assert run(tree('<Haunt serverPort="/ghost"/>'), leaves, 1) == ["1 FAILURE Haunt:F"]
    (fault,) = leaves.take_faults()
    assert fault.kind is FaultKind.UNREACHABLE  # called, not held back for retry_s


def test_a_registry_naming_a_port_nobody_serves_fails_the_leaf_as_unreachable() -> None:
    address = Address("127.0.0.1", free_port())
    leaves = RemoteLeaves(StaticRegistry({"/ghost": address}), blackboard=None)
    start = time.monotonic()
    assert run(tree('<Haunt serverPort="/ghost"/>'), leaves, 1) == ["1 FAILURE Haunt:F"]
    assert time.monotonic() - start < 1.0
    (fault,) = leaves.take_faults()
    assert (fault.kind, fault.address) == (FaultKind.UNREACHABLE, str(address))
    assert fault.message == f"cannot connect to {address}: Connection refused"


def test_with_the_blackboard_down_a_leaf_with_a_target_fails_without_calling_its_skill(served: Serving) -> None:
    registry = StaticRegistry({"/go": served.addresses["/go"], "/blackboard": Address("127.0.0.1", free_port())})
    leaves = RemoteLeaves(registry)
    mission = tree('<Sequence><GoTo serverPort="/go" target="kitchen"/><GoTo serverPort="/go"/></Sequence>')
    assert run(mission, leaves, 1) == ["1 FAILURE GoTo:F"]
    (fault,) = leaves.take_faults()
    assert (fault.server, fault.call, fault.kind, fault.uid) == ("/blackboard", "getData", FaultKind.UNREACHABLE, 2)
    assert [t.server for t in leaves.take_timings()] == []
    assert run(tree('<GoTo serverPort="/go"/>'), leaves, 1) == ["1 SUCCESS GoTo:S"]  # no target: no properties


def test_an_unknown_server_name_fails_the_leaf_with_the_known_names_and_check_finds_it_first(
        registry: FileRegistry) -> None:
    mission = tree('<Sequence>\n<GoTo serverPort="/goo"/></Sequence>')
    leaves = RemoteLeaves(registry)
    with pytest.raises(UnknownServer) as error:
        leaves.check(mission)
    assert str(error.value).startswith("mission.xml:2: error: no skill server is registered as '/goo'")
    assert "did you mean '/go'?" in str(error.value)
    assert run(mission, leaves, 1) == ["1 FAILURE GoTo:F"]
    (fault,) = leaves.take_faults()
    assert fault.kind is FaultKind.UNKNOWN_SERVER
    assert "did you mean '/go'?" in fault.message and "/blackboard, /countdown, /echo" in fault.message


def test_check_rejects_a_skill_leaf_without_a_server_port(registry: FileRegistry) -> None:
    with pytest.raises(CarveError, match="the leaf GoTo does not name its skill server"):
        RemoteLeaves(registry).check(tree('<GoTo target="kitchen"/>'))


def test_a_failed_server_is_not_called_again_for_retry_s_and_is_found_again_after_a_restart(
        tmp_path: Path) -> None:
    config = tmp_path / "one.yaml"
    config.write_text('nameserver: 0\nservers:\n  - {name: /go, class: "tests.skills.example_skills:GoTo"}\n')
    first = Serving(load_config(config))
    first.start()
    leaves = RemoteLeaves(StaticRegistry(first.addresses), blackboard=None, retry_s=0.3)
    context = Context(leaf('<GoTo serverPort="/go"/>'))
    assert leaves.tick(context) is Status.SUCCESS
    first.stop()
    with Serving(load_config(config)) as second:  # the same name on a new port
        leaves.registry = StaticRegistry(second.addresses)
        assert leaves.tick(context) is Status.FAILURE
        assert leaves.tick(context) is Status.FAILURE
        time.sleep(0.3)
        assert leaves.tick(context) is Status.SUCCESS
    assert [f.kind for f in leaves.take_faults()] == [FaultKind.DISCONNECTED, FaultKind.UNAVAILABLE]
