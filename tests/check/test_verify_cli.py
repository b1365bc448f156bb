"""`carve verify` as a CI gate: exit codes, SARIF 2.1.0, JUnit, replayable traces."""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from carve.cli import main

ROOT = Path(__file__).parent.parent.parent
UNSAFE = [str(ROOT / "trees/unsafe/parallel_same_arm.xml"), str(ROOT / "trees/unsafe/parallel_same_arm.yaml")]
SAFE = [str(ROOT / "trees/fetch_bottle.xml"), str(ROOT / "properties/fetch_bottle.yaml")]


def test_verify_exits_0_when_every_property_is_proved(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["verify", *SAFE]) == 0
    out = capsys.readouterr().out
    assert "PROVED     gripper_and_flag_agree" in out and "REACHABLE  mission_can_succeed at tick 3" in out


def test_verify_exits_1_and_sarif_locates_the_violation_on_the_xml_line(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["verify", *UNSAFE, "--format", "sarif"]) == 1
    sarif = json.loads(capsys.readouterr().out)
    assert sarif["version"] == "2.1.0"
    results = {r["ruleId"]: r for r in sarif["runs"][0]["results"]}
    violated = results["resource_exclusion"]
    assert violated["level"] == "error" and violated["kind"] == "fail"
    region = violated["locations"][0]["physicalLocation"]
    assert region["artifactLocation"]["uri"].endswith("parallel_same_arm.xml") and region["region"]["startLine"] == 11
    steps = violated["codeFlows"][0]["threadFlows"][0]["locations"]
    assert any("grasp_b:R" in step["location"]["message"]["text"] for step in steps)
    assert results["contract_preconditions"]["kind"] == "pass"


def test_junit_has_one_test_case_per_property_and_fails_the_violated_ones(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["verify", *UNSAFE, "--format", "junit"]) == 1
    suite = ET.fromstring(capsys.readouterr().out).find("testsuite")
    assert suite is not None
    cases = {case.get("name"): case for case in suite.iter("testcase")}
    assert set(cases) == {"resource_exclusion", "one_grasp_at_a_time", "contract_preconditions"}
    assert cases["resource_exclusion"].find("failure") is not None
    assert cases["contract_preconditions"].find("failure") is None and suite.get("failures") == "2"


def test_the_counterexample_written_by_verify_replays(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    trace = tmp_path / "cex.jsonl"
    assert main(["verify", *UNSAFE, "--property", "resource_exclusion", "--trace-out", str(trace)]) == 1
    capsys.readouterr()
    assert main(["replay", str(trace)]) == 0
    assert "'resource_exclusion' is violated at tick 3" in capsys.readouterr().out


def test_an_unknown_property_name_is_bad_input_with_the_choices(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["verify", *UNSAFE, "--property", "resource_exclusions"]) == 2
    assert "did you mean 'resource_exclusion'?" in capsys.readouterr().err


def test_strict_refuses_leaves_without_contracts(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    tree = tmp_path / "t.xml"
    tree.write_text('<root BTCPP_format="4"><BehaviorTree ID="M"><Dance/></BehaviorTree></root>')
    props = tmp_path / "p.yaml"
    props.write_text("contracts: []\nproperties: []\n")
    assert main(["verify", str(tree), str(props), "--strict"]) == 2
    assert "--strict" in capsys.readouterr().err


# --- --period-ms: what timers count --------------------------------------------------------------

TIMEOUT_TREE = """\
<root BTCPP_format="4">
  <BehaviorTree ID="M">
    <Timeout name="limit" msec="250">
      <Work name="work"/>
    </Timeout>
  </BehaviorTree>
</root>
"""
WORK_CONTRACT = """\
contracts:
  Work:
    kind: action
    running: {min_ticks: 0, max_ticks: 9}
    outcomes: [SUCCESS]
"""
# tick 1 arms the timer at t = 0, so the 250 ms run out in tick 4 at 100 ms (t = 300),
# in tick 6 at 50 ms (t = 250), in tick 3 at 125 ms (t = 250)
TIMEOUT_PROPERTIES = """\
contracts: [c.yaml]
properties:
  - name: not_halted_by_tick_5
    never: halted(work) && tick <= 5
  - name: halted_at_tick_3
    reachable: halted(work) && tick == 3
  - name: work_runs_alone
    reachable: running(work) && !running(limit)
"""


@pytest.fixture()
def timeout_tree(tmp_path: Path) -> list[str]:
    (tmp_path / "t.xml").write_text(TIMEOUT_TREE)
    (tmp_path / "c.yaml").write_text(WORK_CONTRACT)
    (tmp_path / "p.yaml").write_text(TIMEOUT_PROPERTIES)
    return [str(tmp_path / "t.xml"), str(tmp_path / "p.yaml")]


@pytest.mark.parametrize("engine", ["auto", "explicit", "bmc", "kind", "pdr"])
def test_a_timeout_halts_its_child_by_tick_5_at_100_ms_but_not_at_50_ms(
        engine: str, timeout_tree: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    budget = "2" if engine == "bmc" else "20"  # bmc runs until its time is spent
    fast = ["verify", *timeout_tree, "--engine", engine, "--property", "not_halted_by_tick_5", "--timeout", budget]
    assert main([*fast, "--period-ms", "100"]) == 1
    assert "not_halted_by_tick_5 at tick 4" in capsys.readouterr().out
    if engine == "bmc":  # bounded: no violation, and no proof either
        assert main([*fast, "--period-ms", "50"]) == 3
        assert "HOLDS UP TO" in capsys.readouterr().out
    else:
        assert main([*fast, "--period-ms", "50"]) == 0
        assert "PROVED     not_halted_by_tick_5" in capsys.readouterr().out


def test_the_default_period_is_100_ms_and_the_witness_trace_shows_the_period(
        timeout_tree: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    reach = ["verify", *timeout_tree, "--engine", "explicit", "--property", "halted_at_tick_3"]
    assert main(reach) == 1
    capsys.readouterr()
    assert main([*reach, "--period-ms", "125"]) == 0
    assert "every 125 ms" in capsys.readouterr().out


@pytest.mark.parametrize("period", ["0", "-5", "abc", "1.5"])
def test_a_period_that_is_not_a_positive_integer_is_bad_input(
        period: str, timeout_tree: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exited:
        main(["verify", *timeout_tree, "--period-ms", period])
    assert exited.value.code == 2
    err = capsys.readouterr().err
    assert f"argument --period-ms: expected a positive integer number of milliseconds, found '{period}'" in err


# --- reachable: REACHABLE with its witness, or UNREACHABLE ----------------------------------------


def test_a_reached_property_prints_reachable_with_its_witness_and_passes(
        timeout_tree: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["verify", *timeout_tree, "--property", "halted_at_tick_3", "--period-ms", "125"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("REACHABLE  halted_at_tick_3 at tick 3  [auto:explicit, ")
    assert "witness for halted_at_tick_3" in out and "property halted_at_tick_3: reachable" in out
    assert "PROVED" not in out


@pytest.mark.parametrize("engine", ["auto", "explicit", "kind", "pdr"])
def test_an_unreached_property_prints_unreachable_and_fails_on_every_engine(
        engine: str, timeout_tree: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["verify", *timeout_tree, "--property", "work_runs_alone", "--engine", engine,
                 "--timeout", "20"]) == 1
    out = capsys.readouterr().out
    assert out.startswith("UNREACHABLE work_runs_alone  [") and "(no reachable state satisfies the formula" in out
    assert "VIOLATED" not in out


def test_sarif_and_junit_say_reachable_and_unreachable(
        timeout_tree: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["verify", *timeout_tree, "--engine", "explicit", "--format", "sarif"]) == 1
    results = {r["ruleId"]: r for r in json.loads(capsys.readouterr().out)["runs"][0]["results"]}
    unreached = results["halted_at_tick_3"]
    assert unreached["properties"]["verdict"] == "UNREACHABLE" and unreached["kind"] == "fail"
    assert unreached["message"]["text"].startswith("UNREACHABLE halted_at_tick_3")
    assert results["not_halted_by_tick_5"]["properties"]["verdict"] == "VIOLATED"
    assert main(["verify", *timeout_tree, "--engine", "explicit", "--format", "sarif", "--period-ms", "125"]) == 1
    results = {r["ruleId"]: r for r in json.loads(capsys.readouterr().out)["runs"][0]["results"]}
    reached = results["halted_at_tick_3"]
    assert reached["properties"]["verdict"] == "REACHABLE" and reached["kind"] == "pass"
    assert reached["message"]["text"].startswith("REACHABLE  halted_at_tick_3 at tick 3") and "codeFlows" in reached
    assert main(["verify", *timeout_tree, "--engine", "explicit", "--format", "junit"]) == 1
    suite = ET.fromstring(capsys.readouterr().out).find("testsuite")
    assert suite is not None
    cases = {case.get("name"): case for case in suite.iter("testcase")}
    failure = cases["halted_at_tick_3"].find("failure")
    assert failure is not None and failure.get("type") == "UNREACHABLE"
    assert (failure.get("message") or "").startswith("UNREACHABLE halted_at_tick_3")
    violated = cases["not_halted_by_tick_5"].find("failure")
    assert violated is not None and violated.get("type") == "VIOLATED"


# --- formulas are typed when the properties file is loaded ----------------------------------------


@pytest.mark.parametrize(("formula", "message", "column"), [
    ("invariant: bottle_held == 3", "error: the variable 'bottle_held' (a bool) is compared with '3' (an int)", 31),
    ("never: bottle_held + 1 > robot_at",
     "error: operator '+' needs numbers, found the variable 'bottle_held' (a bool)", 12),
])
def test_an_ill_typed_formula_is_bad_input_at_its_yaml_column_before_any_solving(
        formula: str, message: str, column: int, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    props = tmp_path / "p.yaml"
    props.write_text(f"contracts: [{ROOT / 'properties/fetch_bottle.contracts.yaml'}]\n"
                     f"properties:\n  - name: p\n    {formula}\n")
    assert main(["verify", SAFE[0], str(props), "--engine", "pdr"]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    lines = captured.err.splitlines()
    assert lines[0] == f"{props}:4:{column}: {message}"
    assert lines[1] == f"        {formula}" and lines[2] == " " * (4 + column - 1) + "^"


def test_verify_help_lists_every_exit_code(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        main(["verify", "--help"])
    epilog = capsys.readouterr().out.split("exit codes:")[1]
    codes = [line.split()[0] for line in epilog.splitlines() if line.strip() and line.split()[0].isdigit()]
    assert codes == ["0", "1", "2", "3", "4"]
    assert "violated" in epilog and "bad input" in epilog and "UNKNOWN" in epilog and "--allow-bounded" in epilog


def test_quiet_prints_only_the_verdict_lines_and_the_summary(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["verify", *UNSAFE, "--quiet"]) == 1
    out, err = capsys.readouterr()
    *verdicts, summary = out.strip().splitlines()
    assert [line.split()[:2] for line in verdicts] == [
        ["VIOLATED", "resource_exclusion"], ["VIOLATED", "one_grasp_at_a_time"], ["PROVED", "contract_preconditions"]]
    assert "3 properties" in summary and "2 violated" in summary
    assert err == ""


def test_an_output_that_cannot_be_written_is_refused_before_anything_is_verified(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> None:
    missing = tmp_path / "no_such_dir" / "report.sarif"
    assert main(["verify", *SAFE, "--format", "sarif", "--output", str(missing)]) == 2
    out, err = capsys.readouterr()
    assert out == "" and "semantics" not in err  # refused before the tree is even loaded
    assert f"error: --output {missing}: cannot write the file: the directory {missing.parent} does not exist" in err
    assert main(["verify", *SAFE, "--trace-out", str(tmp_path)]) == 2
    assert f"--trace-out {tmp_path}: cannot write the file: it is a directory" in capsys.readouterr().err
    monkeypatch.setattr("carve.cli.os.access", lambda path, mode: False)  # as a user without the right (not root)
    assert main(["verify", *SAFE, "--output", str(tmp_path / "report.txt")]) == 2
    assert f"the directory {tmp_path} is not writable" in capsys.readouterr().err
