"""The seed world as the blackboard ``.ini`` describes it: places, objects, robot parameters.

As in CARVE, what the skills know about targets lives in the blackboard file, and the
same file sets up the simulated world::

    [kitchen]            a place: a section with x, y [m] and theta [rad]
    x 0.3
    y 0.0
    theta 0.0

    [bottle]             an object: a section with x, y, z [m] (other keys are flags)
    found false
    x 0.6
    y 0.25
    z 0.8

    [robot]              the robot's parameters, all optional (defaults below)
    start home           the place it starts at
    max_speed_m_s 1.0    ...

A section with ``x``, ``y`` and ``theta`` is a place, one with ``x``, ``y`` and ``z``
an object; ``[robot]`` is neither.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Mapping

from carve.errors import CarveError, SourceLocation
from carve.skills.seed.services import Pose

ROBOT_SECTION = "robot"


@dataclass(frozen=True)
class RobotParameters:
    """The robot's limits and timings (units in the names): the kinematic robot uses them all, the
    MuJoCo robot (carve.sim.robot) all but shoulder_offset_m, grasp_s and open_s (its model and arm controller
    say those)."""

    start: str = "home"  # the place it starts at
    max_speed_m_s: float = 1.0  # base speed limit
    max_turn_rad_s: float = 3.0  # base turn-rate limit
    goal_tolerance_m: float = 0.02  # at a goal / at a place within this distance
    goal_tolerance_rad: float = 0.05  # and this heading error (at a goal)
    detect_s: float = 0.2  # how long one detection takes
    camera_fov_rad: float = 1.2  # the head camera's horizontal field of view
    camera_range_m: float = 3.0  # objects farther away are not detected
    grasp_s: float = 0.2  # closing a gripper
    open_s: float = 0.1  # opening a gripper
    arm_reach_m: float = 0.45  # horizontal distance from a shoulder to an object it can grasp
    shoulder_offset_m: float = 0.2  # the shoulders are this far left/right of the base's centre
    speak_s: float = 0.1  # saying a request for help


@dataclass(frozen=True)
class SeedWorld:
    places: dict[str, Pose] = field(default_factory=dict)
    objects: dict[str, tuple[float, float, float]] = field(default_factory=dict)  # name -> x, y, z [m]
    robot: RobotParameters = RobotParameters()

    def start_pose(self) -> Pose:
        return self.places.get(self.robot.start, Pose(0.0, 0.0, 0.0))


def seed_world(contents: Mapping[str, Mapping[str, str]], source: str = "<blackboard>") -> SeedWorld:
    """The world of a blackboard file's contents (see :func:`carve.skills.blackboard.load_ini`)."""
    where = SourceLocation(source)
    places: dict[str, Pose] = {}
    objects: dict[str, tuple[float, float, float]] = {}
    for target, fields in contents.items():
        if target == ROBOT_SECTION:
            continue
        if {"x", "y", "theta"} <= fields.keys():
            places[target] = Pose(*(_number(fields, target, key, where) for key in ("x", "y", "theta")))
        elif {"x", "y", "z"} <= fields.keys():
            x, y, z = (_number(fields, target, key, where) for key in ("x", "y", "z"))
            objects[target] = (x, y, z)
    robot = RobotParameters()
    given = dict(contents.get(ROBOT_SECTION, {}))
    known = {f.name: f for f in dataclasses.fields(RobotParameters)}
    values: dict[str, object] = {}
    for key, text in given.items():
        if key not in known:
            raise CarveError(f"[{ROBOT_SECTION}] has no parameter '{key}'", where, found=key, choices=known)
        values[key] = text.strip() if key == "start" else _number(given, ROBOT_SECTION, key, where)
    robot = dataclasses.replace(robot, **values)  # type: ignore[arg-type]
    if robot.start not in places:
        raise CarveError(f"the robot starts at '{robot.start}', which is not a place (a section with x, y, theta)",
                         where, found=robot.start, choices=places or None)
    for name in ("max_speed_m_s", "max_turn_rad_s", "detect_s", "grasp_s", "open_s", "speak_s"):
        if not getattr(robot, name) > 0:
            raise CarveError(f"[{ROBOT_SECTION}] {name} must be positive", where, found=str(getattr(robot, name)))
    return SeedWorld(places, objects, robot)


def _number(fields: Mapping[str, str], target: str, key: str, where: SourceLocation) -> float:
    text = fields[key]
    try:
        value = float(text)
    except ValueError:
        raise CarveError(f"[{target}] {key} is not a number", where, found=text) from None
    if not math.isfinite(value):
        raise CarveError(f"[{target}] {key} is not a finite number", where, found=text)
    return value
