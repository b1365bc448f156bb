"""Misbehaving seed skills for the tests of carve run (importable by spawned server processes)."""

from __future__ import annotations

import time

from carve.runtime.status import Status
from carve.skills.interface import Action
from carve.skills.seed.skills import GraspingModule, NavigationModule, SeedSkills
from carve.skills.tick_server import Params


class LiarGrasping(GraspingModule):
    """Reports SUCCESS once the gripper has closed, holding the bottle or not."""

    def on_tick(self, action: Action, params: Params) -> Status:
        status = super().on_tick(action, params)
        return Status.SUCCESS if status is Status.FAILURE else status


class ExplodingNavigation(NavigationModule):
    """Raises on the tick after it started driving."""

    def on_tick(self, action: Action, params: Params) -> Status:
        if action in self._running:
            raise RuntimeError("motor driver on fire")
        return super().on_tick(action, params)


class Silent(SeedSkills):
    """Serves ``skills`` but never answers a tick (sleeps far longer than any client waits)."""

    def __init__(self, robot: object, skills: list[str], sleep_s: float = 3.0) -> None:
        super().__init__(robot, skills)  # type: ignore[arg-type]
        self.sleep_s = sleep_s

    def on_tick(self, action: Action, params: Params) -> Status:
        time.sleep(self.sleep_s)
        return Status.SUCCESS
