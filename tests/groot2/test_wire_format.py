"""The Groot2 wire format against bytes worked out by hand from the protocol's facts.

The facts (BehaviorTree.CPP 4's ``groot2_protocol.h`` and ``groot2_publisher.cpp``): a
request header is protocol id 2, the request type's ASCII byte, a little-endian 32-bit
request id; a reply header echoes it and adds the tree's 16-byte UUID; STATUS is uid
(``uint16``, little-endian) and status byte per node, 10 + the previous status for an
IDLE node that ran; a transition is 6 bytes of microseconds, the uid, the new status;
the blackboard is MessagePack (big-endian, shortest forms).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

import pytest

from carve.groot2.instances import instances
from carve.groot2.msgpack import pack
from carve.groot2.protocol import (ProtocolError, ReplyHeader, RequestHeader, RequestType, Transition,
                                   decode_statuses, decode_transitions, encode_statuses, encode_transitions,
                                   error_reply, split_status_byte, status_byte)
from carve.groot2.statuses import StatusBytes
from carve.groot2.tree_xml import fulltree_xml
from carve.model.xml_loader import load_tree_string
from carve.runtime.engine import Engine
from carve.runtime.scripted import ScriptedLeaves, parse_script_text
from carve.runtime.status import FAILURE, IDLE, RUNNING, SUCCESS

pytestmark = pytest.mark.groot2

NESTED = """<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Sequence>
      <Script code="x := 1"/>
      <SubTree ID="Sub" name="first" y="{x}" lit="hello"/>
      <SubTree ID="Sub"/>
      <Parallel>
        <AlwaysSuccess _skipIf="x == 1"/>
        <Sleep msec="10"/>
      </Parallel>
    </Sequence>
  </BehaviorTree>
  <BehaviorTree ID="Sub">
    <Sequence>
      <SubTree ID="Leaf" _autoremap="true"/>
      <Script code="z := 2"/>
    </Sequence>
  </BehaviorTree>
  <BehaviorTree ID="Leaf">
    <AlwaysSuccess/>
  </BehaviorTree>
</root>"""


def test_the_request_types_are_the_ascii_bytes_of_bt_cpp() -> None:
    assert {t.name: bytes([t.value]) for t in RequestType} == {
        "FULLTREE": b"T", "STATUS": b"S", "BLACKBOARD": b"B", "HOOK_INSERT": b"I", "HOOK_REMOVE": b"R",
        "BREAKPOINT_REACHED": b"N", "BREAKPOINT_UNLOCK": b"U", "HOOKS_DUMP": b"D", "REMOVE_ALL_HOOKS": b"A",
        "DISABLE_ALL_HOOKS": b"X", "TOGGLE_RECORDING": b"r", "GET_TRANSITIONS": b"t"}


def test_a_request_header_is_protocol_type_then_a_little_endian_id() -> None:
    header = RequestHeader(RequestType.STATUS, 0x01020304)
    assert header.encode() == b"\x02S\x04\x03\x02\x01"
    assert RequestHeader.decode(b"\x02T\xff\x00\x00\x80") == RequestHeader(RequestType.FULLTREE, 0x800000FF)


def test_a_reply_header_echoes_the_request_with_protocol_2_and_the_tree_uuid() -> None:
    request = RequestHeader(RequestType.BLACKBOARD, 7, protocol=9)
    frame = ReplyHeader(request, bytes(range(16))).encode()
    assert frame == b"\x02B\x07\x00\x00\x00" + bytes(range(16))
    assert ReplyHeader.decode(frame) == ReplyHeader(RequestHeader(RequestType.BLACKBOARD, 7), bytes(range(16)))


def test_headers_of_the_wrong_size_are_refused() -> None:
    with pytest.raises(ProtocolError):
        RequestHeader.decode(b"\x02S\x00\x00\x00")
    with pytest.raises(ProtocolError):
        ReplyHeader.decode(b"\x02S\x00\x00\x00\x00")


def test_an_error_reply_is_the_frame_error_then_the_message() -> None:
    assert error_reply("no hooks") == [b"error", b"no hooks"]


def test_a_status_buffer_is_uid_and_status_byte_per_node() -> None:
    buffer = encode_statuses([(1, RUNNING), (258, 12)])
    assert buffer == b"\x01\x00\x01\x02\x01\x0c"
    assert decode_statuses(buffer) == [(1, 1), (258, 12)]
    with pytest.raises(ProtocolError):
        decode_statuses(b"\x01\x00")


def test_an_idle_node_that_ran_says_what_it_was_before() -> None:
    assert [status_byte(IDLE, before) for before in (None, IDLE, RUNNING, SUCCESS, FAILURE)] == [0, 0, 11, 12, 13]
    assert [status_byte(status, SUCCESS) for status in (RUNNING, SUCCESS, FAILURE)] == [1, 2, 3]
    assert [split_status_byte(byte) for byte in (0, 1, 4, 12, 13)] == \
        [(IDLE, None), (RUNNING, None), (4, None), (IDLE, SUCCESS), (IDLE, FAILURE)]


def test_a_transition_is_six_bytes_of_microseconds_then_uid_then_status() -> None:
    transitions = [Transition(0x010203040506, 0x0708, SUCCESS), Transition(5, 1, IDLE)]
    buffer = encode_transitions(transitions)
    assert buffer == b"\x06\x05\x04\x03\x02\x01\x08\x07\x02" + b"\x05\x00\x00\x00\x00\x00\x01\x00\x00"
    assert decode_transitions(buffer) == transitions


def test_messagepack_takes_the_shortest_forms_big_endian() -> None:
    assert pack({"a": 1, "b": [True, None], "c": -1, "d": 1.5, "e": 300, "f": "hé"}) == (
        b"\x86" b"\xa1a\x01" b"\xa1b\x92\xc3\xc0" b"\xa1c\xff" b"\xa1d\xcb\x3f\xf8\x00\x00\x00\x00\x00\x00"
        b"\xa1e\xcd\x01\x2c" b"\xa1f\xa3h\xc3\xa9")
    assert pack(-33) == b"\xd0\xdf"
    assert pack(2 ** 32) == b"\xcf\x00\x00\x00\x01\x00\x00\x00\x00"
    assert pack("x" * 40) == b"\xd9\x28" + b"x" * 40
    assert pack(False) == b"\xc2"
    assert pack({}) == b"\x80"


def test_messagepack_reads_back_with_the_reference_decoder() -> None:
    msgpack = pytest.importorskip("msgpack", reason="msgpack (a btview dependency) is not installed")
    value = {"root": {"n": -70000, "big": 2 ** 40, "f": -0.25, "s": "y" * 300, "ok": False, "none": None},
             "list": list(range(20)), "map": {str(i): i for i in range(20)}}
    assert msgpack.unpackb(pack(value), raw=False) == value


def test_the_instances_are_the_main_tree_then_each_subtree_node_in_uid_order() -> None:
    tree = load_tree_string(NESTED)
    found = [(i.tree_id, i.path, i.subtree_uid, i.uids, i.name) for i in instances(tree)]
    assert found == [
        ("Main", "", 0, (1, 2, 3, 8, 13, 14, 15), "Main"),
        ("Sub", "first", 3, (4, 5, 7), "first"),
        ("Leaf", "first/Leaf::5", 5, (6,), "first/Leaf::5"),
        ("Sub", "Sub::8", 8, (9, 10, 12), "Sub::8"),
        ("Leaf", "Sub::8/Leaf::10", 10, (11,), "Sub::8/Leaf::10"),
    ]


def test_the_full_tree_has_bt_cpp_uids_and_one_block_per_instance() -> None:
    tree = load_tree_string(NESTED)
    root = ET.fromstring(fulltree_xml(tree))
    assert root.tag == "root" and root.get("BTCPP_format") == "4"
    blocks = root.findall("BehaviorTree")
    assert [(b.get("ID"), b.get("_fullpath")) for b in blocks] == [
        ("Main", ""), ("Sub", "first"), ("Leaf", "first/Leaf::5"), ("Sub", "Sub::8"), ("Leaf", "Sub::8/Leaf::10")]
    written = {int(e.get("_uid", "0")): e for b in blocks for e in b.iter() if e.get("_uid")}
    assert sorted(written) == list(range(1, len(tree.nodes) + 1))
    for node in tree.nodes:
        element = written[node.uid]
        assert element.tag == node.id
        if node.subtree is not None:
            assert element.get("ID") == node.subtree.tree_id and len(element) == 0
        else:
            assert element.get("name") == node.name
    assert written[3].get("_fullpath") == "first" and written[3].get("y") == "{x}" and written[3].get("lit") == "hello"
    assert written[8].get("_fullpath") == "Sub::8"
    assert written[14].get("_skipIf") == "x == 1"
    # the defaults BT.CPP fills in for ports left out
    assert (written[13].get("success_count"), written[13].get("failure_count")) == ("-1", "1")
    models = {m.get("ID"): m.tag for m in root.find("TreeNodesModel") or ()}
    assert models["Parallel"] == "Control" and models["Sleep"] == "Action" and models["SubTree"] == "SubTree"


def test_btview_reads_the_full_tree_with_carve_s_uids() -> None:
    parser = pytest.importorskip("btview.parser", reason="btview is not installed: pip install '.[test]'")
    tree = load_tree_string(NESTED)
    model = parser.parse_bt_xml(fulltree_xml(tree))
    assert {uid: node.registration for uid, node in model.by_uid.items()} == \
        {node.uid: node.id for node in tree.nodes}
    assert model.parent_of[6] == 5 and model.parent_of[5] == 4 and model.parent_of[4] == 3


def test_status_bytes_keep_what_a_reset_node_was() -> None:
    tree = load_tree_string('<root BTCPP_format="4"><BehaviorTree ID="Main"><Sequence>'
                            '<A/><Fallback><B/><C/></Fallback></Sequence></BehaviorTree></root>')
    leaves = ScriptedLeaves(parse_script_text("A: S\nB: F\nC: R, S\n"))
    engine = Engine(tree, observe=True)
    state = engine.initial_state()
    board = StatusBytes(len(tree.nodes))
    state, result = engine.step(state, leaves)  # A S (kept), B F (kept), C R
    assert board.after_tick(state.status, result.returned, result.halted) == \
        [(1, RUNNING), (2, SUCCESS), (3, RUNNING), (4, FAILURE), (5, RUNNING)]
    assert list(board.bytes[1:]) == [RUNNING, SUCCESS, RUNNING, FAILURE, RUNNING]
    # C S: the Fallback and the Sequence succeed and reset their children; tickRoot resets the root
    state, result = engine.step(state, leaves)
    changes = board.after_tick(state.status, result.returned, result.halted)
    assert changes == [(1, IDLE), (2, IDLE), (3, IDLE), (4, IDLE), (5, IDLE)]
    assert list(board.bytes[1:]) == [12, 12, 12, 13, 12]


def test_a_halted_running_node_is_idle_after_running() -> None:
    tree = load_tree_string('<root BTCPP_format="4"><BehaviorTree ID="Main"><Sequence><A/></Sequence>'
                            '</BehaviorTree></root>')
    leaves = ScriptedLeaves(parse_script_text("A: R\n"))
    engine = Engine(tree, observe=True)
    board = StatusBytes(len(tree.nodes))
    state, result = engine.step(engine.initial_state(), leaves)
    board.after_tick(state.status, result.returned, result.halted)
    state, _ = engine.halt_tree(state, leaves)
    assert board.after_tick(state.status) == [(1, IDLE), (2, IDLE)]
    assert list(board.bytes[1:]) == [11, 11]
