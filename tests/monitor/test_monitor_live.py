"""carve monitor against real BehaviorTree.CPP 4.8.2 (behaviortreepy) running in another process."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path
from typing import Iterator

import pytest

from tests.monitor.helpers import CASES, ROOT, Executor, monitor, needs_executor

pytestmark = pytest.mark.groot2


@pytest.fixture
def executor_of(tmp_path: Path) -> Iterator[type[Executor]]:
    started: list[Executor] = []

    def start(tree: Path, script: Path) -> Executor:
        needs_executor()
        executor = Executor(tree, script, tmp_path / f"{tree.stem}.log.jsonl").start()
        started.append(executor)
        return executor

    yield start  # type: ignore[misc]
    for executor in started:
        executor.stop()


def _verdicts(trace: Path) -> dict[str, str]:
    last = [json.loads(line) for line in trace.read_text().splitlines() if '"kind":"tick"' in line][-1]
    return {record["property"]: record["state"] for record in last["monitors"]}


def test_a_tree_that_keeps_every_property_ends_with_every_monitor_satisfied(executor_of, tmp_path: Path) -> None:
    executor = executor_of(CASES / "fetch.xml", CASES / "fetch.script")
    trace = tmp_path / "fetch.jsonl"
    result = monitor(executor, CASES / "fetch.xml", CASES / "fetch.yaml", trace)
    assert result.exit_code == 0, result.out + result.err
    ticks = executor.ticks()
    assert ticks[-1]["root"] == "SUCCESS"
    changed = [t for t in ticks if any(not e.endswith(":R") for e in t["leaves"]) or t["tick"] == 1]
    assert f"followed {len(changed)} ticks (those the stream shows" in result.out  # a leaf RUNNING again: unseen
    assert "the root returned SUCCESS" in result.out
    verdicts = _verdicts(trace)
    assert set(verdicts.values()) == {"satisfied"}, verdicts
    assert {"base_still_while_grasping", "no_grasp_before_found", "grasp_ends_soon", "ends_within_16_ticks",
            "resource_exclusion", "contract:grasp_left"} <= set(verdicts)


def test_a_safety_violation_is_reported_at_the_tick_the_executor_ran_both_grasps(executor_of, tmp_path: Path) -> None:
    executor = executor_of(CASES / "two_arms.xml", CASES / "two_arms.script")
    trace = tmp_path / "two_arms.jsonl"
    result = monitor(executor, CASES / "two_arms.xml", CASES / "two_arms.yaml", trace)
    assert result.exit_code == 1, result.out + result.err
    ticks = executor.ticks()
    both = next(t for t in ticks if {"grasp_a:R", "grasp_b:R"} <= set(t["leaves"]))
    match = re.search(r"^ *(\d+) @(\d+)ms RUNNING [^\n]*\n(?: *!![^\n]*\n)*? *!! one_grasp_at_a_time violated at "
                      r"tick \1:", result.out, re.M)
    assert match, result.out
    # the same tick: its time on the executor's clock, from its first tick (which ends at at_s of tick 1)
    at_s = int(match.group(2)) / 1000
    assert abs((both["at_s"] - ticks[0]["at_s"]) - at_s) < executor.period_ms / 2000, (both, match.group(0))
    assert f"resource_exclusion violated at tick {match.group(1)}: grasp_a and grasp_b both hold right_arm" \
        in result.out
    assert _verdicts(trace)["one_grasp_at_a_time"] == "violated"


def test_an_executor_running_another_tree_is_refused_with_the_first_differing_uid(executor_of, tmp_path: Path) -> None:
    executor = executor_of(CASES / "other.xml", CASES / "fetch.script")
    result = monitor(executor, CASES / "fetch.xml", CASES / "fetch.yaml", tmp_path / "t.jsonl", go=False)
    assert result.exit_code == 2, result.out + result.err
    assert "runs another tree than" in result.err
    assert ("uid 7: expected GraspLeft 'grasp_left' under uid 5 (" in result.err and
            "fetch.xml:11), found GraspLeft 'grasp_with_left' under uid 5" in result.err), result.err


def test_the_monitor_s_trace_replays_on_the_model_carve_verify_checks(executor_of, tmp_path: Path) -> None:
    executor = executor_of(CASES / "fetch.xml", CASES / "fetch.script")
    trace = tmp_path / "fetch.jsonl"
    result = monitor(executor, CASES / "fetch.xml", CASES / "fetch.yaml", trace)
    assert result.exit_code == 0
    followed = re.search(r"followed (\d+) ticks", result.out)
    assert followed
    replayed = subprocess.run([sys.executable, "-m", "carve.cli", "replay", str(trace)], cwd=ROOT,
                              capture_output=True, text=True, timeout=60)
    assert replayed.returncode == 0, replayed.stdout + replayed.stderr
    assert f"the run replays on the model carve verify checks: {followed.group(1)} ticks" in replayed.stdout


def test_no_executor_at_the_address_is_bad_input(tmp_path: Path) -> None:
    needs_executor()
    from tests.groot2.helpers import free_port_pair

    result = subprocess.run([sys.executable, "-m", "carve.cli", "monitor", f"groot2://127.0.0.1:{free_port_pair()}",
                             str(CASES / "fetch.xml"), str(CASES / "fetch.yaml"), "--timeout", "0.3",
                             "--trace-out", str(tmp_path / "t.jsonl")], cwd=ROOT, capture_output=True, text=True,
                            timeout=60)
    assert result.returncode == 2
    assert "no Groot2 publisher answers at groot2://127.0.0.1:" in result.stderr
