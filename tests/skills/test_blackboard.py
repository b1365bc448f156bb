"""The blackboard service: its .ini files, its data methods and its condition leaves."""

from __future__ import annotations

from pathlib import Path

import pytest

from carve.errors import CarveError
from carve.skills.blackboard import BlackboardServer, load_ini, parse_ini
from carve.skills.interface import BT_FAILURE, BT_SUCCESS, NODE_ID_PARAM, SkillError, error_message, thrift


def test_ini_accepts_key_equals_value_and_carves_key_space_value() -> None:
    assert parse_ini("[bottle]\nfound = false\n[kitchen]\nreachable true\ndoor=open\n") == {
        "bottle": {"found": "false"}, "kitchen": {"reachable": "true", "door": "open"}}


def test_ini_has_comments_quotes_and_case_sensitive_keys() -> None:
    text = """
        # a comment
        ; another
        // and CARVE's
        [Bottle]   # inline, after a space
        Found = false   ; inline
        pose "1.0 2.0 # not a comment"
        empty = ""
        url = http://host/path
    """
    assert parse_ini(text) == {"Bottle": {"Found": "false", "pose": "1.0 2.0 # not a comment", "empty": "",
                                          "url": "http://host/path"}}


@pytest.mark.parametrize("text, line, message", [
    ("found = false\n", 1, "a property before any [target] section"),
    ("[bottle]\n[bottle\n", 2, "malformed section header"),
    ("[bottle]\n[ ]\n", 2, "malformed section header"),
    ("[bottle]\nfound\n", 2, "malformed line"),
    ("[bottle]\nfound =\n", 2, "a property without a value"),
    ("[bottle]\nfound # no value\n", 2, "a property without a value"),
    ("[bottle]\nfound = false\nfound true\n", 3, "'found' is given twice in [bottle] (first at line 2)"),
    ("[bottle]\n\n[bottle]\n", 3, "the target [bottle] is given twice (first at line 1)"),
    ('[bottle]\npose "1 2\n', 2, "malformed quoted value"),
    ('[bottle]\npose "1 2" 3\n', 2, "malformed quoted value"),
])
def test_a_malformed_ini_is_a_carve_error_at_its_file_and_line(tmp_path: Path, text: str, line: int,
                                                               message: str) -> None:
    path = tmp_path / "board.ini"
    path.write_text(text)
    with pytest.raises(CarveError) as error:
        BlackboardServer(ini=path)
    assert error.value.location is not None
    assert (error.value.location.file, error.value.location.line) == (str(path), line)
    assert error.value.message == message
    assert str(error.value).startswith(f"{path}:{line}:")


def test_a_missing_ini_file_is_a_carve_error_naming_it(tmp_path: Path) -> None:
    with pytest.raises(CarveError, match="cannot read the blackboard file: No such file"):
        load_ini(tmp_path / "nope.ini")


def test_set_data_merges_fields_and_reset_data_restores_the_initial_contents(tmp_path: Path) -> None:
    path = tmp_path / "board.ini"
    path.write_text("[bottle]\nfound = false\ncolour red\n")
    board = BlackboardServer({"cup": {"found": "true"}}, ini=path)
    assert board.listTarget() == ["bottle", "cup"]
    assert board.setData("bottle", {"found": "true", "pose": "1 2 3"}) is True
    assert board.getData("bottle") == {"found": "true", "colour": "red", "pose": "1 2 3"}
    board.setData("table", {"height": "0.8"})
    board.clearData("cup")
    assert board.listTarget() == ["bottle", "table"]
    board.resetData()
    assert board.getData("bottle") == {"found": "false", "colour": "red"}
    assert board.listTarget() == ["bottle", "cup"]
    board.clearAll()
    assert board.listTarget() == [] and board.getData("bottle") == {}


def tick(board: BlackboardServer, node_id: str, target: str = "bottle", flag: str = "found") -> int:
    return board.request_tick(thrift.ActionID(target, "", 3), {NODE_ID_PARAM: node_id, "flag": flag})


def test_condition_leaves_check_set_and_reset_a_flag() -> None:
    board = BlackboardServer({"bottle": {"found": "false"}})
    assert tick(board, "CheckCondition") == BT_FAILURE
    assert tick(board, "SetCondition") == BT_SUCCESS
    assert board.getData("bottle") == {"found": "true"}
    assert tick(board, "CheckCondition") == BT_SUCCESS
    assert tick(board, "ResetCondition") == BT_SUCCESS
    assert tick(board, "CheckCondition") == BT_FAILURE
    assert tick(board, "CheckCondition", target="unknown") == BT_FAILURE


@pytest.mark.parametrize("node_id, target, flag, expected", [
    ("GoTo", "bottle", "found", "blackboard answers CheckCondition, SetCondition, ResetCondition, not 'GoTo'"),
    ("SetCondition", "bottle", "", "SetCondition needs the ports target and flag (target='bottle', flag='')"),
    ("CheckCondition", "", "found", "CheckCondition needs the ports target and flag (target='', flag='found')"),
])
def test_a_condition_leaf_of_another_type_or_without_its_ports_is_a_skill_error(node_id: str, target: str,
                                                                                flag: str, expected: str) -> None:
    with pytest.raises(SkillError) as error:
        tick(BlackboardServer(), node_id, target, flag)
    assert error_message(error.value) == expected
