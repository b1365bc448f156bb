"""Lints that fall out of the model: dead nodes, leaves without contracts, unwritten entries."""

from __future__ import annotations

import time
from pathlib import Path

from carve.check.lints import lint, tree_lints
from carve.check.system import System
from carve.model.properties_yaml import load_for_tree
from carve.model.xml_loader import load_tree

CONTRACTS = """world:
  ready: {type: bool, initial: true}
blackboard:
  battery: {type: int, min: 0, max: 100, initial: 50}
contracts:
  IsReady:
    kind: condition
    returns: ready
  Work:
    kind: action
    running: false
    outcomes: [SUCCESS]
"""


def _lints(tmp_path: Path, body: str) -> list[str]:
    (tmp_path / "t.xml").write_text(f'<root BTCPP_format="4"><BehaviorTree ID="M">\n{body}\n</BehaviorTree></root>')
    (tmp_path / "c.yaml").write_text(CONTRACTS)
    (tmp_path / "p.yaml").write_text("contracts: [c.yaml]\nproperties: []\n")
    tree = load_tree(tmp_path / "t.xml")
    bound, _ = load_for_tree(tmp_path / "p.yaml", tree)
    return [str(item) for item in lint(tree, bound, System(tree, bound))]


def test_a_fallback_child_after_one_that_always_succeeds_is_reported_dead(tmp_path: Path) -> None:
    found = _lints(tmp_path, '<Fallback name="f"><IsReady name="ready"/><Work name="backup"/></Fallback>')
    assert any("backup is never ticked: the earlier children of f always succeed" in text and ":2:" in text
               for text in found)


def test_a_leaf_without_a_contract_is_reported(tmp_path: Path) -> None:
    found = _lints(tmp_path, '<Sequence><Work name="w"/><Dance name="dance"/></Sequence>')
    assert any("leaf dance (Dance) has no contract" in text for text in found)


def test_an_entry_read_but_never_written_is_reported(tmp_path: Path) -> None:
    found = _lints(tmp_path, '<Sequence><ScriptCondition code="battery &gt; 0"/><Work name="w"/></Sequence>')
    assert any("reads the entry 'battery', which nothing in the tree writes" in text for text in found)


def test_a_tree_without_problems_has_no_lints(tmp_path: Path) -> None:
    assert _lints(tmp_path, '<Sequence><Script code="n := 1"/><ScriptCondition code="n == 1"/>'
                            '<Work name="w"/></Sequence>') == []


def test_the_never_ticked_lint_gives_up_within_its_time_limit_on_a_tick_that_branches_exponentially(
        tmp_path: Path) -> None:
    # 3^20 ways for one tick to go: the lint must stop exploring, say nothing, and not hang
    body = "<Sequence>" + "".join(f'<ForceSuccess><Skill name="s{i}"/></ForceSuccess>' for i in range(20)) + \
        '<Work name="last"/></Sequence>'
    (tmp_path / "t.xml").write_text(f'<root BTCPP_format="4"><BehaviorTree ID="M">\n{body}\n</BehaviorTree></root>')
    (tmp_path / "c.yaml").write_text(CONTRACTS)
    (tmp_path / "p.yaml").write_text("contracts: [c.yaml]\nproperties: []\n")
    tree = load_tree(tmp_path / "t.xml")
    bound, _ = load_for_tree(tmp_path / "p.yaml", tree)
    start = time.monotonic()
    found = lint(tree, bound, System(tree, bound), timeout_s=0.5)
    assert time.monotonic() - start < 5
    assert not any("never-ticked" in str(item) for item in found)
    assert any("s0 (Skill) has no contract" in str(item) for item in found)  # the other lints still report


def test_a_retry_forever_over_a_leaf_that_may_fail_at_once_is_a_tick_that_may_never_return(tmp_path: Path) -> None:
    # Work always succeeds at once: the Repeat re-ticks it in the same tickOnce forever
    found = _lints(tmp_path, '<Repeat name="forever" num_cycles="-1"><Work name="work"/></Repeat>')
    assert any("a tick may never return: forever can re-tick its children forever" in text and ":2:" in text and
               "[tick-never-returns]" in text for text in found), found


def test_a_retry_forever_whose_child_always_runs_first_returns_every_tick(tmp_path: Path) -> None:
    found = _lints(tmp_path, '<Repeat name="forever" num_cycles="-1"><Sequence><Sleep msec="100"/>'
                             '<Work name="work"/></Sequence></Repeat>')
    assert not any("tick-never-returns" in text for text in found), found


def test_carve_lint_warns_about_a_retry_forever_from_the_tree_alone(tmp_path: Path) -> None:
    (tmp_path / "t.xml").write_text('<root BTCPP_format="4"><BehaviorTree ID="M">\n<RetryUntilSuccessful '
                                    'name="again" num_attempts="-1"><Grasp/></RetryUntilSuccessful>\n'
                                    '</BehaviorTree></root>')
    (tmp_path / "ok.xml").write_text('<root BTCPP_format="4"><BehaviorTree ID="M">\n<RetryUntilSuccessful '
                                     'num_attempts="-1"><Delay delay_msec="200"><Grasp/></Delay>'
                                     '</RetryUntilSuccessful>\n</BehaviorTree></root>')
    warnings = [str(w) for w in tree_lints(load_tree(tmp_path / "t.xml"))]
    assert len(warnings) == 1 and ":2: warning: again (RetryUntilSuccessful, num_attempts=-1)" in warnings[0]
    assert "[retry-forever-at-once]" in warnings[0]
    assert tree_lints(load_tree(tmp_path / "ok.xml")) == []
