"""The MuJoCo robot's physics as the contracts' world variables.

:class:`PhysicsObserver` is the seed observer (:class:`~carve.skills.seed.observers.SeedObserver`:
``robot_at``, ``path_blocked``, ``holding``, ``<object>_held``, ``<object>_visible``,
``help_asked``, the blackboard's flags) with one change for a base that has mass: the
robot is *at* a place when its base is within ``goal_tolerance_m`` [m] of the place's
position, within ``goal_tolerance_rad`` [rad] of its heading, and has stopped
(slower than ``STILL_M_S`` / ``STILL_RAD_S``), the same test as a reached goal; a
base passing through a place on its way is not at it. ``holding`` and
``<object>_held`` come from contacts and height (:func:`carve.sim.predicates.holds`),
``<object>_visible`` from the head camera (:func:`carve.sim.predicates.in_view`).
"""

from __future__ import annotations

import math

from carve.sim.base import STILL_M_S, STILL_RAD_S, angle
from carve.sim.robot import MujocoRobot
from carve.skills.seed.observers import BlackboardReader, SeedObserver


class PhysicsObserver(SeedObserver):
    def __init__(self, robot: MujocoRobot, blackboard: BlackboardReader | None,
                 flags: tuple[tuple[str, str], ...] = ()) -> None:
        self.mujoco_robot = robot
        super().__init__(robot, robot.world, blackboard, flags)

    def _place(self) -> str | None:
        base = self.mujoco_robot.base_controller
        with self.mujoco_robot.lock:
            x, y, theta = base.measured()
            vx, vy, w = base.velocity()
        if math.hypot(vx, vy) > STILL_M_S or abs(w) > STILL_RAD_S:
            return None
        p = self.world.robot
        best: tuple[float, str] | None = None
        for name, pose in sorted(self.world.places.items()):
            distance = math.hypot(pose.x_m - x, pose.y_m - y)
            if (distance <= p.goal_tolerance_m and abs(angle(pose.theta_rad - theta)) <= p.goal_tolerance_rad
                    and (best is None or distance < best[0])):
                best = (distance, name)
        return best[1] if best is not None else None
