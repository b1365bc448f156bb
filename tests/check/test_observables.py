"""The node observables mean the same in verify (every engine), run monitors and replay.

``ticked(n)``: n's own tick ran in this root tick (no pre-condition decided its result);
``started(n)``: ticked while IDLE; ``skipped(n)``: n returned SKIPPED in this root tick.
A node that ``_skipIf`` skips is skipped, not ticked, not started, and its contract's
``requires`` is not checked (regression: ``started``/``ticked`` were true for it).
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from carve.cli import main

TREE = """<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Sequence>
      <Script code="ready := false"/>
      <Grasp name="grasp" _skipIf="!ready"/>
      <Report name="report"/>
    </Sequence>
  </BehaviorTree>
  <TreeNodesModel><Action ID="Grasp"/><Action ID="Report"/></TreeNodesModel>
</root>
"""
CONTRACTS = """blackboard:
  ready: {type: bool, initial: false}
contracts:
  Grasp:
    kind: action
    requires: ready
    running: false
    outcomes: [SUCCESS]
  Report:
    kind: action
    running: false
    outcomes: [SUCCESS]
"""
PROPERTIES = """contracts: [contracts.yaml]
properties:
  - name: grasp_never_ticked
    never: ticked(grasp) || started(grasp)
  - name: grasp_skipped_every_tick
    invariant: tick == 0 || (skipped(grasp) && status(grasp) == SKIPPED && ticked(report))
  - name: grasp_can_be_skipped
    reachable: skipped(grasp)
"""
SCRIPT = "grasp: S *\nreport: S *\n"
VERDICT = re.compile(r"(PROVED|VIOLATED|REACHABLE|UNREACHABLE|UNKNOWN|HOLDS UP TO \d+ TICKS) +(\S+)")


@pytest.fixture
def files(tmp_path: Path) -> list[str]:
    (tmp_path / "tree.xml").write_text(TREE)
    (tmp_path / "contracts.yaml").write_text(CONTRACTS)
    (tmp_path / "props.yaml").write_text(PROPERTIES)
    (tmp_path / "tree.script").write_text(SCRIPT)
    return [str(tmp_path / "tree.xml"), str(tmp_path / "props.yaml")]


@pytest.mark.parametrize("engine", ["explicit", "bmc", "kind", "pdr", "auto"])
def test_a_node_skipped_by_its_precondition_is_skipped_not_ticked_nor_started_on_every_engine(
        files: list[str], engine: str, capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["verify", *files, "--engine", engine, "--timeout", "3" if engine == "bmc" else "20"])
    out = capsys.readouterr().out
    verdicts = {m[2]: m[1].split()[0] for m in map(VERDICT.match, out.splitlines()) if m}
    # a skipped grasp never starts, so its precondition (ready) is never violated
    expected = {"grasp_never_ticked": "PROVED", "grasp_skipped_every_tick": "PROVED",
                "grasp_can_be_skipped": "REACHABLE", "contract_preconditions": "PROVED"}
    if engine == "bmc":  # BMC proves nothing: it searches up to its depth
        expected = {name: "REACHABLE" if v == "REACHABLE" else "HOLDS" for name, v in expected.items()}
    assert {name: verdicts.get(name) for name in expected} == expected, out
    assert code in (0, 3)


def test_the_run_monitors_read_the_observables_of_a_skipped_node_as_verify_does(
        files: list[str], tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["run", files[0], "--properties", files[1], "--skills", "scripted", "--max-ticks", "3",
                 "--trace-out", str(tmp_path / "run.jsonl")])
    out = capsys.readouterr().out
    assert "0 violated" in out, out
    assert code == 0
    assert main(["replay", str(tmp_path / "run.jsonl"), "--properties", files[1]]) == 0
