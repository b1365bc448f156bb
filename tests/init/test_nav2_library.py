"""carve:contracts/nav2.yaml: it loads, and names only leaves Nav2 ships."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

from carve.init.library import NAV2_LIBRARY, known_ids, library_path, nav2_library
from carve.model.contracts import LeafKind
from carve.model.nav2 import SPECS
from carve.model.properties_yaml import load_for_tree
from carve.model.xml_loader import load_tree
from carve.runtime.registry import runner_factory

#: The action and condition plugins of nav2_behavior_tree (Humble and Jazzy), as the
#: "Behavior Tree XML Nodes" page of Nav2's configuration guide lists them.
DOCUMENTED_ACTIONS = frozenset({
    "Wait", "Spin", "BackUp", "DriveOnHeading", "AssistedTeleop", "ComputePathToPose", "FollowPath",
    "NavigateToPose", "ClearEntireCostmap", "ClearCostmapExceptRegion", "ClearCostmapAroundRobot",
    "ClearCostmapAroundPose", "ReinitializeGlobalLocalization", "TruncatePath", "TruncatePathLocal",
    "PlannerSelector", "ControllerSelector", "SmootherSelector", "GoalCheckerSelector", "ProgressCheckerSelector",
    "NavigateThroughPoses", "ComputePathThroughPoses", "RemovePassedGoals", "CancelControl", "CancelBackUp",
    "CancelSpin", "CancelWait", "CancelDriveOnHeading", "CancelAssistedTeleop", "SmoothPath", "GetPoseFromPath",
})
DOCUMENTED_CONDITIONS = frozenset({
    "GoalReached", "TransformAvailable", "DistanceTraveled", "GoalUpdated", "GlobalUpdatedGoal",
    "InitialPoseReceived", "IsStuck", "TimeExpired", "IsBatteryLow", "IsPathValid", "PathExpiringTimer",
    "AreErrorCodesPresent", "WouldAControllerRecoveryHelp", "WouldAPlannerRecoveryHelp",
    "WouldASmootherRecoveryHelp", "IsBatteryCharging", "ArePosesNear",
})
#: The documented input ports of the nodes whose contracts read a port.
DOCUMENTED_PORTS = {
    "ClearEntireCostmap": {"service_name", "server_timeout"},
    "ClearCostmapExceptRegion": {"service_name", "reset_distance", "server_timeout"},
    "ClearCostmapAroundRobot": {"service_name", "reset_distance", "server_timeout"},
    "ClearCostmapAroundPose": {"service_name", "pose", "reset_distance", "server_timeout"},
}
DATA = Path(__file__).parent / "data"


def test_the_nav2_library_loads_with_carves_checks() -> None:
    library = nav2_library()
    assert library_path().name == "nav2.yaml"
    assert len(library.templates) == len(DOCUMENTED_ACTIONS | DOCUMENTED_CONDITIONS)


def test_every_contract_of_the_library_names_a_leaf_nav2_documents_with_its_kind() -> None:
    for template in nav2_library().templates:
        documented = DOCUMENTED_CONDITIONS if template.kind is LeafKind.CONDITION else DOCUMENTED_ACTIONS
        assert template.leaf_id in documented, template.leaf_id
        assert runner_factory(template.leaf_id) is None, f"{template.leaf_id} is a node carve runs itself"
    assert not known_ids() & {spec.id for spec in SPECS}


def test_the_ports_the_library_reads_are_documented_ports_of_the_node() -> None:
    for template in nav2_library().templates:
        written = " ".join((*template.resources, template.returns or "", template.requires or ""))
        for port in re.findall(r"\$\{?([A-Za-z_][A-Za-z0-9_]*)", written):
            assert port in DOCUMENTED_PORTS.get(template.leaf_id, set()), (template.leaf_id, port)


def test_the_library_promises_no_duration_bound_but_synchronous_selectors_and_no_precondition() -> None:
    for template in nav2_library().templates:
        if template.leaf_id.endswith("Selector"):  # BT::SyncActionNode, as the API docs say
            assert not template.can_run, template.leaf_id
        elif template.kind is LeafKind.ACTION:
            assert template.can_run and template.max_ticks is None and template.min_ticks == 0, template.leaf_id
        assert template.requires is None, template.leaf_id


def test_the_library_holds_the_base_for_every_action_that_moves_the_robot() -> None:
    movers = {"FollowPath", "NavigateToPose", "NavigateThroughPoses", "Spin", "BackUp", "DriveOnHeading",
              "AssistedTeleop"}
    for template in nav2_library().templates:
        assert ("base" in template.resources) == (template.leaf_id in movers), template.leaf_id


def test_a_tree_is_checked_only_with_the_library_variables_it_uses(tmp_path: Path) -> None:
    tree_file = tmp_path / "tree.xml"
    shutil.copy(DATA / "navigate_w_replanning_and_recovery.xml", tree_file)
    (tmp_path / "c.yaml").write_text(f"include: [{NAV2_LIBRARY}]\n"
                                     "blackboard:\n  goal: {type: int, min: 0, max: 0, initial: 0}\n"
                                     "  path: {type: int, min: 0, max: 0, initial: 0}\n")
    (tmp_path / "p.yaml").write_text("contracts: [c.yaml]\nproperties:\n"
                                     "  - {name: low, reachable: battery_low}\n")
    bound, _ = load_for_tree(tmp_path / "p.yaml", load_tree(tree_file))
    world = {variable.name for variable in bound.world.variables}
    assert world == {"goal_updated", "battery_low", "goal", "path"}  # GoalUpdated's, the property's, entries
    assert {update.name for update in bound.world.updates} == {"goal_changes", "battery_changes"}
