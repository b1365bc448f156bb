"""The Python API (carve/api.py): lazy names, the same answers as the commands, errors as CarveError."""

from __future__ import annotations

import dataclasses
import re
import subprocess
import sys
from pathlib import Path

import pytest

import carve
from carve.api import Verification
from carve.check.verdict import CheckResult, Verdict
from carve.model.xml_loader import load_tree as loader_load_tree
from carve.runtime.machine import TickMode
from carve.runtime.scripted import load_script
from carve.runtime.tick_trace import scripted_trace
from carve.runtime.trace import Trace, TraceStep, format_step

REPOSITORY = Path(__file__).resolve().parents[2]
TREE = REPOSITORY / "trees" / "fetch_bottle.xml"
SCRIPT = REPOSITORY / "trees" / "fetch_bottle.script"
PROPERTIES = REPOSITORY / "properties" / "fetch_bottle.yaml"
CONFORMANCE = REPOSITORY / "tests" / "conformance"


def _fresh_python(code: str) -> str:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                          cwd=REPOSITORY).stdout.strip()


def test_import_carve_imports_nothing_else_of_carve() -> None:
    loaded = _fresh_python("import sys, carve; print(sorted(m for m in sys.modules if m.startswith('carve')))")
    assert loaded == "['carve']"


def test_the_command_line_does_not_import_the_api() -> None:
    assert _fresh_python("import sys, carve.cli; print('carve.api' in sys.modules)") == "False"


def test_the_api_names_are_the_records_of_the_modules_below() -> None:
    assert carve.CheckResult is CheckResult and carve.Verdict is Verdict
    assert carve.Trace is Trace and carve.TraceStep is TraceStep
    assert carve.Verification is Verification
    from carve.errors import CarveError
    from carve.runtime.run import RunResult

    assert carve.CarveError is CarveError and carve.RunResult is RunResult
    assert {"load_tree", "verify", "tick", "run", "read_trace", "CarveError"} <= set(dir(carve))


def test_an_unknown_attribute_of_carve_is_an_attribute_error() -> None:
    with pytest.raises(AttributeError, match="no attribute 'verfy'"):
        carve.verfy  # noqa: B018


def test_a_verification_of_a_path_equals_one_of_the_loaded_tree() -> None:
    by_path = carve.verify(TREE, PROPERTIES, engine="explicit", only=["held_or_help", "mission_can_succeed"])
    by_tree = carve.verify(carve.load_tree(TREE), PROPERTIES, engine="explicit",
                           only=["mission_can_succeed", "held_or_help"])
    assert [(r.property.name, r.verdict) for r in by_path] == [(r.property.name, r.verdict) for r in by_tree] == \
        [("held_or_help", Verdict.PROVED), ("mission_can_succeed", Verdict.PROVED)]
    assert by_path.passed and by_path.exit_code == 0 and len(by_path) == 2
    assert by_path["mission_can_succeed"].label == "REACHABLE"


def test_a_violation_comes_with_its_replayed_counterexample_and_exit_code_1() -> None:
    verification = carve.verify(REPOSITORY / "trees" / "unsafe" / "parallel_same_arm.xml",
                                REPOSITORY / "trees" / "unsafe" / "parallel_same_arm.yaml",
                                only=["resource_exclusion"], engine="bmc", timeout_s=20)
    result = verification["resource_exclusion"]
    assert result.verdict is Verdict.VIOLATED and result.engine == "bmc"
    assert result.trace is not None and result.trace.steps[-1].tick == 3
    assert verification.exit_code == 1 and not verification.passed
    assert verification.report().startswith("VIOLATED   resource_exclusion at tick 3  [bmc, ")


def test_verify_names_the_valid_choices_of_an_unknown_property_engine_or_mode() -> None:
    with pytest.raises(carve.CarveError) as unknown:
        carve.verify(TREE, PROPERTIES, only=["held_or_hlep"])
    assert unknown.value.choices is not None and "held_or_help" in unknown.value.choices
    assert "did you mean 'held_or_help'?" in str(unknown.value)
    with pytest.raises(carve.CarveError, match="valid choices: auto, bmc, explicit, kind, pdr"):
        carve.verify(TREE, PROPERTIES, engine="z3")
    with pytest.raises(carve.CarveError, match="valid choices: exactly, once, root"):
        carve.verify(TREE, PROPERTIES, mode="twice")


def test_strict_verification_names_the_leaves_without_a_contract(tmp_path: Path) -> None:
    properties = tmp_path / "loose.yaml"
    properties.write_text("contracts: []\nproperties:\n  - name: anything\n    reachable: root == SUCCESS\n")
    assert carve.verify(TREE, properties, engine="explicit").assumed[:2] == ("bottle_found", "find_bottle")
    with pytest.raises(carve.CarveError, match="strict: .* bottle_found, find_bottle") as error:
        carve.verify(TREE, properties, strict=True)
    assert error.value.location is not None and error.value.location.line == 7


def test_results_and_traces_are_immutable() -> None:
    trace = carve.tick(TREE, SCRIPT, ticks=2)
    with pytest.raises(dataclasses.FrozenInstanceError):
        trace.steps[1].root = "FAILURE"  # type: ignore[misc]
    verification = carve.verify(TREE, PROPERTIES, engine="explicit", only=["held_or_help"])
    with pytest.raises(dataclasses.FrozenInstanceError):
        verification.results = ()  # type: ignore[misc]


def _reference(trace: Path) -> tuple[int, list[str]]:
    lines = trace.read_text().splitlines()
    ticks = int(re.search(r"ticks=(\d+)", lines[0]).group(1))  # type: ignore[union-attr]
    return ticks, [line for line in lines if line and not line.startswith("#")]


def _lines(trace: Trace) -> list[str]:
    """The conformance format: a halt (root IDLE) is ``HALT events``."""
    return [" ".join(["HALT", *(str(e) for e in step.events)]) if step.root == "IDLE" else format_step(step)
            for step in trace.steps[1:]]


@pytest.mark.parametrize("reference", sorted((CONFORMANCE / "loops").glob("*.trace")), ids=lambda p: p.name)
def test_tick_gives_the_trace_bt_cpp_printed_for_the_loop_corpus(reference: Path) -> None:
    case = reference.name.split(".")[0]
    ticks, expected = _reference(reference)
    tree = carve.load_tree(reference.with_name(f"{case}.xml"))
    trace = carve.tick(tree, reference.with_name(f"{case}.script"), ticks, exactly=".exactly." in reference.name)
    assert _lines(trace) == expected


@pytest.mark.parametrize("case", sorted((CONFORMANCE / "core").glob("*.xml"))[:40:4], ids=lambda p: p.stem)
@pytest.mark.parametrize("mode", [TickMode.ONCE, TickMode.EXACTLY], ids=lambda m: m.value)
def test_tick_prints_what_carve_tick_prints(case: Path, mode: TickMode) -> None:
    script = load_script(case.with_suffix(".script"))
    ticks, _ = _reference(case.with_suffix(f".{mode.value}.trace"))
    expected = scripted_trace(loader_load_tree(case), script, ticks, mode)
    assert _lines(carve.tick(case, script, ticks, exactly=mode is TickMode.EXACTLY)) == expected


def test_a_tick_trace_keeps_the_blackboard_and_the_statuses_that_changed() -> None:
    script = carve.leaf_script("bottle_found: S\ngo_kitchen: R\ndefault: S\n@set 2 goal = int:7\n")
    trace = carve.tick(TREE, script, ticks=2, period_ms=50)
    assert (trace.mode, trace.period_ms, trace.main_tree) == ("once", 50, "FetchBottle")
    assert trace.steps[0].tick == 0 and trace.steps[1].value("goal") is None and trace.steps[2].value("goal") == 7
    go_kitchen = next(node.uid for node in carve.load_tree(TREE).nodes if node.name == "go_kitchen")
    assert (go_kitchen, "RUNNING") in trace.steps[1].statuses


def test_a_leaf_script_naming_a_leaf_the_tree_lacks_is_an_error_at_its_line() -> None:
    with pytest.raises(carve.CarveError) as error:
        carve.tick(TREE, carve.leaf_script("default: S\ngrasp_middle: S\n"), ticks=1)
    assert error.value.location is not None and error.value.location.line == 2
    assert error.value.choices is not None and "grasp_left" in error.value.choices


@pytest.mark.parametrize("ticks", [0, -1, True, 2.5])
def test_tick_refuses_what_is_not_a_positive_number_of_ticks(ticks: object) -> None:
    with pytest.raises(carve.CarveError, match="positive number of root ticks"):
        carve.tick(TREE, SCRIPT, ticks)  # type: ignore[arg-type]


def test_a_file_that_does_not_load_is_a_carve_error_with_its_file_and_line(tmp_path: Path) -> None:
    broken = tmp_path / "broken.xml"
    broken.write_text('<root BTCPP_format="4">\n  <BehaviorTree ID="T">\n'
                      '    <Sequnce><AlwaysSuccess/></Sequnce>\n  </BehaviorTree>\n</root>\n')
    with pytest.raises(carve.CarveError) as error:
        carve.load_tree(broken)
    assert error.value.location is not None
    assert (error.value.location.file, error.value.location.line) == (str(broken), 3)


def test_load_tree_takes_scripting_enums_as_a_mapping(tmp_path: Path) -> None:
    tree_file = tmp_path / "enums.xml"
    tree_file.write_text('<root BTCPP_format="4"><BehaviorTree ID="T">'
                         '<ScriptCondition code="RED == 1"/></BehaviorTree></root>')
    tree = carve.load_tree(tree_file, enums={"RED": 1})
    assert dict(tree.enums) == {"RED": 1}
    assert carve.tick(tree, carve.leaf_script("default: S"), ticks=1).steps[1].root == "SUCCESS"
    with pytest.raises(carve.CarveError, match="needs an integer value"):
        carve.load_tree(tree_file, enums={"RED": "1"})  # type: ignore[dict-item]
    with pytest.raises(carve.CarveError, match="cannot be the name of a scripting enum"):
        carve.load_tree(tree_file, enums={"1RED": 1})


def test_semantics_three_gets_tick_root(tmp_path: Path) -> None:
    tree = carve.load_tree(TREE, semantics=3)
    assert carve.tick(tree, SCRIPT, ticks=1).mode == "root"
    with pytest.raises(carve.CarveError, match="unknown BT.CPP semantics"):
        carve.load_tree(TREE, semantics=5)


def test_run_with_scripted_skills_returns_the_run_result(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    result = carve.run(TREE, skills="scripted", script=SCRIPT, properties=PROPERTIES, trace_out="run.jsonl")
    assert (result.summary.outcome, result.summary.ticks, result.exit_code, result.violations) == \
        ("SUCCESS", 6, 0, [])
    assert [format_step(step) for step in result.steps[1:3]] == \
        ["1 RUNNING bottle_found:F find_bottle:R", "2 RUNNING find_bottle:S mark_found:S go_kitchen:R"]
    recorded = carve.read_trace(tmp_path / "run.jsonl")
    assert recorded.end is not None and recorded.end.outcome == "SUCCESS" and len(recorded.steps) == 7


def test_run_prints_what_carve_run_prints_to_the_stream_it_is_given(tmp_path: Path) -> None:
    import io

    out = io.StringIO()
    carve.run(TREE, skills="scripted", script=SCRIPT, no_properties=True, trace_out=tmp_path / "run.jsonl", out=out)
    assert "SUCCESS after 6 ticks" in out.getvalue() and "   6 SUCCESS grasp_left:S" in out.getvalue()


def test_run_takes_run_options_or_arguments_but_not_both(tmp_path: Path) -> None:
    options = carve.RunOptions(str(TREE), skills="scripted", script=str(SCRIPT), no_properties=True,
                               trace_out=str(tmp_path / "run.jsonl"), max_ticks=2)
    assert carve.run(options).summary.outcome == "MAX_TICKS"
    with pytest.raises(carve.CarveError, match="either RunOptions or the options as arguments") as error:
        carve.run(options, fault="grasp_slip")
    assert error.value.found == "fault"


def test_run_refuses_an_unknown_robot_with_the_choices(tmp_path: Path) -> None:
    with pytest.raises(carve.CarveError, match="valid choices: kinematic, mujoco"):
        carve.run(TREE, robot="turtle", trace_out=tmp_path / "run.jsonl")
