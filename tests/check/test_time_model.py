"""Verification time is the executor's time: root tick k at (k-1)·period.

Regression for a false PROVED every engine agreed on: a node that keeps absolute time in
its memory (RateController) saw a clock the closed system reset to 0 at every step when
the tree had no Timeout/Delay/Sleep, so RateController(hz=1) never fired again and "the
planner never runs while the controller follows the path" was PROVED on every Nav2 tree
with replanning.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from carve.cli import main

TREE = """<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <PipelineSequence name="pipe">
      <RateController hz="{hz}">
        <Plan name="plan"/>
      </RateController>
      <Follow name="follow"/>
    </PipelineSequence>
  </BehaviorTree>
  <TreeNodesModel><Action ID="Plan"/><Action ID="Follow"/></TreeNodesModel>
</root>
"""
CONTRACTS = """world:
  x: {type: bool, initial: false}
contracts:
  Plan:
    kind: action
    running: {min_ticks: 1, max_ticks: 2}
    outcomes: [SUCCESS]
  Follow:
    kind: action
    running: {min_ticks: 1, max_ticks: 30}
    outcomes: [SUCCESS, FAILURE]
"""
PROPERTIES = """contracts: [contracts.yaml]
properties:
  - name: replans_while_following
    reachable: running(plan) && running(follow)
  - name: never_plans_while_following
    never: running(plan) && running(follow)
"""


def _files(tmp_path: Path, hz: str) -> list[str]:
    (tmp_path / "tree.xml").write_text(TREE.format(hz=hz))
    (tmp_path / "contracts.yaml").write_text(CONTRACTS)
    (tmp_path / "props.yaml").write_text(PROPERTIES)
    return [str(tmp_path / "tree.xml"), str(tmp_path / "props.yaml")]


@pytest.mark.parametrize("engine", ["auto", "explicit", "bmc", "kind", "pdr"])
def test_a_rate_controller_fires_again_after_its_period_so_replanning_while_following_is_found(
        tmp_path: Path, engine: str, capsys: pytest.CaptureFixture[str]) -> None:
    # plan runs at ticks 1-2 (t = 0, 100 ms) and succeeds at t = 100 ms; the period of
    # 1 s has passed at t = 1100 ms, tick 12, while follow (1-30 ticks) still runs.
    trace = tmp_path / "cex.jsonl"
    code = main(["verify", *_files(tmp_path, "1"), "--engine", engine, "--property", "never_plans_while_following",
                 "--trace-out", str(trace), "--timeout", "20"])
    out = capsys.readouterr().out
    assert "PROVED" not in out
    # every engine, the symbolic ones counting the period in ticks (translate/nodes/nav2.py)
    assert code == 1 and "VIOLATED   never_plans_while_following at tick 12" in out
    assert main(["replay", str(trace)]) == 0  # replay confirms what the trace claims
    assert "'never_plans_while_following' is violated at tick 12" in capsys.readouterr().out


def test_a_faster_rate_controller_fires_after_its_own_period_in_whole_ticks(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # hz = 3: a period of 333.3 ms; from t = 100 ms it has passed at t = 500 ms (tick 6).
    assert main(["verify", *_files(tmp_path, "3"), "--engine", "explicit",
                 "--property", "never_plans_while_following"]) == 1
    assert "violated at tick 6" in capsys.readouterr().out
