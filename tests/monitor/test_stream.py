"""The pure parts of carve monitor: MessagePack decoding, ticks cut out of transitions, trees compared, addresses."""

from __future__ import annotations

import pytest

from carve.errors import CarveError
from carve.groot2.msgpack import pack
from carve.groot2.protocol import Transition
from carve.model.xml_loader import load_tree, load_tree_string
from carve.monitor.session import parse_address
from carve.monitor.steps import Segmenter, unseen_ticks
from carve.monitor.structure import carve_nodes, first_difference
from carve.monitor.unpack import UnpackError, unpack
from tests.monitor.helpers import CASES

VALUES = [None, True, False, 0, 127, 128, -1, -33, 70000, -70000, 2**40, -(2**40), 1.5, "", "x" * 40, "é" * 300,
          [1, [2, "a"]], {"Main": {"found": 1, "pose": {"x": 0.5}}}, list(range(20)), {f"k{i}": i for i in range(20)}]


@pytest.mark.parametrize("value", VALUES, ids=range(len(VALUES)))
def test_every_json_shaped_value_decodes_as_carve_and_the_msgpack_package_encode_it(value: object) -> None:
    msgpack = pytest.importorskip("msgpack", reason="msgpack is not installed (the test extra has it)")
    assert unpack(pack(value)) == value  # type: ignore[arg-type]
    assert unpack(msgpack.packb(value)) == value


def test_a_32_bit_float_decodes_too() -> None:
    assert unpack(b"\xca\x3f\xc0\x00\x00") == 1.5


@pytest.mark.parametrize("data", [b"", b"\x92\x01", b"\xc4\x01a", b"\x81\x01\x02", b"\x01\x02", b"\xa2\xff\xfe"])
def test_truncated_binary_non_text_keys_trailing_bytes_and_bad_utf8_are_refused(data: bytes) -> None:
    with pytest.raises(UnpackError):
        unpack(data)


def _t(time_us: int, uid: int, status: int) -> Transition:
    return Transition(time_us, uid, status)


def test_transitions_further_apart_than_the_gap_are_different_ticks() -> None:
    cut = Segmenter(root=1, gap_us=50_000)
    cut.add([_t(0, 1, 1), _t(20, 2, 2), _t(30, 3, 1), _t(200_000, 3, 2), _t(200_010, 4, 1)])
    steps = cut.take(now_us=200_020)
    assert [[t.uid for t in s.transitions] for s in steps] == [[1, 2, 3]]  # the last may still go on
    assert [[t.uid for t in s.transitions] for s in cut.take(now_us=260_011)] == [[3, 4]]


def test_after_the_root_went_back_to_idle_the_next_change_starts_a_tick_whatever_the_gap() -> None:
    cut = Segmenter(root=1, gap_us=50_000)
    cut.add([_t(0, 2, 2), _t(1, 1, 2), _t(2, 2, 0), _t(3, 1, 0), _t(4, 1, 1), _t(5, 2, 1)])
    assert [[(t.uid, t.status) for t in s.transitions] for s in cut.flush()] == \
        [[(2, 2), (1, 2), (2, 0), (1, 0)], [(1, 1), (2, 1)]]


def test_the_ticks_that_changed_nothing_are_counted_in_periods_between_two_ticks() -> None:
    assert unseen_ticks(0, 100_000, 100_000) == 0
    assert unseen_ticks(0, 300_400, 100_000) == 2
    assert unseen_ticks(0, 40_000, 100_000) == 0


def test_a_renamed_node_is_the_first_difference_with_its_uid_and_line() -> None:
    tree = load_tree(CASES / "fetch.xml")
    other = carve_nodes(load_tree(CASES / "other.xml"))
    assert first_difference(tree, carve_nodes(tree)) is None
    difference = first_difference(tree, other)
    assert difference is not None and difference.startswith("uid 7: expected GraspLeft 'grasp_left' under uid 5 (")
    assert difference.endswith("fetch.xml:11), found GraspLeft 'grasp_with_left' under uid 5")


def test_a_missing_node_and_a_subtree_of_another_id_are_differences() -> None:
    xml = """<root BTCPP_format="4" main_tree_to_execute="M">
      <BehaviorTree ID="M"><Sequence><SubTree ID="S" name="s"/><A name="a"/></Sequence></BehaviorTree>
      <BehaviorTree ID="S"><B name="b"/></BehaviorTree>
      <BehaviorTree ID="T"><B name="b"/></BehaviorTree></root>"""
    tree = load_tree_string(xml)
    shorter = load_tree_string(xml.replace('<A name="a"/>', ""))
    assert "found no node" in (first_difference(tree, carve_nodes(shorter)) or "")
    other = load_tree_string(xml.replace('<SubTree ID="S"', '<SubTree ID="T"'))
    assert (first_difference(tree, carve_nodes(other)) or "").startswith("uid 2: expected SubTree S under uid 1")


@pytest.mark.parametrize(("text", "expected"), [("groot2://127.0.0.1:1700", ("127.0.0.1", 1700)),
                                                ("groot2://robot", ("robot", 1667)), ("robot:1800", ("robot", 1800))])
def test_an_address_is_groot2_host_and_port_the_port_1667_by_default(text: str, expected: tuple[str, int]) -> None:
    assert parse_address(text) == expected


@pytest.mark.parametrize("text", ["http://robot:80", "groot2://robot:99999", "groot2://:1667", ""])
def test_an_address_that_is_not_groot2_s_is_bad_input(text: str) -> None:
    with pytest.raises(CarveError):
        parse_address(text)
