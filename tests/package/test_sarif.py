"""`carve verify --format sarif` is valid SARIF 2.1.0: the official schema, and the rules
of the specification that a schema cannot say (a result's level and kind agree)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import jsonschema
import pytest

from carve.check.reports import _parse_line
from carve.errors import SourceLocation
from tests.cli import run_carve

ROOT = Path(__file__).resolve().parents[2]
#: The OASIS schema, vendored (where it came from: the .source file beside it).
SCHEMA = Path(__file__).with_name("sarif-schema-2.1.0.json")

PROPERTIES = """\
description: Find and grasp swapped, and a wave without a contract.
contracts: [carve:skills/contracts/seed.yaml]

properties:
  - name: one_thing_at_a_time
    description: The drive and the grasp never run together.
    never: running(go_kitchen) && running(grasp_right)

  - name: no_grasp_before_found
    description: No grasp starts before the bottle has been found.
    precedence:
      no: started(grasp_right)
      before: bottle_found
"""


@pytest.fixture(scope="module")
def sarif(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    """The report of a tree with a violated property, a proved one and a lint (a leaf
    without a contract), written to a file as CI does."""
    case = tmp_path_factory.mktemp("sarif")
    tree = (ROOT / "trees/unsafe/grasp_before_find.xml").read_text()
    tree = tree.replace('flag="found"/>', 'flag="found"/>\n      <Wave name="wave"/>', 1)
    tree = tree.replace("<TreeNodesModel>", '<TreeNodesModel>\n    <Action ID="Wave"/>', 1)
    (case / "tree.xml").write_text(tree)
    (case / "tree.yaml").write_text(PROPERTIES)
    report = case / "report.sarif"
    code, _, err = run_carve("verify", str(case / "tree.xml"), str(case / "tree.yaml"), "--format", "sarif",
                             "--output", str(report))
    assert code == 1, err
    document: dict[str, Any] = json.loads(report.read_text())
    return document


def _results(sarif: dict[str, Any]) -> dict[str, dict[str, Any]]:
    return {result["ruleId"]: result for result in sarif["runs"][0]["results"]}


def test_the_report_is_valid_against_the_official_sarif_2_1_0_schema(sarif: dict[str, Any]) -> None:
    schema = json.loads(SCHEMA.read_text())
    jsonschema.validators.validator_for(schema)(schema).validate(sarif)
    assert {"no_grasp_before_found", "one_thing_at_a_time", "lint/no-contract"} <= set(_results(sarif))


def test_every_result_that_is_not_a_failure_has_the_level_none(sarif: dict[str, Any]) -> None:
    # SARIF 2.1.0 3.27.10: with a kind other than "fail", level is absent or "none"
    for result in sarif["runs"][0]["results"]:
        assert result["kind"] == "fail" or result.get("level", "none") == "none", result["ruleId"]
    results = _results(sarif)
    assert (results["no_grasp_before_found"]["kind"], results["no_grasp_before_found"]["level"]) == ("fail", "error")
    assert (results["one_thing_at_a_time"]["kind"], results["one_thing_at_a_time"]["level"]) == ("pass", "none")


def test_a_lint_is_a_failure_of_level_warning_on_its_xml_line(sarif: dict[str, Any]) -> None:
    lint = _results(sarif)["lint/no-contract"]
    assert (lint["kind"], lint["level"]) == ("fail", "warning")
    location = lint["locations"][0]["physicalLocation"]
    assert location["artifactLocation"]["uri"].endswith("tree.xml") and location["region"]["startLine"] == 11


def test_a_violated_property_is_located_at_its_yaml_line_and_column(sarif: dict[str, Any]) -> None:
    location = _results(sarif)["no_grasp_before_found"]["locations"][0]["physicalLocation"]
    assert location["artifactLocation"]["uri"].endswith("tree.yaml")
    assert location["region"] == {"startLine": 9, "startColumn": 5}


def test_a_recorded_location_splits_into_file_line_and_column() -> None:
    assert _parse_line("props.yaml:11:7") == SourceLocation("props.yaml", 11, 7)
    assert _parse_line("trees/a.xml:3") == SourceLocation("trees/a.xml", 3)
    assert _parse_line("C:\\work\\a.xml:3:4") == SourceLocation("C:\\work\\a.xml", 3, 4)
    assert _parse_line("a.xml") is None and _parse_line(None) is None and _parse_line("a.xml:") is None


def test_the_report_names_the_vendored_oasis_schema(sarif: dict[str, Any]) -> None:
    schema = json.loads(SCHEMA.read_text())
    assert schema["id"].startswith("https://docs.oasis-open.org/sarif/sarif/v2.1.0/")
    assert sarif["$schema"] == schema["id"]
    assert SCHEMA.with_name(SCHEMA.name + ".source").is_file()  # where the file came from
