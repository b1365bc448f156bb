"""The MuJoCo robot's services, one at a time: base, arms (IK, gripper, held), perception, the scene."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from carve.errors import CarveError
from carve.sim.robot import MujocoRobot
from carve.sim.scene import DEFAULT_SCENE
from carve.skills.blackboard import load_ini
from carve.skills.seed.services import Pose
from carve.skills.seed.world import SeedWorld, seed_world

pytestmark = pytest.mark.mujoco

INI = Path(__file__).resolve().parents[2] / "trees" / "fetch_bottle.ini"


def world() -> SeedWorld:
    return seed_world(load_ini(INI), str(INI))


def until(robot: MujocoRobot, done: object, limit_s: float = 3.0) -> float:
    """Advance in 0.1 s periods until ``done()``; the simulated time it took [s]."""
    start = robot.time_s
    while not done() and robot.time_s - start < limit_s:  # type: ignore[operator]
        robot.advance(0.1)
    assert done(), f"not done within {limit_s} s"  # type: ignore[operator]
    return robot.time_s - start


def at_kitchen(fault: str | None = None) -> MujocoRobot:
    robot = MujocoRobot(world(), fault=fault)
    robot.base.drive_to(Pose(0.3, 0.0, 0.0))
    until(robot, robot.base.reached)
    return robot


def test_the_base_drives_to_the_goal_within_its_tolerance_and_holds_it_there() -> None:
    robot = MujocoRobot(world())
    robot.base.drive_to(Pose(0.3, 0.0, 0.0))
    took_s = until(robot, robot.base.reached)
    assert 0.5 <= took_s <= 1.2  # 0.3 m at 1 m/s with 2 m/s^2, then stopped
    robot.base.stop()
    for _ in range(10):
        robot.advance(0.1)
    x, y, theta = robot.base.pose()
    assert math.hypot(x - 0.3, y) < 0.005 and abs(theta) < 0.01


def test_the_base_turns_to_the_goals_heading() -> None:
    robot = MujocoRobot(world())
    robot.base.drive_to(Pose(-0.3, 0.4, 1.5708))
    until(robot, robot.base.reached)
    assert abs(robot.base.pose().theta_rad - 1.5708) <= robot.parameters.goal_tolerance_rad


def test_an_obstacle_blocks_the_base_which_then_stops_pushing() -> None:
    robot = MujocoRobot(world(), fault="base_blocked")
    robot.base.drive_to(Pose(0.3, 0.0, 0.0))
    until(robot, robot.base.blocked, 1.0)
    x = robot.base.pose().x_m
    assert not robot.base.reached() and x < 0.1
    for _ in range(5):
        robot.advance(0.1)
    assert abs(robot.base.pose().x_m - x) < 0.01  # holds where it stopped, no goal any more


def test_the_detector_sees_the_bottle_in_view_and_not_when_facing_away_or_occluded() -> None:
    robot = MujocoRobot(world())

    def detect() -> bool:
        robot.perception.look_for("bottle")
        until(robot, lambda: not robot.perception.searching())
        return robot.perception.visible("bottle")

    assert detect()
    scene = robot.scene
    scene.data.mocap_pos[scene.obstacle_mocap] = (0.35, 0.15, 1.0)  # between the camera and the bottle
    assert not detect()
    scene.data.mocap_pos[scene.obstacle_mocap] = (0.0, 0.0, -2.0)
    robot.base.drive_to(Pose(0.0, 0.0, math.pi))
    until(robot, robot.base.reached)
    assert not detect()
    assert not robot.perception.visible("teapot")


def test_a_grasp_moves_only_the_chosen_arm_and_holds_the_bottle_lifted() -> None:
    robot = at_kitchen()
    right = robot.scene.arms["right_arm"].qpos
    before = np.array([robot.scene.data.qpos[a] for a in right])
    base = robot.base.pose()
    robot.arms.grasp("left_arm", "bottle")
    until(robot, lambda: not robot.arms.busy("left_arm"), 1.5)
    assert robot.arms.holding("left_arm") == "bottle" and robot.arms.holding("right_arm") == ""
    after = np.array([robot.scene.data.qpos[a] for a in right])
    assert np.max(np.abs(after - before)) < 0.01
    assert math.hypot(robot.base.pose().x_m - base.x_m, robot.base.pose().y_m - base.y_m) < 0.002
    for _ in range(10):  # it stays held
        robot.advance(0.1)
    assert robot.arms.holding("left_arm") == "bottle"


def test_a_closed_gripper_that_has_not_lifted_does_not_hold() -> None:
    robot = at_kitchen()
    robot.arms.grasp("left_arm", "bottle")
    controller = robot.arm_controllers["left_arm"]
    until(robot, lambda: controller.phase == "close", 1.5)
    while controller.touch_s == 0.0:  # both pads on the bottle, still standing on the counter
        robot.advance(0.01)
    assert controller.phase == "close" and robot.arms.busy("left_arm")
    assert robot.arms.holding("left_arm") == ""


def test_a_grasp_out_of_reach_fails_at_once_and_an_open_gripper_drops_the_bottle() -> None:
    robot = at_kitchen()
    robot.arms.grasp("right_arm", "bottle")
    robot.advance(0.1)
    assert not robot.arms.busy("right_arm") and robot.arms.holding("right_arm") == ""
    assert "beyond reach" in robot.arm_controllers["right_arm"].failed
    robot.arms.grasp("left_arm", "bottle")
    until(robot, lambda: not robot.arms.busy("left_arm"), 1.5)
    robot.arms.open("left_arm")
    until(robot, lambda: not robot.arms.busy("left_arm"), 1.0)
    for _ in range(5):
        robot.advance(0.1)
    assert robot.arms.holding("left_arm") == ""


def test_the_same_commands_give_the_same_states_bit_for_bit() -> None:
    states = []
    for _ in range(2):
        robot = at_kitchen()
        robot.arms.grasp("left_arm", "bottle")
        for _ in range(12):
            robot.advance(0.1)
        states.append(robot.scene.data.qpos.tobytes())
    assert states[0] == states[1]


def test_the_model_names_what_the_robot_needs_or_the_error_says_what_is_missing(tmp_path: Path) -> None:
    model = tmp_path / "kitchen.xml"
    model.write_text(DEFAULT_SCENE.read_text().replace('name="left_grasp"', 'name="left_hand_site"'))
    with pytest.raises(CarveError) as error:
        MujocoRobot(world(), model)
    assert "has no site 'left_grasp'" in error.value.message
    model.write_text("<mujoco><worldbody>")
    with pytest.raises(CarveError) as error:
        MujocoRobot(world(), model)
    assert "does not load" in error.value.message


@pytest.mark.parametrize("start", ["home", "table"])
@pytest.mark.parametrize(("y_m", "arm"), [(0.25, "left_arm"), (-0.25, "right_arm")])
@pytest.mark.parametrize(("dx_m", "dy_m"), [(-0.02, 0.02), (0.0, 0.0), (0.02, -0.02)])
def test_the_arm_on_the_bottles_side_grasps_it_from_either_start_within_its_time_bound(
        start: str, y_m: float, arm: str, dx_m: float, dy_m: float) -> None:
    contents = {target: dict(fields) for target, fields in load_ini(INI).items()}
    contents["robot"]["start"] = start
    contents["bottle"]["x"] = str(float(contents["bottle"]["x"]) + dx_m)
    contents["bottle"]["y"] = str(y_m + dy_m)
    robot = MujocoRobot(seed_world(contents, str(INI)))
    robot.base.drive_to(Pose(0.3, 0.0, 0.0))
    assert until(robot, robot.base.reached, 1.2) <= 1.2  # GoTo's contract: 12 ticks
    robot.arms.grasp(arm, "bottle")
    assert until(robot, lambda: not robot.arms.busy(arm), 1.3) <= 1.2  # Grasp's: 14 ticks
    assert robot.arms.holding(arm) == "bottle"
    for _ in range(5):
        robot.advance(0.1)
    assert robot.arms.holding(arm) == "bottle"


def test_uneven_advances_keep_the_controllers_clocks_with_the_physics() -> None:
    """A robot stepped on the wall clock gets what time passed (13 ms, 7 ms...), not whole periods."""
    robot = at_kitchen()
    robot.arms.grasp("left_arm", "bottle")
    controller, start_s = robot.arm_controllers["left_arm"], robot.time_s
    for dt_s in (0.013, 0.007, 0.0105, 0.0195) * 10:
        robot.advance(dt_s)
    assert robot.time_s - start_s == pytest.approx(0.5, abs=1e-9)  # 50 control periods, nothing carried
    assert controller.grasp_s == pytest.approx(robot.time_s - start_s, abs=1e-9)
