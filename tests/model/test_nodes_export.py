"""``carve nodes export``: carve's node library and contracts as a TreeNodesModel file for Groot2."""

from __future__ import annotations

import argparse
from pathlib import Path

import pytest
from lxml import etree

from carve.cli import build_parser, main
from carve.model import nav2
from carve.model.contracts_yaml import load_contracts
from carve.model.ir import NodeModel, PortModel
from carve.model.nodes_model_export import contract_models, library_models, models_xml
from carve.model.xml_loader import load_models_file, load_tree

SEED_CONTRACTS = Path(__file__).resolve().parents[2] / "carve" / "skills" / "contracts" / "seed.yaml"

SMALL_CONTRACTS = """\
world:
  door: {type: enum, values: [open, closed], initial: closed}
  at: {type: enum, values: [hall, room], initial: hall}
contracts:
  OpenDoor:
    kind: action
    description: Opens the door <for> "$side" & more.
    resources: [$arm]
    running: {min_ticks: 1, max_ticks: 3}
    outcomes:
      - status: SUCCESS
        effects: {door: open}
      - FAILURE
  IsDoorOpen:
    kind: condition
    returns: door == open
  Enter:
    kind: action
    requires: door == $expected
    running: false
    outcomes:
      - status: SUCCESS
        when: ${target} != at
        effects: {at: $target}
"""

#: What the export of SMALL_CONTRACTS alone must be, byte for byte.
GOLDEN = """\
<?xml version="1.0" encoding="UTF-8"?>
<root BTCPP_format="4">
  <TreeNodesModel>
    <Action ID="Enter">
      <input_port name="expected"/>
      <input_port name="target"/>
    </Action>
    <Condition ID="IsDoorOpen"/>
    <Action ID="OpenDoor">
      <input_port name="arm"/>
      <description>Opens the door &lt;for&gt; "$side" &amp; more.</description>
    </Action>
  </TreeNodesModel>
</root>
"""


def _written(tmp_path: Path, text: str, name: str = "contracts.yaml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def test_a_small_contracts_file_exports_as_the_golden_file(tmp_path: Path) -> None:
    models = contract_models(load_contracts(_written(tmp_path, SMALL_CONTRACTS)))
    assert models_xml(models) == GOLDEN


def _loaded_back(tmp_path: Path, text: str) -> dict[str, NodeModel]:
    """The models a tree sees that includes ``text`` as its node models file."""
    (tmp_path / "nodes.xml").write_text(text)
    format_ = etree.fromstring(text.encode()).get("BTCPP_format")
    tree_file = tmp_path / "tree.xml"
    tree_file.write_text(f'<root BTCPP_format="{format_}"><include path="nodes.xml"/>'
                         '<BehaviorTree ID="T"><AlwaysSuccess/></BehaviorTree></root>')
    return {model.id: model for model in load_tree(tree_file).models}


def _ports(model: NodeModel) -> set[PortModel]:
    return set(model.ports)


@pytest.mark.parametrize("version", [3, 4])
def test_the_export_loads_back_with_the_same_ports(tmp_path: Path, version: int) -> None:
    models = library_models(version, include_builtin=True) + contract_models(load_contracts(SEED_CONTRACTS))
    back = _loaded_back(tmp_path, models_xml(models, version))
    assert set(back) == {model.id for model in models}
    for model in models:
        assert back[model.id].category is model.category, model.id
        assert _ports(back[model.id]) == _ports(model), model.id


def test_the_export_is_a_models_file_carve_lint_accepts_without_warnings(tmp_path: Path) -> None:
    path = tmp_path / "nodes.xml"
    models = library_models(4, include_builtin=True) + contract_models(load_contracts(SEED_CONTRACTS))
    path.write_text(models_xml(models))
    loaded = load_models_file(path)
    assert loaded is not None and loaded.warnings == ()
    assert set(loaded.models) == {model.id for model in models}


def test_bt_cpp_builtins_are_left_out_unless_asked_and_nav2_nodes_are_in() -> None:
    plain = {model.id for model in library_models(4)}
    assert plain == {spec.id for spec in nav2.SPECS}
    with_builtins = {model.id for model in library_models(4, include_builtin=True)}
    assert {"Sequence", "Fallback", "Repeat", "LoopInt", "Script"} <= with_builtins
    assert "SubTree" not in with_builtins and "SequenceStar" not in with_builtins  # an old name of SequenceWithMemory


def test_each_format_exports_the_builtins_of_its_bt_cpp() -> None:
    v3 = {model.id: model for model in library_models(3, include_builtin=True)}
    v4 = {model.id: model for model in library_models(4, include_builtin=True)}
    assert "SequenceStar" in v3 and "SequenceWithMemory" not in v3 and "Script" not in v3
    assert "BlackboardCheckInt" in v3 and "BlackboardCheckInt" not in v4
    assert {p.name for p in v3["Parallel"].ports} >= {"success_threshold", "failure_threshold"}
    assert {p.name for p in v4["Parallel"].ports} == {"success_count", "failure_count"}


def test_ports_are_written_with_their_type_default_and_description_inputs_first() -> None:
    text = models_xml(library_models(4, include_builtin=True), 4)
    root = etree.fromstring(text.encode())
    loop = root.find("TreeNodesModel/Decorator[@ID='LoopInt']")
    assert loop is not None
    assert [(port.tag, port.get("name")) for port in loop if port.tag != "description"] == \
        [("input_port", "if_empty"), ("output_port", "value"), ("inout_port", "queue")]
    if_empty = loop.find("input_port[@name='if_empty']")
    assert if_empty is not None and (if_empty.get("type"), if_empty.get("default")) == ("NodeStatus", "SUCCESS")
    assert if_empty.text and "SKIPPED" in if_empty.text
    ids = [entry.get("ID") or "" for entry in root.iterfind("TreeNodesModel/*")]
    assert ids == sorted(ids) and len(ids) > 40


def test_a_contract_reading_a_port_in_any_of_its_texts_declares_it(tmp_path: Path) -> None:
    text = """\
world:
  flag_a: {type: bool, initial: false}
contracts:
  Everything:
    kind: action
    requires: $req
    resources: ["${res}"]
    running: {}
    outcomes:
      - status: SUCCESS
        when: $when_port
        effects: {"${target}_a": $value}
    on_halt: {"${halted}_a": false}
"""
    (model,) = contract_models(load_contracts(_written(tmp_path, text)))
    assert [p.name for p in model.ports] == ["req", "res", "when_port", "target", "value", "halted"]
    assert all(p.direction == "input" and p.type is None and p.default is None for p in model.ports)


def test_carve_nodes_export_writes_the_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    contracts = _written(tmp_path, SMALL_CONTRACTS)
    out = tmp_path / "nodes.xml"
    assert main(["nodes", "export", "--contracts", str(contracts), "-o", str(out)]) == 0
    written = out.read_text()
    assert written.endswith("  </TreeNodesModel>\n</root>\n") and '<Action ID="OpenDoor">' in written
    assert '<Decorator ID="RateController">' in written and 'ID="Sequence"' not in written
    assert "the models of 12 node types" in capsys.readouterr().err


def test_carve_nodes_export_takes_the_installed_seed_contracts_and_writes_to_standard_output(
        capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["nodes", "export", "--contracts", "carve:skills/contracts/seed.yaml", "--include-builtin",
                 "--semantics", "3"]) == 0
    printed = capsys.readouterr().out
    assert printed.startswith('<?xml version="1.0" encoding="UTF-8"?>\n<root BTCPP_format="3">')
    assert '<Action ID="GoTo">' in printed and '<Control ID="SequenceStar"/>' in printed


def test_carve_nodes_export_of_a_missing_contracts_file_is_bad_input(tmp_path: Path,
                                                                    capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["nodes", "export", "--contracts", str(tmp_path / "nope.yaml")]) == 2
    assert "nope.yaml' does not exist" in capsys.readouterr().err


def test_every_argument_of_carve_nodes_export_has_help_text() -> None:
    def subcommands(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
        action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
        return dict(action.choices)

    nodes = subcommands(build_parser())["nodes"]
    export = subcommands(nodes)["export"]
    assert [a.dest for parser in (nodes, export) for a in parser._actions if not a.help] == []
