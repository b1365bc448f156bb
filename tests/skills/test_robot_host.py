"""A hosted robot moves on the wall clock, whether a tree ticks or not."""

from __future__ import annotations

import time
from pathlib import Path

import pytest

from carve.errors import CarveError
from carve.skills.seed.kinematic import KinematicRobot
from carve.skills.seed.remote import RemoteRobot
from carve.skills.seed.robot_host import RobotHost, make_robot
from carve.skills.seed.services import Pose

ROOT = Path(__file__).resolve().parents[2]


def test_a_hosted_robot_advances_by_the_wall_time_that_passed_and_answers_its_services_meanwhile() -> None:
    robot = make_robot("kinematic", ROOT / "trees" / "fetch_bottle.ini")
    assert isinstance(robot, KinematicRobot)
    begin = time.monotonic()
    host = RobotHost(robot, step_s=0.01)
    try:
        remote = RemoteRobot(host.address)
        start = remote.base.pose()
        remote.base.drive_to(Pose(start.x_m + 5.0, start.y_m, start.theta_rad))
        time.sleep(0.3)
        elapsed_s = time.monotonic() - begin
        moved_m = remote.base.pose().x_m - start.x_m
        remote.close()
    finally:
        host.close()
    assert 0.25 <= robot.time_s <= elapsed_s  # its clock kept up with the wall's, with no tick
    assert moved_m > 0.0


def test_an_unknown_robot_lists_the_ones_there_are() -> None:
    with pytest.raises(CarveError) as error:
        make_robot("hexapod", ROOT / "trees" / "fetch_bottle.ini")
    assert "unknown robot 'hexapod'" in str(error.value) and "kinematic, mujoco" in str(error.value)
