"""The example plugin (examples/plugins/restore_config.py) through the command line:
ticked with scripted leaves, verified by the explicit engine and refused by the symbolic
ones, run with scripted skills and replayed, linted; and without the plugin, refused
with what to use."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from carve.cli import main

EXAMPLE = Path(__file__).parent.parent.parent / "examples/plugins"
TREE = str(EXAMPLE / "restore_config.xml")
PROPERTIES = str(EXAMPLE / "restore_config.yaml")
SCRIPT = str(EXAMPLE / "restore_config.script")
SOURCES = ["--plugin", str(EXAMPLE / "restore_config.py"), "--nodes", str(EXAMPLE / "restore_config.nodes.xml")]


def _verdicts(out: str) -> dict[str, str]:
    lines = [line.split() for line in out.splitlines() if line[:1].isupper() and "[" in line]
    return {words[1]: words[0] for words in lines}


def test_tick_runs_the_plugin_decorator_over_scripted_leaves(capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["tick", TREE, "--script", SCRIPT, "--ticks", "3", *SOURCES])
    out = capsys.readouterr().out.splitlines()
    assert code == 0
    assert out[1:] == ["1 RUNNING drive_door:R", "2 RUNNING drive_door:S drive_kitchen:R", "3 SUCCESS drive_kitchen:S"]


def test_the_explicit_engine_proves_the_restore_and_refutes_staying_slow(
        capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["verify", TREE, PROPERTIES, "--engine", "explicit", *SOURCES])
    out = capsys.readouterr().out
    assert code == 1
    assert _verdicts(out) == {"normal_speed_to_kitchen": "PROVED", "slow_until_kitchen": "VIOLATED",
                                   "resource_exclusion": "PROVED", "contract_preconditions": "PROVED"}
    # the counterexample shows the restore: slow mode ends when the drive to the door does
    assert "blackboard: slow=true (was false)" in out and "blackboard: slow=false (was true)" in out


def test_auto_decides_the_plugin_tree_with_the_explicit_engine(capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["verify", TREE, PROPERTIES, "--property", "normal_speed_to_kitchen", *SOURCES])
    assert code == 0 and "PROVED     normal_speed_to_kitchen  [auto:explicit" in capsys.readouterr().out


@pytest.mark.parametrize("engine", ["bmc", "kind", "pdr"])
def test_the_symbolic_engines_say_unknown_naming_the_plugin_node(engine: str,
                                                                 capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["verify", TREE, PROPERTIES, "--engine", engine, "--property", "normal_speed_to_kitchen", *SOURCES])
    out = capsys.readouterr().out
    assert code == 3
    assert out.startswith("UNKNOWN    normal_speed_to_kitchen")
    assert "the node type 'RestoreConfig' of the plugin " in out and "restore_config.py" in out
    assert "(no symbolic translation: the explicit engine decides it) (restore_speed, " in out
    assert "restore_config.xml:10)" in out


def test_symbolic_workers_in_other_processes_refuse_it_the_same_way(capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["verify", TREE, PROPERTIES, "--engine", "kind", "--jobs", "2", *SOURCES])
    assert code == 3
    assert set(_verdicts(capsys.readouterr().out).values()) == {"UNKNOWN"}


def test_run_with_scripted_skills_ticks_the_plugin_and_replays(tmp_path: Path,
                                                               capsys: pytest.CaptureFixture[str]) -> None:
    trace = tmp_path / "run.jsonl"
    code = main(["run", TREE, "--skills", "scripted", "--script", SCRIPT, "--properties", PROPERTIES,
                 "--trace-out", str(trace), *SOURCES])
    out = capsys.readouterr().out
    assert code == 0 and "SUCCESS after 3 ticks" in out and "0 violated" in out
    assert "satisfied contract:drive_door" in out and "satisfied contract:drive_kitchen" in out
    assert json.loads(trace.read_text().splitlines()[0])["tree"].endswith("restore_config.xml")
    assert main(["replay", str(trace), *SOURCES]) == 0
    assert "the run replays on the model carve verify checks: 3 ticks" in capsys.readouterr().out


def test_lint_and_show_load_the_plugin_tree(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["lint", TREE, *SOURCES]) == 0
    assert "restore_config.xml: ok: 7 nodes" in capsys.readouterr().out
    assert main(["show", TREE, *SOURCES]) == 0
    assert re.search(r'3 RestoreConfig "restore_speed" +entry=\{slow\} +line 10', capsys.readouterr().out)


def test_without_the_plugin_the_decorator_is_refused_saying_to_use_one(capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["tick", TREE, "--script", SCRIPT, "--ticks", "1"])
    err = capsys.readouterr().err
    assert code == 2 and "Traceback" not in err
    assert "restore_config.xml:10: error: unknown node type 'RestoreConfig' with children" in err
    assert "--plugin MODULE (or FILE.py)" in err and "carve.nodes" in err and "valid choices: " in err


def test_without_the_palette_a_mistyped_port_of_a_leaf_is_only_a_warning_of_the_tree_model(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # the palette is what makes the leaf's ports exact: the same tree without it loads
    tree = tmp_path / "t.xml"
    tree.write_text(Path(TREE).read_text().replace('target="door"', 'targt="door"'))
    assert main(["show", str(tree), "--plugin", SOURCES[1]]) == 0
    assert main(["show", str(tree), *SOURCES]) == 2
    err = capsys.readouterr().err
    assert "error: 'targt' is not a port of Drive" in err and "did you mean 'target'?" in err
    assert "valid choices: serverPort, target" in err


@pytest.mark.parametrize(("written", "said"), [
    ('entry="{slow}"', None),
    ('', "error: RestoreConfig needs the port 'entry'"),
    ('entry="{slow}" entri="{fast}"', "error: 'entri' is not a port of RestoreConfig"),
    ('entry="slow"', "error: the entry of restore_speed is not a blackboard entry"),
])
def test_the_plugin_nodes_ports_are_its_declared_ones(written: str, said: str | None, tmp_path: Path,
                                                      capsys: pytest.CaptureFixture[str]) -> None:
    tree = tmp_path / "t.xml"
    tree.write_text(Path(TREE).read_text().replace('entry="{slow}"', written))
    code = main(["tick", str(tree), "--script", SCRIPT, "--ticks", "1", *SOURCES])
    err = capsys.readouterr().err
    if said is None:
        assert code == 0
        return
    assert code == 2 and f"{tree}:10: {said}" in err and "Traceback" not in err
    if "entri" in written:
        assert "valid choices: entry, node_name" in err
