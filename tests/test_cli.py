"""The command line: tick, lint and show, help for every argument, and errors that never become
tracebacks."""

from __future__ import annotations

import argparse
from pathlib import Path

import pytest
import yaml

from carve.cli import build_parser, main

ROOT = Path(__file__).parent.parent
CASE = ROOT / "tests/conformance/core/case001_0000"


V3_CASE = ROOT / "tests/conformance/v3/case201_0003"


def test_tick_prints_exactly_the_reference_trace(capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["tick", f"{CASE}.xml", "--script", f"{CASE}.script", "--ticks", "4", "--exactly"])
    expected = [line for line in Path(f"{CASE}.exactly.trace").read_text().splitlines() if not line.startswith("#")]
    first, *lines = capsys.readouterr().out.splitlines()
    assert code == 0 and lines == expected
    assert first == '# BT.CPP 4.10 semantics (BTCPP_format="4"), tickExactlyOnce'


def test_tick_gives_a_file_without_btcpp_format_bt_cpp_3_8s_semantics_and_tick_root(
        capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["tick", f"{V3_CASE}.xml", "--script", f"{V3_CASE}.script", "--ticks", "7"])
    expected = [line for line in Path(f"{V3_CASE}.v3.trace").read_text().splitlines() if not line.startswith("#")]
    first, *lines = capsys.readouterr().out.splitlines()
    assert code == 0 and lines == expected
    assert first == '# BT.CPP 3.8 semantics (a BT.CPP 3 file: BTCPP_format absent or "3"), tickRoot'


def test_semantics_4_ticks_a_v3_file_as_bt_cpp_4_10_does(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # the issue's example: 4.10's SequenceWithMemory yields, and the ReactiveFallback re-checks
    tree = tmp_path / "v3.xml"
    tree.write_text('<root main_tree_to_execute="M"><BehaviorTree ID="M"><ReactiveFallback><C1 name="cond"/>'
                    '<SequenceStar><A1 name="a"/><A2 name="b"/><A3 name="c"/></SequenceStar></ReactiveFallback>'
                    '</BehaviorTree></root>')
    script = tmp_path / "v3.script"
    script.write_text("cond: F, S\na: S\nb: S\nc: R\n")
    assert main(["tick", str(tree), "--script", str(script), "--ticks", "1"]) == 0
    assert capsys.readouterr().out.splitlines()[1:] == ["1 RUNNING cond:F a:S b:S c:R"]
    assert main(["tick", str(tree), "--script", str(script), "--ticks", "1", "--semantics", "4"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out == ["# BT.CPP 4.10 semantics (--semantics 4), tickOnce", "1 SUCCESS cond:F a:S / cond:S"]


def test_tick_exactly_once_on_a_v3_file_is_an_error_naming_tick_root(capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["tick", f"{V3_CASE}.xml", "--script", f"{V3_CASE}.script", "--ticks", "1", "--exactly"])
    err = capsys.readouterr().err
    assert code == 2 and "BT.CPP 3.8 has no tickExactlyOnce" in err and "root (tickRoot)" in err
    assert "Traceback" not in err


def test_tick_on_the_mission_with_scripted_skills(capsys: pytest.CaptureFixture[str]) -> None:
    tree, script = ROOT / "trees/fetch_bottle.xml", ROOT / "trees/fetch_bottle.script"
    assert main(["tick", str(tree), "--script", str(script), "--ticks", "6"]) == 0
    assert capsys.readouterr().out.splitlines()[1:] == [
        "1 RUNNING bottle_found:F find_bottle:R",
        "2 RUNNING find_bottle:S mark_found:S go_kitchen:R",
        "3 RUNNING go_kitchen:R",
        "4 RUNNING go_kitchen:S grasp_right:R",
        "5 RUNNING grasp_right:F grasp_left:R",
        "6 SUCCESS grasp_left:S",
    ]


def test_lint_reports_a_bad_tree_with_exit_code_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "bad.xml"
    bad.write_text('<root BTCPP_format="4"><BehaviorTree ID="M"><Inverter/></BehaviorTree></root>')
    assert main(["lint", str(bad)]) == 2
    err = capsys.readouterr().err
    assert f"{bad}:1: error:" in err and "Traceback" not in err


def test_lint_accepts_the_mission_and_names_its_external_leaves(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["lint", str(ROOT / "trees/fetch_bottle.xml")]) == 0
    assert "ok: 12 nodes" in capsys.readouterr().out


def test_show_prints_an_outline_with_uids_and_lines(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["show", str(ROOT / "trees/fetch_bottle.xml")]) == 0
    out = capsys.readouterr().out
    assert '10 Grasp "grasp_right"' in out and "line 18" in out


def test_a_missing_file_is_a_clear_error_not_a_traceback(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["show", "no/such/tree.xml"]) == 2
    assert "cannot read the tree file" in capsys.readouterr().err


def test_enum_on_the_command_line_gives_scripts_a_value_bt_cpp_registers_in_cpp(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    tree = tmp_path / "enum.xml"
    tree.write_text('<root BTCPP_format="4"><BehaviorTree ID="M"><Sequence><Script code="color := RED"/>'
                    '<ScriptCondition code="color == 1"/><A1 name="a"/></Sequence></BehaviorTree></root>')
    script = tmp_path / "enum.script"
    script.write_text("a: S\n")
    assert main(["tick", str(tree), "--script", str(script), "--ticks", "1", "--enum", "RED=1"]) == 0
    assert capsys.readouterr().out.splitlines()[1:] == ["1 SUCCESS a:S"]
    assert main(["tick", str(tree), "--script", str(script), "--ticks", "1", "--enum", "RED"]) == 2
    err = capsys.readouterr().err
    assert "--enum takes NAME=VALUE" in err and "Traceback" not in err


def _commands() -> dict[str, argparse.ArgumentParser]:
    parser = build_parser()
    subparsers = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return {"carve": parser, **{f"carve {name}": sub for name, sub in subparsers.choices.items()}}


def test_every_command_and_every_argument_has_help_text() -> None:
    missing = [f"{command} {action.dest}" for command, parser in _commands().items()
               for action in parser._actions if not action.help]
    assert missing == []
    assert all(parser.description for command, parser in _commands().items() if command != "carve")


def test_help_never_points_into_source_files(capsys: pytest.CaptureFixture[str]) -> None:
    texts = [parser.format_help() for parser in _commands().values()]
    with pytest.raises(SystemExit):
        main(["skills", "serve", "--help"])
    texts.append(capsys.readouterr().out)
    assert [line for text in texts for line in text.splitlines() if ".py" in line] == []


ROS_FILES = {
    "package.xml": '<?xml version="1.0"?>\n<package format="3"><name>demo</name><version>0.1.0</version></package>',
    "robot.urdf": '<robot name="r"><link name="base"/></robot>',
    "bringup.launch.xml": '<launch><node pkg="demo" exec="demo"/></launch>',
}


def test_lint_only_bt_skips_xml_files_that_are_not_behavior_trees_with_a_note(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    for name, text in ROS_FILES.items():
        (tmp_path / name).write_text(text)
    assert main(["lint", "--only-bt", *(str(tmp_path / name) for name in ROS_FILES)]) == 0
    out, err = capsys.readouterr()
    assert out == ""
    assert f"{tmp_path / 'package.xml'}: skipped: not a BehaviorTree.CPP file (its document element is <package>" in err
    assert "<robot>" in err and "<launch>" in err
    assert main(["lint", str(tmp_path / "package.xml")]) == 2  # without --only-bt it is an error, as before


def test_lint_only_bt_still_lints_every_kind_of_behavior_tree_file(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    models = tmp_path / "models.xml"  # Groot's file of node models: no tree, still checked
    models.write_text('<root BTCPP_format="4"><TreeNodesModel><Action ID="GoTo"><input_port name="goal"/></Action>'
                      '<Bogus/></TreeNodesModel></root>')
    v4, v3 = ROOT / "trees/fetch_bottle.xml", ROOT / "trees/v3/guarded_sequence.xml"
    assert main(["lint", "--only-bt", str(v4), str(v3), str(models)]) == 0
    out = capsys.readouterr().out
    assert f"{v4}: ok: 12 nodes" in out and f"{v3}: ok: 6 nodes" in out
    assert f"{models}: ok: models of 1 node, no tree" in out and "<Bogus> in <TreeNodesModel> is skipped" in out
    broken = tmp_path / "broken.xml"  # not XML past its <root>: a tree with a typo, linted, not skipped
    broken.write_text('<root BTCPP_format="4"><BehaviorTree ID="M"><Sequence></BehaviorTree></root>')
    assert main(["lint", "--only-bt", str(broken)]) == 2
    assert "malformed XML" in capsys.readouterr().err


def test_the_pre_commit_hook_lints_with_only_bt() -> None:
    hooks = {hook["id"]: hook for hook in yaml.safe_load((ROOT / ".pre-commit-hooks.yaml").read_text())}
    assert hooks["carve-lint"]["entry"] == "carve lint --only-bt"


def test_run_refuses_an_output_it_cannot_write_before_it_starts(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    tree = str(ROOT / "trees/fetch_bottle.xml")
    (tmp_path / "a_file").write_text("")
    cases = {("--plot", str(tmp_path / "missing/plot.png")): "the directory",
             ("--trace-out", str(tmp_path)): "it is a directory",
             ("--record", str(tmp_path / "a_file/frames")): "is a file, not a directory"}
    for (option, path), why in cases.items():
        assert main(["run", tree, option, path]) == 2
        out, err = capsys.readouterr()
        assert f"error: {option} {path}: cannot write the file: " in err and why in err and out == ""


def test_a_bug_in_carve_exits_4_with_the_traceback_never_1_which_reads_as_violated(
        capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> None:
    import carve.batch.session

    def broken(*_: object, **__: object) -> None:
        raise ZeroDivisionError("a slip")

    monkeypatch.setattr(carve.batch.session, "verify_all", broken)
    assert main(["verify", str(ROOT / "trees/fetch_bottle.xml"), str(ROOT / "properties/fetch_bottle.yaml")]) == 4
    err = capsys.readouterr().err
    assert "Traceback" in err and "ZeroDivisionError: a slip" in err
    assert "internal error (ZeroDivisionError): a bug in carve, not in the input; nothing was decided" in err
