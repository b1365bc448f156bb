"""Bad trees are rejected with file:line, what was expected, what was found, the choices."""

from __future__ import annotations

from pathlib import Path

import pytest

from carve.errors import CarveError
from carve.model.xml_loader import load_tree


def _write(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def _error(path: Path) -> str:
    with pytest.raises(CarveError) as info:
        load_tree(path)
    return str(info.value)


def test_malformed_xml_reports_the_line_and_column(tmp_path: Path) -> None:
    path = _write(tmp_path, "bad.xml", '<root BTCPP_format="4">\n  <BehaviorTree ID="Main">\n    <Sequence>\n  </BehaviorTree>\n</root>\n')
    message = _error(path)
    assert message.startswith(f"{path}:4:") and "malformed XML" in message


def test_malformed_xml_points_the_caret_at_the_offending_character(tmp_path: Path) -> None:
    path = _write(tmp_path, "bad.xml", '<root BTCPP_format="4">\n<BehaviorTree ID="M"><A x=1/></BehaviorTree></root>\n')
    with pytest.raises(CarveError) as info:
        load_tree(path)
    location = info.value.location
    assert location is not None and (location.line, location.column) == (2, 27)
    assert '<BehaviorTree ID="M"><A x=1/>'[location.column - 1] == "1"


def test_unknown_main_tree_suggests_the_closest_tree_id(tmp_path: Path) -> None:
    path = _write(tmp_path, "t.xml", '<root BTCPP_format="4" main_tree_to_execute="Mian">'
                                     '<BehaviorTree ID="Main"><AlwaysSuccess/></BehaviorTree>'
                                     '<BehaviorTree ID="Other"><AlwaysSuccess/></BehaviorTree></root>')
    message = _error(path)
    assert "unknown tree" in message and "did you mean 'Main'?" in message and "valid choices: Main, Other" in message


def test_several_trees_without_main_tree_to_execute_is_an_error_listing_them(tmp_path: Path) -> None:
    path = _write(tmp_path, "t.xml", '<root BTCPP_format="4"><BehaviorTree ID="A"><AlwaysSuccess/></BehaviorTree>'
                                     '<BehaviorTree ID="B"><AlwaysSuccess/></BehaviorTree></root>')
    message = _error(path)
    assert "main_tree_to_execute" in message and "valid choices: A, B" in message


def test_subtree_with_an_unknown_id_names_the_line_and_the_trees(tmp_path: Path) -> None:
    path = _write(tmp_path, "t.xml", '<root BTCPP_format="4" main_tree_to_execute="Main">\n'
                                     '<BehaviorTree ID="Main">\n<SubTree ID="Grasp"/>\n</BehaviorTree>\n'
                                     '<BehaviorTree ID="GraspBottle"><AlwaysSuccess/></BehaviorTree>\n</root>')
    message = _error(path)
    assert message.startswith(f"{path}:3:") and "unknown tree 'Grasp'" in message
    assert "did you mean 'GraspBottle'?" in message


def test_recursive_subtree_is_an_error_showing_the_cycle(tmp_path: Path) -> None:
    path = _write(tmp_path, "t.xml", '<root BTCPP_format="4" main_tree_to_execute="A">'
                                     '<BehaviorTree ID="A"><SubTree ID="B"/></BehaviorTree>'
                                     '<BehaviorTree ID="B"><SubTree ID="A"/></BehaviorTree></root>')
    assert "recursive SubTree" in _error(path) and "A -> B -> A" in _error(path)


def test_recursive_include_is_an_error(tmp_path: Path) -> None:
    _write(tmp_path, "a.xml", '<root BTCPP_format="4" main_tree_to_execute="A"><include path="b.xml"/>'
                              '<BehaviorTree ID="A"><AlwaysSuccess/></BehaviorTree></root>')
    _write(tmp_path, "b.xml", '<root BTCPP_format="4"><include path="a.xml"/></root>')
    assert "recursive include" in _error(tmp_path / "a.xml")


def test_include_brings_in_trees_from_another_file(tmp_path: Path) -> None:
    _write(tmp_path, "main.xml", '<root BTCPP_format="4" main_tree_to_execute="Main"><include path="sub/lib.xml"/>'
                                 '<BehaviorTree ID="Main"><SubTree ID="Lib"/></BehaviorTree></root>')
    (tmp_path / "sub").mkdir()
    _write(tmp_path, "sub/lib.xml", '<root BTCPP_format="4">\n<BehaviorTree ID="Lib">\n<Grab/>\n</BehaviorTree></root>')
    tree = load_tree(tmp_path / "main.xml")
    grab = tree.nodes[-1]
    assert grab.id == "Grab" and grab.location.file.endswith("lib.xml") and grab.location.line == 3


def test_undeclared_port_of_a_builtin_node_lists_its_ports(tmp_path: Path) -> None:
    path = _write(tmp_path, "t.xml", '<root BTCPP_format="4"><BehaviorTree ID="M">\n'
                                     '<Repeat num_cycle="3"><AlwaysSuccess/></Repeat></BehaviorTree></root>')
    message = _error(path)
    assert message.startswith(f"{path}:2:") and "'num_cycle' is not a port of Repeat" in message
    assert "did you mean 'num_cycles'?" in message


def test_a_port_that_the_model_of_a_leaf_does_not_declare_is_a_warning_with_the_closest_port(tmp_path: Path) -> None:
    # BT.CPP checks ports against the C++ registration, not against <TreeNodesModel>.
    path = _write(tmp_path, "t.xml", '<root BTCPP_format="4"><BehaviorTree ID="M"><GoTo targt="kitchen"/>'
                                     '</BehaviorTree><TreeNodesModel><Action ID="GoTo"><input_port name="target"/>'
                                     '</Action></TreeNodesModel></root>')
    tree = load_tree(path)
    assert [w.rule for w in tree.warnings] == ["port-not-in-model"]
    assert "did you mean 'target'?" in str(tree.warnings[0]) and str(tree.warnings[0]).startswith(f"{path}:1: warning:")
    assert tree.root.port("targt") is not None


def test_a_decorator_with_two_children_is_an_error(tmp_path: Path) -> None:
    path = _write(tmp_path, "t.xml", '<root BTCPP_format="4"><BehaviorTree ID="M">'
                                     '<Inverter><AlwaysSuccess/><AlwaysFailure/></Inverter></BehaviorTree></root>')
    message = _error(path)
    assert "Inverter takes exactly 1 child" in message and "found: 2 children" in message


def test_an_unknown_node_with_children_is_an_error_naming_it_and_saying_how_to_supply_one(tmp_path: Path) -> None:
    path = _write(tmp_path, "t.xml", '<root BTCPP_format="4"><BehaviorTree ID="M">'
                                     '<Sequense><AlwaysSuccess/></Sequense></BehaviorTree></root>')
    message = _error(path)
    assert "unknown node type 'Sequense' with children" in message and "did you mean 'Sequence'?" in message
    assert "--plugin MODULE" in message and "carve.nodes" in message


def test_an_unknown_leaf_loads_as_an_external_leaf_with_its_ports(tmp_path: Path) -> None:
    path = _write(tmp_path, "t.xml", '<root BTCPP_format="4"><BehaviorTree ID="M">'
                                     '<Sequence><GoTo target="kitchen"/><Action ID="Grasp" arm="{arm}"/></Sequence>'
                                     '</BehaviorTree></root>')
    tree = load_tree(path)
    assert [n.id for n in tree.nodes] == ["Sequence", "GoTo", "Grasp"]
    assert tree.nodes[2].port("arm").key == "arm"  # type: ignore[union-attr]


def test_a_script_error_points_into_the_attribute(tmp_path: Path) -> None:
    path = _write(tmp_path, "t.xml", '<root BTCPP_format="4"><BehaviorTree ID="M">\n'
                                     '<Script code="x := "/></BehaviorTree></root>')
    message = _error(path)
    assert f"{path}:2:" in message and "expected an expression" in message


def test_uids_follow_behaviortree_cpp_depth_first_order_through_subtrees(tmp_path: Path) -> None:
    path = _write(tmp_path, "t.xml", '<root BTCPP_format="4" main_tree_to_execute="M"><BehaviorTree ID="M">'
                                     '<Sequence><SubTree ID="S"/><A name="after"/></Sequence></BehaviorTree>'
                                     '<BehaviorTree ID="S"><Fallback><A name="x"/><A name="y"/></Fallback>'
                                     '</BehaviorTree></root>')
    tree = load_tree(path)
    assert [(n.uid, n.name) for n in tree.nodes] == [
        (1, "Sequence"), (2, "S"), (3, "Fallback"), (4, "x"), (5, "y"), (6, "after")]
