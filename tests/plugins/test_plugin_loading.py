"""Plugins found by --plugin (a module or a file) and by the carve.nodes entry points; every
way one fails is an error naming the plugin, at its line, with no traceback; and one
command's plugins are gone after it."""

from __future__ import annotations

import sys
import textwrap
from pathlib import Path

import pytest

from carve.cli import main
from carve.model import registry
from carve.plugins import node_sources
from carve.runtime.registry import runner_factory

#: A plugin with a control node that ticks its children in turn, one per tick.
TAKE_TURNS = '''
from carve.plugins import FAILURE, IDLE, RUNNING, SKIPPED, SUCCESS, NodeType, Runner, input_port


class TakeTurnsRunner(Runner):
    """Each tick ticks the next child; the node returns what it returns."""

    has_memory = True
    __slots__ = ()

    def initial_memory(self):
        return 0

    def tick(self):
        turn = self.m.memory[self.uid]
        result = self.children[turn].execute()
        if result in (SUCCESS, FAILURE, SKIPPED):
            self.reset_children()
            self.m.memory[self.uid] = (turn + 1) % len(self.children)
        return result

    def halt(self):
        self.m.memory[self.uid] = 0
        super().halt()


CARVE_NODES = [NodeType(id="TakeTurns", category="control", runner=TakeTurnsRunner, children=(2, None),
                        ports=[input_port("label", "turns")])]
'''
TREE = ('<root BTCPP_format="4"><BehaviorTree ID="M">\n'
        '<TakeTurns name="turns"><A name="a"/><B name="b"/></TakeTurns>\n'
        '</BehaviorTree></root>\n')


def _files(tmp_path: Path, plugin: str = TAKE_TURNS, name: str = "take_turns.py") -> tuple[str, str, str]:
    (tmp_path / name).write_text(textwrap.dedent(plugin))
    (tmp_path / "t.xml").write_text(TREE)
    (tmp_path / "t.script").write_text("a: S\nb: F\n")
    return str(tmp_path / name), str(tmp_path / "t.xml"), str(tmp_path / "t.script")


def _error(args: list[str], capsys: pytest.CaptureFixture[str]) -> str:
    assert main(args) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    return err


def test_a_plugin_file_adds_a_control_node_that_tick_runs(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    plugin, tree, script = _files(tmp_path)
    assert main(["tick", tree, "--script", script, "--ticks", "3", "--plugin", plugin]) == 0
    assert capsys.readouterr().out.splitlines()[1:] == ["1 SUCCESS a:S", "2 FAILURE b:F", "3 SUCCESS a:S"]


def test_a_plugin_module_on_the_python_path_is_found_by_name(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                             capsys: pytest.CaptureFixture[str]) -> None:
    _, tree, script = _files(tmp_path, name="turns_by_name.py")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.delitem(sys.modules, "turns_by_name", raising=False)
    assert main(["tick", tree, "--script", script, "--ticks", "2", "--plugin", "turns_by_name"]) == 0
    assert capsys.readouterr().out.splitlines()[1:] == ["1 SUCCESS a:S", "2 FAILURE b:F"]


def test_an_installed_entry_point_plugin_is_used_without_an_option(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                                   capsys: pytest.CaptureFixture[str]) -> None:
    _, tree, script = _files(tmp_path, name="installed_turns.py")
    info = tmp_path / "installed_turns-1.0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: installed-turns\nVersion: 1.0\n")
    (info / "entry_points.txt").write_text("[carve.nodes]\nturns = installed_turns:CARVE_NODES\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.delitem(sys.modules, "installed_turns", raising=False)
    assert main(["tick", tree, "--script", script, "--ticks", "1"]) == 0
    assert capsys.readouterr().out.splitlines()[1:] == ["1 SUCCESS a:S"]
    with node_sources() as sources:
        assert [(p.name, p.origin) for p in sources.plugins] == [
            ("turns", "entry point carve.nodes: turns = installed_turns:CARVE_NODES, of installed-turns")]


def test_a_commands_plugin_nodes_are_unknown_again_after_it(tmp_path: Path) -> None:
    plugin, _, _ = _files(tmp_path)
    with node_sources([plugin]):
        assert registry.lookup("TakeTurns") is not None and runner_factory("TakeTurns") is not None
        assert plugin in registry.sources()
    assert registry.lookup("TakeTurns") is None and runner_factory("TakeTurns") is None
    assert plugin not in registry.sources()


def test_a_tree_that_uses_a_plugin_depends_on_its_file(tmp_path: Path) -> None:
    # the verdict cache keys on the tree's files: a changed plugin is a changed input
    from carve.model.xml_loader import load_tree

    plugin, tree, _ = _files(tmp_path)
    with node_sources([plugin]):
        assert load_tree(tree).files == (tree, plugin)


def test_a_missing_plugin_module_says_where_plugins_are_looked_for(capsys: pytest.CaptureFixture[str]) -> None:
    err = _error(["show", "trees/fetch_bottle.xml", "--plugin", "no_such_plugin_module"], capsys)
    assert "error: the plugin no_such_plugin_module is not found: there is no module no_such_plugin_module" in err
    assert "PYTHONPATH" in err and "--plugin path/to/my_nodes.py" in err


def test_a_missing_plugin_file_is_an_error_naming_it(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    err = _error(["show", "trees/fetch_bottle.xml", "--plugin", str(tmp_path / "gone.py")], capsys)
    assert f"{tmp_path / 'gone.py'}: error: the plugin {tmp_path / 'gone.py'} is not found" in err
    assert "found: no such file" in err


def test_a_plugin_with_a_syntax_error_is_located_at_its_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    plugin, tree, _ = _files(tmp_path, "x = 1\ndef broken(:\n")
    err = _error(["show", tree, "--plugin", plugin], capsys)
    assert f"{plugin}:2:" in err and "cannot be imported: a syntax error" in err


def test_a_plugin_whose_import_raises_is_located_at_the_raising_line(tmp_path: Path,
                                                                     capsys: pytest.CaptureFixture[str]) -> None:
    plugin, tree, _ = _files(tmp_path, "import json\n\nsettings = json.loads('{')\n")
    err = _error(["show", tree, "--plugin", plugin], capsys)
    assert f"{plugin}:3: error: the plugin {plugin} (--plugin {plugin}) cannot be imported: JSONDecodeError" in err
    assert "settings = json.loads('{')" in err


def test_a_plugin_that_imports_a_missing_module_names_that_module(tmp_path: Path,
                                                                  capsys: pytest.CaptureFixture[str]) -> None:
    plugin, tree, _ = _files(tmp_path, "import no_such_dependency_of_the_plugin\n")
    err = _error(["show", tree, "--plugin", plugin], capsys)
    assert f"{plugin}:1:" in err and "ModuleNotFoundError: No module named 'no_such_dependency_of_the_plugin'" in err


def test_a_plugin_without_carve_nodes_is_an_error_saying_what_to_define(tmp_path: Path,
                                                                        capsys: pytest.CaptureFixture[str]) -> None:
    plugin, tree, _ = _files(tmp_path, "NODES = []\n")
    err = _error(["show", tree, "--plugin", plugin], capsys)
    assert f"the plugin {plugin} (--plugin {plugin}) defines no CARVE_NODES" in err
    assert "expected: CARVE_NODES = [NodeType(...), ...]" in err and "found: NODES" in err


def test_carve_nodes_that_is_not_a_list_of_node_types_is_an_error(tmp_path: Path,
                                                                  capsys: pytest.CaptureFixture[str]) -> None:
    plugin, tree, _ = _files(tmp_path, "CARVE_NODES = ['TakeTurns']\n")
    err = _error(["show", tree, "--plugin", plugin], capsys)
    assert "item 0 of CARVE_NODES is not a NodeType" in err and "found: str: 'TakeTurns'" in err


def test_a_plugin_node_of_a_builtin_id_is_refused_at_its_declaration(tmp_path: Path,
                                                                     capsys: pytest.CaptureFixture[str]) -> None:
    plugin, tree, _ = _files(tmp_path, TAKE_TURNS.replace('id="TakeTurns"', 'id="Sequence"'))
    err = _error(["show", tree, "--plugin", plugin], capsys)
    line = TAKE_TURNS.splitlines().index(next(x for x in TAKE_TURNS.splitlines() if x.startswith("CARVE_NODES")))
    assert f"{plugin}:{line + 1}: error: the plugin {plugin}" in err
    assert "declares the node type Sequence, which carve has already" in err


def test_two_plugins_that_declare_one_id_are_both_named(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    first, tree, _ = _files(tmp_path)
    (tmp_path / "second.py").write_text(TAKE_TURNS)
    err = _error(["show", tree, "--plugin", first, "--plugin", str(tmp_path / "second.py")], capsys)
    assert f"the plugin {tmp_path / 'second.py'}" in err and f"which the plugin {first}" in err


def test_a_badly_declared_node_is_an_error_at_the_plugins_line(tmp_path: Path,
                                                               capsys: pytest.CaptureFixture[str]) -> None:
    plugin, tree, _ = _files(tmp_path, TAKE_TURNS.replace('category="control"', 'category="sequence"'))
    err = _error(["show", tree, "--plugin", plugin], capsys)
    line = 1 + TAKE_TURNS.splitlines().index(next(x for x in TAKE_TURNS.splitlines() if x.startswith("CARVE_NODES")))
    assert f"{plugin}:{line}: error: the plugin {plugin} (--plugin {plugin}) declares a bad node: the node type " \
           "'TakeTurns': its category is not one a plugin declares" in err
    assert "valid choices: control, decorator" in err


def test_an_installed_plugin_named_with_plugin_too_is_used_once(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                                capsys: pytest.CaptureFixture[str]) -> None:
    _, tree, script = _files(tmp_path, name="twice_turns.py")
    info = tmp_path / "twice_turns-1.0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: twice-turns\nVersion: 1.0\n")
    (info / "entry_points.txt").write_text("[carve.nodes]\nturns = twice_turns\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.delitem(sys.modules, "twice_turns", raising=False)
    assert main(["tick", tree, "--script", script, "--ticks", "1", "--plugin", "twice_turns"]) == 0
    assert capsys.readouterr().out.splitlines()[1:] == ["1 SUCCESS a:S"]


#: TakeTurns with a slip in its tick: on the second child's turn it divides by zero.
SLIPPING = TAKE_TURNS.replace("        result = self.children[turn].execute()\n",
                              "        result = self.children[turn].execute()\n        1 / (turn - 1)\n")


def test_a_plugin_whose_tick_raises_is_bad_input_naming_the_plugin_and_its_line_not_a_bug_of_carve(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    plugin, tree, script = _files(tmp_path, SLIPPING)
    # tick 1: turns a:S (turn 0); tick 2: b:F, then the slip (turn 1): carve stops, blaming the plugin
    code = main(["tick", tree, "--script", script, "--ticks", "3", "--plugin", plugin])
    err = capsys.readouterr().err
    assert code == 2, err
    assert "Traceback" not in err and "internal error" not in err
    assert f"TakeTurns's tick in the plugin {plugin}" in err and "ZeroDivisionError" in err
    assert f"{plugin}:" in err and "t.xml:2" in err
