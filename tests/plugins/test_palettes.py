"""Leaves from palettes (--nodes FILE.xml): known with exactly their ports (a port the model
does not declare is an error at the node, listing the declared ones), their defaults
applied; a file that is not a palette is a clear error; the refusals of unknown nodes say
what to use."""

from __future__ import annotations

from pathlib import Path

import pytest

from carve.cli import main

PALETTE = ('<root BTCPP_format="4">\n<TreeNodesModel>\n'
           '<Action ID="Say"><input_port name="text" default="hello"/></Action>\n'
           '<Condition ID="Heard"><input_port name="word"/></Condition>\n'
           '</TreeNodesModel>\n</root>\n')
TREE = ('<root BTCPP_format="4"><BehaviorTree ID="M">\n'
        '<Sequence><Heard name="heard" word="hi"/><Say name="say"/></Sequence>\n'
        '</BehaviorTree></root>\n')
CONTRACTS = ("world:\n  said: {type: enum, values: [nothing, hello, bye], initial: nothing}\n"
             "contracts:\n  Heard: {kind: condition}\n"
             "  Say:\n    kind: action\n    running: false\n    outcomes: [{status: SUCCESS, effects: {said: $text}}]\n")
PROPERTIES = "contracts: [c.yaml]\nproperties:\n  - name: greets\n    reachable: said == hello\n" \
             "  - name: never_bye\n    never: said == bye\n"


def _write(tmp_path: Path, name: str, text: str) -> str:
    (tmp_path / name).write_text(text)
    return str(tmp_path / name)


def _error(args: list[str], capsys: pytest.CaptureFixture[str]) -> str:
    assert main(args) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    return err


def test_a_palette_gives_the_leaves_their_defaults_in_verification(tmp_path: Path,
                                                                   capsys: pytest.CaptureFixture[str]) -> None:
    palette = _write(tmp_path, "palette.xml", PALETTE)
    tree = _write(tmp_path, "t.xml", TREE)
    _write(tmp_path, "c.yaml", CONTRACTS)
    properties = _write(tmp_path, "p.yaml", PROPERTIES)
    assert main(["verify", tree, properties, "--nodes", palette, "--engine", "explicit"]) == 0
    out = capsys.readouterr().out
    assert "REACHABLE  greets" in out and "PROVED     never_bye" in out


def test_a_leaf_that_only_a_palette_models_is_a_known_leaf_for_lint(tmp_path: Path,
                                                                    capsys: pytest.CaptureFixture[str]) -> None:
    palette = _write(tmp_path, "palette.xml", PALETTE)
    tree = _write(tmp_path, "t.xml", TREE)
    assert main(["lint", tree]) == 0
    assert "leaves without a model, behaviour from contracts or skills: Heard, Say" in capsys.readouterr().out
    assert main(["lint", tree, "--nodes", palette]) == 0
    assert "leaves without a model" not in capsys.readouterr().out


def test_a_port_the_palette_does_not_declare_is_an_error_listing_the_declared_ones(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    palette = _write(tmp_path, "palette.xml", PALETTE)
    tree = _write(tmp_path, "t.xml", TREE.replace('word="hi"', 'wrd="hi"'))
    err = _error(["show", tree, "--nodes", palette], capsys)
    assert err.startswith(f"{tree}:2: error: 'wrd' is not a port of Heard: its model in the palette given with "
                          f"--nodes ({palette}:4) does not declare it")
    assert "did you mean 'word'?" in err and "valid choices: word" in err


def test_a_palette_model_replaces_a_differing_model_of_the_tree_with_a_warning(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    palette = _write(tmp_path, "palette.xml", PALETTE)
    tree = _write(tmp_path, "t.xml", TREE.replace("</root>", '<TreeNodesModel><Action ID="Say"><input_port '
                                                   'name="words"/></Action></TreeNodesModel></root>'))
    assert main(["show", tree, "--nodes", palette]) == 0
    err = capsys.readouterr().err
    assert f"{tree}:3: warning: the model of Say is the one of the palette given with --nodes ({palette}:3)" in err
    assert "[model-from-palette]" in err


def test_two_palettes_that_model_one_leaf_differently_are_an_error(tmp_path: Path,
                                                                   capsys: pytest.CaptureFixture[str]) -> None:
    first = _write(tmp_path, "a.xml", PALETTE)
    second = _write(tmp_path, "b.xml", PALETTE.replace('name="word"', 'name="words"'))
    err = _error(["show", _write(tmp_path, "t.xml", TREE), "--nodes", first, "--nodes", second], capsys)
    assert f"{second}:4: error: two palettes model Heard differently (the first at {first}:4)" in err


@pytest.mark.parametrize(("text", "said"), [
    (TREE, "it defines the tree 'M'"),
    ('<root BTCPP_format="4"/>', "it models no node"),
    ("<robot name='r'/>", "the document element is not <root>"),
    ("contracts: {}\n", "malformed XML"),
])
def test_a_nodes_file_that_is_not_a_palette_is_a_clear_error(text: str, said: str, tmp_path: Path,
                                                             capsys: pytest.CaptureFixture[str]) -> None:
    nodes = _write(tmp_path, "nodes.xml", text)
    err = _error(["show", "trees/fetch_bottle.xml", "--nodes", nodes], capsys)
    assert f"error: {nodes} is not a palette of node models (a <root> with a <TreeNodesModel>" in err and said in err


def test_a_palette_that_models_a_control_node_still_needs_a_plugin(tmp_path: Path,
                                                                   capsys: pytest.CaptureFixture[str]) -> None:
    palette = _write(tmp_path, "palette.xml", PALETTE.replace("</TreeNodesModel>",
                                                              '<Control ID="RealParallel"/></TreeNodesModel>'))
    tree = _write(tmp_path, "t.xml", TREE.replace("Sequence", "RealParallel"))
    err = _error(["show", tree, "--nodes", palette], capsys)
    assert "unknown node type 'RealParallel' with children (RealParallel is modelled as a Control at " \
           f"{palette}:5: a model gives its ports, not how it ticks)" in err
    assert "--plugin MODULE" in err and "did you mean 'Parallel'?" in err


def test_a_childless_node_modelled_as_a_decorator_says_how_to_declare_a_leaf(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    tree = _write(tmp_path, "t.xml", TREE.replace('<Say name="say"/>', '<Decorator ID="BB_Precondition"/>'))
    err = _error(["show", tree], capsys)
    assert "Decorator node 'BB_Precondition' has no children" in err
    assert "--plugin MODULE" in err and "<TreeNodesModel> (<Action ID=\"...\">)" in err and "--nodes FILE.xml" in err
