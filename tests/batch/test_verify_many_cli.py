"""`carve verify` over many trees at once: one report, one exit code, shards that add up,
a cache that CI can keep between runs."""

from __future__ import annotations

import json
import shutil
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from tests.cli import run_carve

ROOT = Path(__file__).parent.parent.parent
MISSION = [str(ROOT / "trees/fetch_bottle.xml"), str(ROOT / "properties/fetch_bottle.yaml")]
UNSAFE = str(ROOT / "trees/unsafe")

# What the four shipped trees give together (trees/expected_verdicts.yaml, one line each):
# the mission proves all 9, each unsafe tree violates what its name says.
SUMMARY = "4 trees, 18 properties: 13 proved or reached, 5 violated or unreachable, 0 undecided"


def test_a_mission_and_a_directory_give_one_report_with_a_section_per_tree_and_a_summary() -> None:
    code, out, _ = run_carve("verify", *MISSION, UNSAFE)
    assert code == 1  # some property is violated
    sections = [line for line in out.splitlines() if line.startswith("== ")]
    assert [s.split(" with ")[0].rsplit("/", 1)[-1] for s in sections] == [
        "fetch_bottle.xml", "grasp_before_find.xml", "parallel_same_arm.xml", "unbounded_retry.xml"]
    assert out.rstrip().endswith(SUMMARY)


def test_sarif_has_one_run_per_tree_and_junit_one_suite_per_tree() -> None:
    _, out, _ = run_carve("verify", *MISSION, UNSAFE, "--format", "sarif")
    runs = json.loads(out)["runs"]
    assert len(runs) == 4 and sum(len(run["results"]) for run in runs) >= 18
    _, out, _ = run_carve("verify", *MISSION, UNSAFE, "--format", "junit")
    suites = ET.fromstring(out).findall("testsuite")
    assert len(suites) == 4 and sum(int(s.get("tests", 0)) for s in suites) == 18


def test_a_tree_that_cannot_be_loaded_is_reported_and_the_others_are_verified(tmp_path: Path) -> None:
    shutil.copytree(UNSAFE, tmp_path / "unsafe")
    (tmp_path / "unsafe/broken.xml").write_text('<root BTCPP_format="4"><BehaviorTree ID="B">'
                                                "<Sequence></BehaviorTree></root>")  # not well-formed
    (tmp_path / "unsafe/broken.yaml").write_text("contracts: []\nproperties: []\n")
    code, out, _ = run_carve("verify", str(tmp_path / "unsafe"))
    assert code == 2  # bad input wins over the violations
    assert "broken.xml:1" in out and "error:" in out
    assert out.count("VIOLATED") >= 3 and "1 not loaded" in out


def test_the_shards_of_a_two_machine_matrix_together_give_the_verdicts_of_one_run() -> None:
    def verdicts(*extra: str) -> set[str]:
        _, out, _ = run_carve("verify", *MISSION, UNSAFE, *extra)
        section = ""
        found = set()
        for line in out.splitlines():
            if line.startswith("== "):
                section = line
            elif line[:10].strip() in ("PROVED", "VIOLATED", "REACHABLE", "UNREACHABLE"):
                found.add(section + " " + line.split("  [")[0])
        return found

    whole = verdicts()
    first, second = verdicts("--shard", "1/2"), verdicts("--shard", "2/2")
    assert first | second == whole and not first & second and len(whole) == 18


def test_a_cached_run_says_where_its_verdicts_come_from_and_keeps_the_exit_code(tmp_path: Path) -> None:
    cache = str(tmp_path / "cache")
    code, out, _ = run_carve("verify", *MISSION, UNSAFE, "--cache", cache)
    again_code, again, _ = run_carve("verify", *MISSION, UNSAFE, "--cache", cache)
    assert code == again_code == 1
    assert again.rstrip().endswith(SUMMARY + "; 18 from the cache")
    assert "[cached: auto:explicit, 0.00 s]" in again


def test_trace_out_with_many_trees_writes_one_replayable_trace_per_tree(tmp_path: Path) -> None:
    traces = tmp_path / "traces"
    run_carve("verify", *MISSION, UNSAFE, "--trace-out", str(traces))
    written = sorted(p.name for p in traces.iterdir())
    assert len(written) == 4  # the mission's witness, each unsafe tree's counterexample
    unsafe = next(p for p in traces.iterdir() if "parallel_same_arm" in p.name)
    code, out, _ = run_carve("replay", str(unsafe))
    assert code == 0, out


@pytest.mark.parametrize("shard", ["0/2", "3/2", "x"])
def test_a_bad_shard_is_bad_input(shard: str) -> None:
    code, _, err = run_carve("verify", *MISSION, "--shard", shard)
    assert code == 2 and "--shard" in err


def _verdict_lines(out: str) -> list[str]:
    return [line.split("  [")[0] for line in out.splitlines() if line.startswith("== ") or "  [" in line]


def test_jobs_decides_the_trees_on_several_processes_with_the_verdicts_of_one() -> None:
    code, out, _ = run_carve("verify", *MISSION, UNSAFE)
    code2, out2, _ = run_carve("verify", *MISSION, UNSAFE, "--jobs", "2")
    assert code == code2 == 1
    assert _verdict_lines(out2) == _verdict_lines(out) and out2.rstrip().endswith(SUMMARY)


def test_worker_processes_know_the_commands_plugins_and_palettes() -> None:
    example = ROOT / "examples/plugins"
    args = [str(example / "restore_config.xml"), str(example / "restore_config.yaml"), *MISSION,
            "--plugin", str(example / "restore_config.py"), "--nodes", str(example / "restore_config.nodes.xml")]
    code, out, err = run_carve("verify", *args)
    code2, out2, err2 = run_carve("verify", *args, "--jobs", "2")
    assert code == code2 == 1, err2  # the example's slow_until_kitchen is violated
    assert _verdict_lines(out2) == _verdict_lines(out)
    assert "VIOLATED   slow_until_kitchen at tick 2  [auto:explicit" in out2
