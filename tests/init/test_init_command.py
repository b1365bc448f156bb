"""carve init: starter files that carve verify checks at once, and what they say."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from carve.cli import main
from carve.model.contracts import LeafKind
from carve.model.contracts_yaml import load_contracts
from carve.model.properties_yaml import load_for_tree
from carve.model.xml_loader import load_tree

DATA = Path(__file__).parent / "data"
DECIDED = ("PROVED", "REACHABLE", "VIOLATED", "UNREACHABLE")


def _copy(name: str, directory: Path) -> Path:
    target = directory / name
    shutil.copy(DATA / name, target)
    return target


def _verdicts(output: str) -> dict[str, str]:
    """property name -> verdict word, from carve verify's verdict lines."""
    verdicts = {}
    for line in output.splitlines():
        words = line.split()
        if words and words[0] in (*DECIDED, "UNKNOWN", "HOLDS"):
            name = words[4] if words[0] == "HOLDS" else words[1]
            verdicts[name] = words[0]
    return verdicts


def test_init_on_a_real_nav2_tree_writes_files_carve_verify_decides(tmp_path: Path,
                                                                     capsys: pytest.CaptureFixture[str]) -> None:
    tree = _copy("navigate_w_replanning_time.xml", tmp_path)
    assert main(["init", str(tree)]) == 0
    written = capsys.readouterr().out
    assert "Nav2 nodes (carve:contracts/nav2.yaml): ComputePathToPose, FollowPath" in written
    properties = tmp_path / "navigate_w_replanning_time.yaml"
    assert (tmp_path / "navigate_w_replanning_time.contracts.yaml").is_file() and properties.is_file()
    code = main(["verify", str(tree), str(properties), "--quiet"])
    out, err = capsys.readouterr()
    verdicts = _verdicts(out)
    assert "error" not in err
    assert code in (0, 1, 3)
    assert verdicts["can_succeed"] == "REACHABLE" and verdicts["can_fail"] == "REACHABLE"
    assert verdicts["resource_exclusion"] == "PROVED" and verdicts["contract_preconditions"] == "PROVED"
    assert set(verdicts) == {"can_succeed", "can_fail", "ends", "resource_exclusion", "contract_preconditions"}


def test_init_on_nav2_recoveries_asks_that_each_recovery_is_reachable(tmp_path: Path,
                                                                      capsys: pytest.CaptureFixture[str]) -> None:
    tree = _copy("navigate_w_replanning_and_recovery.xml", tmp_path)
    assert main(["init", str(tree), "-o", str(tmp_path / "starter")]) == 0
    capsys.readouterr()
    properties = tmp_path / "starter" / "navigate_w_replanning_and_recovery.yaml"
    bound, props = load_for_tree(properties, load_tree(tree))
    names = [p.name for p in props.properties]
    # four recoveries: the root RecoveryNode, the two context ones, the ReactiveFallback's
    assert names[:6] == ["can_succeed", "can_fail", "recovery_1_reachable", "recovery_4_reachable",
                         "recovery_7_reachable", "recovery_10_reachable"]
    assert {v.name for v in bound.world.variables} == {"goal_updated", "goal", "path"}
    ends = next(p for p in props.properties if p.name == "ends")
    assert len(ends.fairness) == 7  # one per action leaf that may run for ever
    code = main(["verify", str(tree), str(properties), "--quiet", "--property", "recovery_10_reachable",
                 "--property", "can_fail"])
    assert code == 0
    assert _verdicts(capsys.readouterr().out) == {"recovery_10_reachable": "REACHABLE", "can_fail": "REACHABLE"}


def test_init_on_the_seed_mission_gives_every_skill_a_permissive_contract_and_verify_decides_all(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    tree = _copy("fetch_bottle.xml", tmp_path)
    assert main(["init", str(tree)]) == 0
    assert "permissive contracts, to tighten: CheckCondition, FindObject" in capsys.readouterr().out
    contracts = load_contracts(tmp_path / "fetch_bottle.contracts.yaml")
    assert {t.leaf_id for t in contracts.templates} == {"CheckCondition", "FindObject", "SetCondition", "GoTo",
                                                          "Grasp", "AskForHelp"}
    assert contracts.template("CheckCondition").kind is LeafKind.CONDITION  # type: ignore[union-attr]
    code = main(["verify", str(tree), str(tmp_path / "fetch_bottle.yaml"), "--quiet", "--timeout", "10"])
    verdicts = _verdicts(capsys.readouterr().out)
    assert code == 0
    assert set(verdicts.values()) <= {"PROVED", "REACHABLE"} and verdicts["ends"] == "PROVED"


def test_init_refuses_to_overwrite_its_files_unless_forced(tmp_path: Path,
                                                           capsys: pytest.CaptureFixture[str]) -> None:
    tree = _copy("fetch_bottle.xml", tmp_path)
    assert main(["init", str(tree)]) == 0
    properties = tmp_path / "fetch_bottle.yaml"
    properties.write_text("# mine\n")
    capsys.readouterr()
    assert main(["init", str(tree)]) == 2
    err = capsys.readouterr().err
    assert "carve init will not overwrite" in err and "fetch_bottle.yaml" in err and "--force" in err
    assert properties.read_text() == "# mine\n"
    assert main(["init", str(tree), "--force"]) == 0
    assert properties.read_text().startswith("# Starter properties")


def test_a_custom_leaf_gets_a_permissive_contract_with_a_comment_and_its_ports(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    tree = _copy("custom_leaf.xml", tmp_path)
    assert main(["init", str(tree)]) == 0
    capsys.readouterr()
    text = (tmp_path / "custom_leaf.contracts.yaml").read_text()
    assert "include: [carve:contracts/nav2.yaml]" in text
    assert "# ApproachCharger (first used at" in text and "is not a node carve's Nav2 library" in text
    assert "Its ports (TreeNodesModel): speed (input, double), charger (output, std::string)" in text
    contracts = load_contracts(tmp_path / "custom_leaf.contracts.yaml")
    approach = contracts.template("ApproachCharger")
    assert approach is not None and approach.can_run and approach.max_ticks is None
    assert {o.status for o in approach.outcomes} == {"SUCCESS", "FAILURE"}
    # the entries of C++ types: the path, and the charger the custom leaf writes
    assert "  path: {type: int, min: 0, max: 0, initial: 0}" in text
    assert "  charger: {type: int, min: 0, max: 0, initial: 0}" in text
    code = main(["verify", str(tree), str(tmp_path / "custom_leaf.yaml"), "--quiet", "--timeout", "10"])
    verdicts = _verdicts(capsys.readouterr().out)
    assert code == 0
    assert verdicts == {"can_succeed": "REACHABLE", "can_fail": "REACHABLE", "recovery_1_reachable": "REACHABLE",
                        "ends": "PROVED", "resource_exclusion": "PROVED", "contract_preconditions": "PROVED"}


def test_init_into_a_path_that_is_a_file_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    tree = _copy("fetch_bottle.xml", tmp_path)
    (tmp_path / "taken").write_text("")
    assert main(["init", str(tree), "-o", str(tmp_path / "taken")]) == 2
    assert "it is a file, not a directory" in capsys.readouterr().err
