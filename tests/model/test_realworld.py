"""Acceptance on real files: 301 BehaviorTree.CPP trees from public robotics projects.

Every file of ``tests/realworld/data`` has its outcome pinned here, so that a regression
shows as the file it breaks:

- it loads and compiles into an :class:`~carve.runtime.engine.Engine`, with exactly the
  loader warnings of :data:`WARNED` (none for most files): that includes the files that
  are not well-formed XML but that BT.CPP's tinyxml2 reads (:data:`NOT_XML`);
- or it is refused, as listed in :data:`UNLOADABLE`, with the error carve must give (at a
  line of the file) and the reason, always one that BT.CPP shares (:class:`Why`).

:func:`load_report` counts the outcome; run ``pytest -s -k report`` to see it.
"""

from __future__ import annotations

import collections
import enum
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import pytest
from lxml import etree

from carve.errors import CarveError
from carve.model import xml_repair
from carve.model.ir import Category, Tree
from carve.model.xml_loader import load_tree, load_tree_string
from carve.runtime.engine import Engine
from carve.runtime.machine import TickMode
from carve.runtime.scripted import parse_script_text
from carve.runtime.tick_trace import scripted_trace

DATA = Path(__file__).resolve().parents[1] / "realworld" / "data"
FILES = sorted(path.name for path in DATA.glob("*.xml"))


class Why(enum.Enum):
    """Why a file does not load: each a reason for which BT.CPP does not build it either."""

    UNSUPPLIED = ("it uses a control node or decorator that nobody supplied (its project registers it in C++; "
                  "carve takes one from a plugin)")
    INCLUDE_MISSING = "a file it includes is not in the corpus"
    BROKEN = "BehaviorTree.CPP rejects it too, or fails as soon as it ticks the node"


#: Files that are not well-formed XML but that tinyxml2 reads: the warning, its line.
NOT_XML: dict[str, tuple[str, int]] = {
    "Adlink-ROS_BT_ros2_bt_xml_bt_openvino_teleop.xml": ("xml-unescaped-lt", 6),
    "CARVE-ROBMOSYS_BTCompiler_groot_carve_use_case_2.xml": ("xml-comment-dashes", 2),
    "CARVE-ROBMOSYS_BTCompiler_groot_carve_use_case_3.xml": ("xml-comment-dashes", 2),
    "CARVE-ROBMOSYS_BTCompiler_use_cases_final_uc1_bt_groot_FAIL.xml": ("xml-comment-dashes", 2),
    "CARVE-ROBMOSYS_BTCompiler_use_cases_final_uc2.1_groot_bt_groot_2.1a.xml": ("xml-comment-dashes", 2),
    "CARVE-ROBMOSYS_BTCompiler_use_cases_final_uc3_bt_groot.xml": ("xml-comment-dashes", 2),
    "JustinHartantoHung_bt_ros2_spinattempt_fail_bt_xml_bt_openvino_teleop.xml": ("xml-unescaped-lt", 6),
    "fkanehiro_etc_bt_example2.1.xml": ("xml-comment-dashes", 2),
    "rshorton_elsabot_bt_bt_xml_bt_robot_seek_test3.xml": ("xml-comment-dashes", 6),
}

#: Files that load with loader warnings, and their rules (every other file that loads has none).
WARNED: dict[str, tuple[str, ...]] = {
    "Adlink-ROS_BT_ros2_bt_xml_bt_openvino_teleop.xml": ("xml-unescaped-lt",),
    "JustinHartantoHung_bt_ros2_spinattempt_fail_bt_xml_bt_openvino_teleop.xml": ("xml-unescaped-lt",),
    # Their <TreeNodesModel> declares no ports for nodes that have some in C++.
    "SCOPE-ROBMOSYS_IROS2021-experiments_src_BT_test_battery_BT.xml": ("port-not-in-model",),
    "fkanehiro_etc_bt_example2.1.xml": ("port-not-in-model", "xml-comment-dashes"),
    "rshorton_elsabot_bt_bt_xml_bt_robot_seek_test3.xml": ("xml-comment-dashes",),
}

_UNSUPPLIED_ROOT = (Why.UNSUPPLIED, "unknown node type 'Root' with children")  # the BTCompiler's own root node
_INCLUDED_FILE_MISSING = (Why.INCLUDE_MISSING, "included file not found")  # the corpus lacks Check.xml

#: Files that do not load: why, and what carve's error must say.
UNLOADABLE: dict[str, tuple[Why, str]] = {
    "CARVE-ROBMOSYS_BTCompiler_groot_carve_use_case_2.xml": _UNSUPPLIED_ROOT,
    "CARVE-ROBMOSYS_BTCompiler_groot_carve_use_case_3.xml": _UNSUPPLIED_ROOT,
    "CARVE-ROBMOSYS_BTCompiler_use_cases_final_uc1_bt_groot_FAIL.xml": _UNSUPPLIED_ROOT,
    "CARVE-ROBMOSYS_BTCompiler_use_cases_final_uc2.1_groot_bt_groot_1_1.xml": _UNSUPPLIED_ROOT,
    "CARVE-ROBMOSYS_BTCompiler_use_cases_final_uc2.1_groot_bt_groot_2.1a.xml": _UNSUPPLIED_ROOT,
    "CARVE-ROBMOSYS_BTCompiler_use_cases_final_uc3_bt_groot.xml": _UNSUPPLIED_ROOT,
    "AndreasZachariae_PeTRA_petra_central_control_behaviors_MainTreeForGroot.xml":
        (Why.UNSUPPLIED, "unknown node type 'BehaviorSwitch' with children"),
    "CMU-cabot_cabot_cabot_bt_behavior_trees_navigate_w_replanning_and_recovery.xml":
        (Why.UNSUPPLIED, "unknown node type 'RestoreConfig' with children"),
    "ChrisScianna_ROS-Underwater-RnD_mission_control_test_test_files_test_missions_missionTest.xml":
        (Why.UNSUPPLIED, "unknown node type 'DelayFor' with children"),
    "IntelligentRoboticsLabs_robocup2020_behavior_trees_bt_receptionist.xml":
        (Why.UNSUPPLIED, "unknown node type 'ActivationSequence' with children"),
    "IntelligentRoboticsLabs_robocup2020_behavior_trees_bt_serving_drinks.xml":
        (Why.UNSUPPLIED, "unknown node type 'ActivationSequence' with children"),
    "RoboJackets_stsl_mission_orchestration_behavior_trees_mineral_tracking_test_tree.xml":
        (Why.UNSUPPLIED, "unknown node type 'ForEachMineralSample' with children"),
    "grvcTeam_aerialcore_planning_human_aware_collaboration_planner_src_behaviour_tree.xml":
        (Why.UNSUPPLIED, "unknown node type 'ForceRunning' with children"),
    "jiri-otoupal_Ingnomia-master_content_ai_gnome_standard.xml":
        (Why.UNSUPPLIED, "unknown node type 'BB_Precondition' with children"),
    "miccol_TRO2021-code_xmls_abs_progress_example.xml":
        (Why.UNSUPPLIED, "unknown node type 'AbsoluteProgressSync' with children"),
    "robotechvision_rtv_nav2_indoor_navigation_behavior_trees_indoor_replanning_and_recovery.xml":
        (Why.UNSUPPLIED, "unknown node type 'ResetterNode' with children"),
    "QianleLi_behaviorTree_examples_test_files_subtree_test.xml": _INCLUDED_FILE_MISSING,
    "alexandrethm_mecatro-P17_libs_BehaviorTree.CPP-master_examples_test_files_subtree_test.xml":
        _INCLUDED_FILE_MISSING,
    "galbra92_indoors_PBM_dependencies_lib_BehaviorTree_examples_test_files_subtree_test.xml":
        _INCLUDED_FILE_MISSING,
    "glpuga_airlab_stocking_challenge_2021_workspace_third_party_BehaviorTree.CPP_examples_test_files_subtree_test.xml":
        _INCLUDED_FILE_MISSING,
    "esromneb_AsyncBehaviorTree_test_btrees_subtree4.xml": (Why.BROKEN, "main_tree_to_execute names an unknown tree"),
    "esromneb_AsyncBehaviorTree_test_btrees_subtree5.xml": (Why.BROKEN, "main_tree_to_execute names an unknown tree"),
    "glpuga_airlab_stocking_challenge_2021_workspace_third_party_Groot_test_data_custom_ports.xml":
        (Why.BROKEN, "SubTree refers to an unknown tree 'LotOfStuff'"),
    "rschurade_Ingnomia_content_ai_egg.xml": (Why.BROKEN, "ForceSuccess takes exactly 1 child"),
    "MiRON-project_bundles_ModelRepository_RetirementHome_main.xml": (Why.BROKEN, "Switch2 takes exactly 3 children"),
    "Song-MS_tms_rc_smartpal_pkg_src_ros_tms_tms_rc_tms_rc_bot_behavior_trees_parallel.xml":
        (Why.BROKEN, "unknown node type 'ParallelNode' with children: it is BehaviorTree.CPP 2.x's"),
    "ccmarquez_rosnavigation2copy_nav2_bt_navigator_behavior_trees_parallel.xml":
        (Why.BROKEN, "unknown node type 'ParallelNode' with children: it is BehaviorTree.CPP 2.x's"),
}

LOADABLE = [name for name in FILES if name not in UNLOADABLE]


@cache
def _outcome(name: str) -> Tree | CarveError:
    """What loading and compiling the file gives: the tree, or the error."""
    try:
        tree = load_tree(DATA / name)
        Engine(tree)
    except CarveError as error:
        return error
    return tree


@dataclass(frozen=True)
class LoadReport:
    """How many files of the corpus load, and why the others do not."""

    files: int
    loaded: int
    warned: int
    refused: dict[Why, int]

    def __str__(self) -> str:
        reasons = "; ".join(f"{count} {why.name.lower()}" for why, count in self.refused.items())
        return (f"{self.loaded}/{self.files} files load ({self.warned} with warnings); "
                f"{self.files - self.loaded} refused for reasons BehaviorTree.CPP shares: {reasons}")


def load_report() -> LoadReport:
    """Load every file of the corpus and count."""
    trees = [outcome for outcome in map(_outcome, FILES) if isinstance(outcome, Tree)]
    refused = collections.Counter(UNLOADABLE[name][0] for name in FILES if isinstance(_outcome(name), CarveError))
    return LoadReport(len(FILES), len(trees), sum(1 for tree in trees if tree.warnings),
                      {why: refused[why] for why in Why})


def test_the_corpus_is_complete() -> None:
    assert len(FILES) == 301
    assert set(NOT_XML) | set(WARNED) | set(UNLOADABLE) <= set(FILES)


def test_the_not_xml_table_lists_exactly_the_files_that_are_not_well_formed_xml() -> None:
    def malformed(name: str) -> bool:
        try:
            etree.parse(str(DATA / name))
        except etree.XMLSyntaxError:
            return True
        return False

    assert {name for name in FILES if malformed(name)} == set(NOT_XML)


@pytest.mark.parametrize("name", sorted(NOT_XML))
def test_a_file_that_only_tinyxml2_reads_is_read_with_a_warning_at_the_line_of_the_problem(name: str) -> None:
    repaired = xml_repair.repair((DATA / name).read_bytes())
    etree.fromstring(repaired.data)
    assert NOT_XML[name] in [(r.rule, r.line) for r in repaired.repairs]
    outcome = _outcome(name)
    if isinstance(outcome, Tree):
        assert NOT_XML[name] in [(w.rule, w.location.line) for w in outcome.warnings]
    else:
        assert "malformed XML" not in outcome.message


@pytest.mark.parametrize("name", LOADABLE)
def test_a_file_loads_and_compiles_with_exactly_its_warnings(name: str) -> None:
    outcome = _outcome(name)
    assert isinstance(outcome, Tree), str(outcome)
    assert tuple(sorted({w.rule for w in outcome.warnings})) == WARNED.get(name, ())


@pytest.mark.parametrize("name", sorted(UNLOADABLE))
def test_a_listed_file_fails_with_its_error_at_a_line_of_the_file(name: str) -> None:
    error = _outcome(name)
    assert isinstance(error, CarveError), "loads now: remove it from UNLOADABLE"
    assert UNLOADABLE[name][1] in str(error)
    assert error.location is not None and error.location.file == str(DATA / name) and error.location.line > 0


def test_a_node_nobody_supplied_is_refused_with_how_to_supply_it() -> None:
    for name, (why, _) in UNLOADABLE.items():
        if why is Why.UNSUPPLIED:
            error = _outcome(name)
            assert isinstance(error, CarveError) and "--plugin MODULE" in str(error), name


def test_the_report_counts_every_file_and_every_reason() -> None:
    report = load_report()
    print(report)
    assert report.loaded == len(LOADABLE) and report.warned == len(WARNED)
    assert sum(report.refused.values()) == len(UNLOADABLE)


# --- The BT.CPP 3 rules the files rely on (a file without BTCPP_format is a v3 file) ----

def _v3(body: str, *trees: str) -> str:
    return f'<root main_tree_to_execute="Main"><BehaviorTree ID="Main">{body}</BehaviorTree>{"".join(trees)}</root>'


def _v3_trace(body: str, script: str, ticks: int) -> list[str]:
    return scripted_trace(load_tree_string(_v3(body)), parse_script_text(script), ticks, TickMode.ROOT)


def test_a_v3_parallel_threshold_succeeds_at_that_many_successes_and_fails_only_when_success_is_impossible() -> None:
    body = '<Parallel threshold="2"><A name="a"/><A name="b"/><A name="c"/></Parallel>'
    assert _v3_trace(body, "a: F\nb: R, S\nc: R, S", 2) == ["1 RUNNING a:F b:R c:R", "2 SUCCESS b:S c:S"]
    assert _v3_trace(body, "a: F\nb: F\nc: R", 1) == ["1 FAILURE a:F b:F"]


def test_a_v3_parallel_reads_success_and_failure_thresholds_as_bt_cpp_3_8_does() -> None:
    body = '<Parallel success_threshold="1" failure_threshold="2"><A name="a"/><A name="b"/><A name="c"/></Parallel>'
    assert _v3_trace(body, "a: F\nb: F\nc: R", 1) == ["1 FAILURE a:F b:F"]
    assert _v3_trace(body, "a: F\nb: S", 1) == ["1 SUCCESS a:F b:S"]


def test_a_v3_parallel_without_a_success_threshold_is_an_error() -> None:
    with pytest.raises(CarveError, match="Parallel needs a success threshold"):
        load_tree_string(_v3('<Parallel failure_threshold="1"><A name="a"/></Parallel>'))


def test_a_v3_parallel_does_not_know_the_v4_port_names() -> None:
    with pytest.raises(CarveError, match="'success_count' is not a port of Parallel"):
        load_tree_string(_v3('<Parallel success_count="1"><A name="a"/></Parallel>'))


def test_bt_cpp_3_had_no_sleep_so_a_v3_sleep_is_a_project_action() -> None:
    tree = load_tree_string(_v3('<Action ID="Sleep"/>'))
    assert tree.root.id == "Sleep" and tree.root.category is Category.ACTION and not tree.root.ports


def test_a_v4_decorator_in_a_v3_file_is_unknown_and_the_error_says_why() -> None:
    with pytest.raises(CarveError) as info:
        load_tree_string(_v3('<Precondition if="true"><A name="a"/></Precondition>'))
    assert "unknown node type 'Precondition' with children: Precondition is a BT.CPP 4 node" in str(info.value)
    assert "no BTCPP_format" in str(info.value)


def test_a_v3_subtree_remaps_each_attribute_to_the_parent_entry_it_names_as_written() -> None:
    tree = load_tree_string(_v3('<SubTree ID="Go" target="Goal_a" goal="{g}" name="ignored"/>',
                                '<BehaviorTree ID="Go"><A name="a"/></BehaviorTree>'))
    assert tree.root.name == "Go"
    assert tree.root.subtree is not None and tree.root.subtree.remap == (("target", "Goal_a"), ("goal", "{g}"))


def test_a_v3_subtree_plus_reads_braces_as_remaps_and_shared_blackboard_as_a_literal() -> None:
    tree = load_tree_string(_v3('<SubTreePlus ID="Go" x="{px}" y="4.1" __shared_blackboard="true" __autoremap="1"/>',
                                '<BehaviorTree ID="Go"><A name="a"/></BehaviorTree>'))
    scope = tree.root.subtree
    assert scope is not None and not scope.shared and scope.autoremap
    assert scope.remap == (("x", "px"),) and scope.literals == (("y", "4.1"), ("__shared_blackboard", "true"))


def test_a_v3_shared_subtree_uses_its_parents_blackboard() -> None:
    tree = load_tree_string(_v3('<SubTree ID="Go" __shared_blackboard="true"/>',
                                '<BehaviorTree ID="Go"><A name="a"/></BehaviorTree>'))
    assert tree.root.subtree is not None and tree.root.subtree.shared and tree.root.children[0].scope == 0
