"""Acceptance on real files: 301 BehaviorTree.CPP trees from public robotics projects.

Every well-formed file of ``tests/realworld/data`` loads and compiles into an
:class:`~carve.runtime.engine.Engine`, or is listed in :data:`UNLOADABLE` with the error
carve must give (at a line of the file) and why it cannot load. The malformed files fail
with a :class:`~carve.errors.CarveError` carrying the line of the problem.

:func:`load_report` counts the outcome. Of the well-formed files that BehaviorTree.CPP
itself can load, at least 95% must load in carve; the files that BT.CPP rejects or fails
on as well (:attr:`Why.BROKEN`) are listed but not counted against that share.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import pytest
from lxml import etree

from carve.errors import CarveError
from carve.model.ir import Category
from carve.model.xml_loader import load_tree, load_tree_string
from carve.runtime.engine import Engine
from carve.runtime.machine import TickMode
from carve.runtime.scripted import parse_script_text
from carve.runtime.tick_trace import scripted_trace

DATA = Path(__file__).resolve().parents[1] / "realworld" / "data"
FILES = sorted(path.name for path in DATA.glob("*.xml"))


class Why(enum.Enum):
    """Why a well-formed file does not load."""

    PROJECT = "it uses a control node or decorator of its own project, which carve does not know"
    BROKEN = "BehaviorTree.CPP rejects it too, or fails as soon as it ticks the node"
    STRICTER = "carve checks what BehaviorTree.CPP does not (the file contradicts itself)"


#: Files that are not well-formed XML, and the line of the problem.
MALFORMED: dict[str, int] = {
    "Adlink-ROS_BT_ros2_bt_xml_bt_openvino_teleop.xml": 6,  # '<' in an attribute value
    "CARVE-ROBMOSYS_BTCompiler_groot_carve_use_case_2.xml": 2,  # '--' inside a comment
    "CARVE-ROBMOSYS_BTCompiler_groot_carve_use_case_3.xml": 2,
    "CARVE-ROBMOSYS_BTCompiler_use_cases_final_uc1_bt_groot_FAIL.xml": 2,
    "CARVE-ROBMOSYS_BTCompiler_use_cases_final_uc2.1_groot_bt_groot_2.1a.xml": 2,
    "CARVE-ROBMOSYS_BTCompiler_use_cases_final_uc3_bt_groot.xml": 2,
    "JustinHartantoHung_bt_ros2_spinattempt_fail_bt_xml_bt_openvino_teleop.xml": 6,
    "fkanehiro_etc_bt_example2.1.xml": 2,
    "rshorton_elsabot_bt_bt_xml_bt_robot_seek_test3.xml": 6,
}

_INCLUDED_FILE_MISSING = (Why.BROKEN, "included file not found")  # the corpus lacks Check.xml

#: Well-formed files that do not load: why, and what carve's error must say.
UNLOADABLE: dict[str, tuple[Why, str]] = {
    "CARVE-ROBMOSYS_BTCompiler_use_cases_final_uc2.1_groot_bt_groot_1_1.xml":
        (Why.PROJECT, "unknown node type 'Root' with children"),
    "CMU-cabot_cabot_cabot_bt_behavior_trees_navigate_w_replanning_and_recovery.xml":
        (Why.PROJECT, "unknown node type 'RestoreConfig' with children"),
    "ChrisScianna_ROS-Underwater-RnD_mission_control_test_test_files_test_missions_missionTest.xml":
        (Why.PROJECT, "unknown node type 'DelayFor' with children"),
    "IntelligentRoboticsLabs_robocup2020_behavior_trees_bt_receptionist.xml":
        (Why.PROJECT, "unknown node type 'ActivationSequence' with children"),
    "IntelligentRoboticsLabs_robocup2020_behavior_trees_bt_serving_drinks.xml":
        (Why.PROJECT, "unknown node type 'ActivationSequence' with children"),
    "RoboJackets_stsl_mission_orchestration_behavior_trees_mineral_tracking_test_tree.xml":
        (Why.PROJECT, "unknown node type 'ForEachMineralSample' with children"),
    "grvcTeam_aerialcore_planning_human_aware_collaboration_planner_src_behaviour_tree.xml":
        (Why.PROJECT, "unknown node type 'ForceRunning' with children"),
    "jiri-otoupal_Ingnomia-master_content_ai_gnome_standard.xml":
        (Why.PROJECT, "unknown node type 'BB_Precondition' with children"),
    "miccol_TRO2021-code_xmls_abs_progress_example.xml":
        (Why.PROJECT, "unknown node type 'AbsoluteProgressSync' with children"),
    "robotechvision_rtv_nav2_indoor_navigation_behavior_trees_indoor_replanning_and_recovery.xml":
        (Why.PROJECT, "unknown node type 'ResetterNode' with children"),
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
    "SCOPE-ROBMOSYS_IROS2021-experiments_src_BT_test_battery_BT.xml":
        (Why.STRICTER, "'port_name' is not a port of YARPCondition"),  # its model declares no ports
    "AndreasZachariae_PeTRA_petra_central_control_behaviors_MainTreeForGroot.xml":
        (Why.STRICTER, "unexpected <input_port> in <TreeNodesModel>"),  # and BehaviorSwitch is its own
    "esromneb_AsyncBehaviorTree_test_btrees_testTree16_default.xml":
        (Why.STRICTER, "unknown special attribute '_in_0' on addObjOut"),  # a JavaScript engine's convention
    "esromneb_AsyncBehaviorTree_test_btrees_testTree16a.xml":
        (Why.STRICTER, "unknown special attribute '_in_0' on addObjOut"),
}

WELL_FORMED = [name for name in FILES if name not in MALFORMED]
LOADABLE = [name for name in WELL_FORMED if name not in UNLOADABLE]


@cache
def _outcome(name: str) -> CarveError | None:
    """What loading and compiling the file gives: None, or the error."""
    try:
        Engine(load_tree(DATA / name))
    except CarveError as error:
        return error
    return None


@dataclass(frozen=True)
class LoadReport:
    """How many files of the corpus load."""

    files: int
    well_formed: int
    loaded: int
    broken: int  # well-formed files that BehaviorTree.CPP does not accept either

    @property
    def share(self) -> float:
        """Loaded / well-formed."""
        return self.loaded / self.well_formed

    @property
    def share_of_accepted(self) -> float:
        """Loaded / well-formed files that BehaviorTree.CPP accepts."""
        return self.loaded / (self.well_formed - self.broken)

    def __str__(self) -> str:
        return (f"{self.loaded}/{self.well_formed} well-formed files load ({self.share:.1%}); "
                f"{self.loaded}/{self.well_formed - self.broken} of those BehaviorTree.CPP accepts "
                f"({self.share_of_accepted:.1%}); {self.files - self.well_formed} of {self.files} files are malformed")


def load_report() -> LoadReport:
    """Load every well-formed file of the corpus and count."""
    loaded = sum(1 for name in WELL_FORMED if _outcome(name) is None)
    broken = sum(1 for why, _ in UNLOADABLE.values() if why is Why.BROKEN)
    return LoadReport(len(FILES), len(WELL_FORMED), loaded, broken)


def test_the_corpus_is_complete() -> None:
    assert len(FILES) == 301
    assert set(MALFORMED) | set(UNLOADABLE) <= set(FILES)


def test_the_malformed_table_lists_exactly_the_files_that_are_not_well_formed_xml() -> None:
    def malformed(name: str) -> bool:
        try:
            etree.parse(str(DATA / name))
        except etree.XMLSyntaxError:
            return True
        return False

    assert {name for name in FILES if malformed(name)} == set(MALFORMED)


@pytest.mark.parametrize("name", sorted(MALFORMED))
def test_a_malformed_file_fails_with_a_carve_error_at_the_line_of_the_problem(name: str) -> None:
    error = _outcome(name)
    assert error is not None and "malformed XML" in error.message
    assert error.location is not None and error.location.line == MALFORMED[name]


@pytest.mark.parametrize("name", LOADABLE)
def test_a_well_formed_file_loads_and_compiles(name: str) -> None:
    error = _outcome(name)
    assert error is None, str(error)


@pytest.mark.parametrize("name", sorted(UNLOADABLE))
def test_a_listed_file_fails_with_its_error_at_a_line_of_the_file(name: str) -> None:
    error = _outcome(name)
    assert error is not None, "loads now: remove it from UNLOADABLE"
    assert UNLOADABLE[name][1] in str(error)
    assert error.location is not None and error.location.file == str(DATA / name) and error.location.line > 0


def test_at_least_95_percent_of_the_well_formed_files_that_behaviortree_cpp_accepts_load() -> None:
    report = load_report()
    print(report)
    assert report.loaded == len(LOADABLE)
    assert report.share_of_accepted >= 0.95


# --- The BT.CPP 3 rules the files rely on (a file without BTCPP_format is a v3 file) ----

def _v3(body: str, *trees: str) -> str:
    return f'<root main_tree_to_execute="Main"><BehaviorTree ID="Main">{body}</BehaviorTree>{"".join(trees)}</root>'


def _v3_trace(body: str, script: str, ticks: int) -> list[str]:
    return scripted_trace(load_tree_string(_v3(body)), parse_script_text(script), ticks, TickMode.ONCE)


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
