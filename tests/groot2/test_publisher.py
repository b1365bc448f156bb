"""The Groot2 publisher over real sockets: what it answers after each tick, its errors, its ports."""

from __future__ import annotations

import socket
import sys
import threading
import time
from typing import Iterator

import pytest

from carve.errors import CarveError
from carve.groot2.protocol import RequestHeader, RequestType, decode_statuses, split_status_byte
from carve.model.xml_loader import load_tree_string
from carve.runtime.executor import Executor, TickRecord
from carve.runtime.machine import LeafEvent
from carve.runtime.scripted import ScriptedLeaves, parse_script_text
from carve.runtime.status import IDLE, RUNNING, SUCCESS
from tests.groot2.helpers import Client, free_port_pair, needs_zmq
from tests.groot2.test_wire_format import NESTED

pytestmark = pytest.mark.groot2
needs_zmq()
from carve.groot2.publisher import Groot2Publisher  # noqa: E402  (after the skip: it needs pyzmq)


class Probe:
    """An observer after the publisher: after each tick (and the halt), asks the publisher what it shows."""

    def __init__(self, port: int, *blackboards: str) -> None:
        self.client = Client(port)
        self.names = ";".join(blackboards).encode()
        self.seen: list[tuple[list[tuple[int, int]], bytes]] = []

    def look(self) -> None:
        statuses = decode_statuses(self.client.request(RequestType.STATUS)[0])
        self.seen.append((statuses, self.client.request(RequestType.BLACKBOARD, self.names)[0]))

    def on_tick(self, record: TickRecord) -> None:
        self.look()

    def on_halt(self, tick: int, events: tuple[LeafEvent, ...]) -> None:
        self.look()


@pytest.fixture
def nested() -> Iterator[Groot2Publisher]:
    publisher = Groot2Publisher(load_tree_string(NESTED), free_port_pair(), host="127.0.0.1")
    yield publisher
    publisher.close()


def test_status_answers_every_node_after_each_tick_in_bt_cpp_s_order(nested: Groot2Publisher) -> None:
    msgpack = pytest.importorskip("msgpack", reason="msgpack (a btview dependency) is not installed")
    probe = Probe(nested.port, "Main", "first", "Sub::8", "no such blackboard")
    probe.look()  # before the first tick
    Executor(nested.tree, ScriptedLeaves(parse_script_text("")), observers=[nested, probe], max_ticks=1).run()
    probe.client.close()
    (before, board_before), (after, board_after), (halted, _) = probe.seen
    order = [1, 2, 3, 8, 13, 14, 15, 4, 5, 7, 6, 9, 10, 12, 11]
    assert [uid for uid, _ in before] == order and [uid for uid, _ in after] == order
    assert all(byte == IDLE for _, byte in before)
    # tick 1: the script, both subtrees done, the Parallel waits for its Sleep
    shown = dict(after)
    assert (shown[1], shown[13], shown[15]) == (RUNNING, RUNNING, RUNNING)
    assert (shown[2], shown[3], shown[8], shown[14]) == (SUCCESS, SUCCESS, SUCCESS, IDLE)  # 14: _skipIf skips it
    assert (shown[4], shown[6], shown[7]) == (12, 12, 12)  # the subtrees' nodes: IDLE after SUCCESS
    assert msgpack.unpackb(board_before, raw=False) == {"Main": {}, "first": {"lit": "hello"}, "Sub::8": {}}
    assert msgpack.unpackb(board_after, raw=False) == \
        {"Main": {"x": 1}, "first": {"lit": "hello", "z": 2}, "Sub::8": {"z": 2}}
    # the halt at max_ticks: every node IDLE, those that ran say what they were
    assert {uid: split_status_byte(byte)[0] for uid, byte in halted} == {uid: IDLE for uid in order}
    assert dict(halted)[15] == 11 and dict(halted)[2] == 12


def test_the_tree_is_answered_as_xml_with_uids(nested: Groot2Publisher) -> None:
    with Client(nested.port) as client:
        xml = client.request(RequestType.FULLTREE)[0].decode()
    assert xml.startswith('<root BTCPP_format="4">') and '_uid="15"' in xml


def test_hooks_get_the_error_reply_and_there_are_none_to_list_or_remove(nested: Groot2Publisher) -> None:
    with Client(nested.port) as client:
        for kind in (RequestType.HOOK_INSERT, RequestType.HOOK_REMOVE, RequestType.BREAKPOINT_UNLOCK):
            reply = client.raw([RequestHeader(kind, 1).encode(), b'{"uid": 2, "position": 0}'])
            assert reply[0] == b"error" and b"breakpoints" in reply[1]
        assert client.request(RequestType.HOOKS_DUMP) == [b"[]"]
        assert client.request(RequestType.REMOVE_ALL_HOOKS) == []
        assert client.request(RequestType.DISABLE_ALL_HOOKS) == []


def test_a_malformed_request_gets_the_error_reply_and_the_server_goes_on(nested: Groot2Publisher) -> None:
    with Client(nested.port) as client:
        assert client.raw([b"\x02S"]) == [b"error", b"wrong request header"]
        assert client.raw([RequestHeader(ord("?"), 3).encode()]) == [b"error", b"Request not recognized"]
        assert client.raw([RequestHeader(RequestType.BLACKBOARD, 4).encode()]) == \
            [b"error", b"must be 2 parts message"]
        assert len(decode_statuses(client.request(RequestType.STATUS)[0])) == len(nested.tree.nodes)


def test_recording_starts_at_the_publisher_s_wall_clock_in_microseconds(nested: Groot2Publisher) -> None:
    with Client(nested.port) as client:
        before = time.time_ns() // 1000
        (start,) = client.request(RequestType.TOGGLE_RECORDING, b"start")
        assert before <= int(start) <= time.time_ns() // 1000
        assert client.request(RequestType.GET_TRANSITIONS) == [b""]
        assert client.request(RequestType.TOGGLE_RECORDING, b"stop") == []


def _free(port: int) -> bool:
    try:
        with socket.socket() as probe:
            probe.bind(("127.0.0.1", port))
    except OSError:
        return False
    return True


def test_close_stops_the_thread_and_frees_both_ports() -> None:
    port = free_port_pair()
    publisher = Groot2Publisher(load_tree_string(NESTED), port)
    assert not _free(port) and not _free(port + 1)
    publisher.close()
    publisher.close()
    assert not any(t.name.startswith("groot2") for t in threading.enumerate())
    assert _free(port) and _free(port + 1)


def test_a_busy_port_is_an_error_that_names_it_and_leaves_nothing_bound() -> None:
    port = free_port_pair()
    with socket.socket() as holder:
        holder.bind(("0.0.0.0", port + 1))
        holder.listen()
        with pytest.raises(CarveError, match=f"cannot bind port {port + 1}"):
            Groot2Publisher(load_tree_string(NESTED), port)
    assert _free(port)


def test_without_pyzmq_carve_run_groot2_says_how_to_install_it(monkeypatch: pytest.MonkeyPatch) -> None:
    from carve.runtime.run import Run, RunOptions

    monkeypatch.setitem(sys.modules, "zmq", None)  # import zmq now fails
    with pytest.raises(CarveError, match=r"pip install '\.\[groot2\]'"):
        Run(RunOptions("trees/fetch_bottle.xml", groot2_port=1667))


def test_linger_needs_groot2() -> None:
    from carve.runtime.run import Run, RunOptions

    with pytest.raises(CarveError, match="--groot2-linger-s"):
        Run(RunOptions("trees/fetch_bottle.xml", groot2_linger_s=2.0))
