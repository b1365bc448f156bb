"""A misbehaving grasping skill for the MuJoCo robot's tests (importable by spawned server processes)."""

from __future__ import annotations

from carve.runtime.status import Status
from carve.sim.robot import MujocoRobot
from carve.skills.interface import Action
from carve.skills.seed.skills import GraspingModule
from carve.skills.tick_server import Params


class EarlyGrasping(GraspingModule):
    """Reports SUCCESS as soon as the gripper starts closing: before anything is lifted."""

    def on_tick(self, action: Action, params: Params) -> Status:
        status = super().on_tick(action, params)
        robot = self.robot
        if status is Status.RUNNING and isinstance(robot, MujocoRobot) and action.resources in robot.arm_controllers \
                and robot.arm_controllers[action.resources].phase == "close":
            with self._lock:
                self._running.discard(action)
            return Status.SUCCESS
        return status
