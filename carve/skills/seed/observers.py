"""Observers: the robot's state (and the blackboard's flags) as the world variables of the contracts.

The seed contracts speak of a world of named places and facts; the robot has poses in
[m] and grippers. :class:`SeedObserver` turns one into the other after every tick:

- ``robot_at``: the place (a blackboard section with ``x y theta``) whose position is
  within ``goal_tolerance_m`` [m] of the base's, the nearest if several; while the base
  is at none, the place it was last at ("or last left, while it drives");
- ``path_blocked``: the base is blocked;
- ``holding``: ``right_arm`` if its gripper holds something, else ``left_arm`` if that
  one does, else ``nothing``;
- ``<object>_held`` (``bottle_held``): some gripper holds the object;
- ``<object>_visible`` (``bottle_visible``): the last detection of the object saw it;
- ``help_asked``: a request for help has been said;
- ``<target>_<flag>`` (``bottle_found``): the blackboard service's flag, for every
  property of the initial blackboard whose value is ``true`` or ``false``.

A flag that cannot be read raises :class:`ObservationError` with the robot's variables.
:class:`FlagObserver` observes the flags alone, for skills whose robot runs elsewhere.
"""

from __future__ import annotations

import math
from typing import Any, Mapping, Protocol

from carve.runtime.monitoring.world import ObservationError
from carve.runtime.state import Value
from carve.skills.seed.services import ARMS, RobotServices
from carve.skills.seed.world import SeedWorld
from carve.skills.transport import Address, Connection


class BlackboardReader(Protocol):
    """What an observer reads of the blackboard service (a BlackboardServer has it)."""

    def getData(self, target: str) -> Mapping[str, str]: ...

    def listTarget(self) -> list[str]: ...


def boolean_flags(contents: Mapping[str, Mapping[str, str]]) -> tuple[tuple[str, str], ...]:
    """The (target, flag) pairs whose value is ``true`` or ``false``."""
    return tuple((target, key) for target, fields in sorted(contents.items()) for key, value in sorted(fields.items())
                 if value.strip().lower() in ("true", "false"))


class SeedObserver:
    """Observes ``robot`` and the ``flags`` of ``blackboard`` (see the module's docstring)."""

    def __init__(self, robot: RobotServices, world: SeedWorld, blackboard: BlackboardReader | None,
                 flags: tuple[tuple[str, str], ...] = ()) -> None:
        self.robot = robot
        self.world = world
        self.blackboard = blackboard
        self.flags = flags
        self._last_place = self._place() or world.robot.start

    def _place(self) -> str | None:
        x, y, _ = self.robot.base.pose()
        tolerance = self.world.robot.goal_tolerance_m
        best: tuple[float, str] | None = None
        for name, pose in sorted(self.world.places.items()):
            distance = math.hypot(pose.x_m - x, pose.y_m - y)
            if distance <= tolerance and (best is None or distance < best[0]):
                best = (distance, name)
        return best[1] if best is not None else None

    def observe(self) -> dict[str, Value]:
        robot = self.robot
        place = self._place()
        if place is not None:
            self._last_place = place
        held = {arm: robot.arms.holding(arm) for arm in ARMS}
        world: dict[str, Value] = {
            "robot_at": self._last_place,
            "path_blocked": robot.base.blocked(),
            "holding": next((arm for arm in ARMS if held[arm]), "nothing"),
            "help_asked": robot.speech.help_asked(),
        }
        for obj in sorted(self.world.objects):
            world[f"{obj}_held"] = obj in held.values()
            world[f"{obj}_visible"] = robot.perception.visible(obj)
        if self.blackboard is not None:
            world.update(read_flags(self.blackboard, self.flags, world))
        return world


def read_flags(blackboard: BlackboardReader, flags: tuple[tuple[str, str], ...],
               observed: Mapping[str, Value] | None = None) -> dict[str, Value]:
    """``<target>_<flag>`` of each of ``flags``: whether the blackboard has it ``true``.

    Raises :class:`ObservationError` (with ``observed``, what was read before) when the
    blackboard does not answer."""
    read: dict[str, Mapping[str, str]] = {}
    world: dict[str, Value] = {}
    for target, flag in flags:
        if target not in read:
            try:
                read[target] = blackboard.getData(target)
            except Exception as exc:
                raise ObservationError(f"cannot read the flags of '{target}' from the blackboard: {exc}",
                                       {**(observed or {}), **world}) from None
        world[f"{target}_{flag}"] = read[target].get(flag, "").strip().lower() == "true"
    return world


class FlagObserver:
    """Observes the ``flags`` of ``blackboard`` alone: the world of skills that run
    elsewhere, with a robot this process cannot reach."""

    def __init__(self, blackboard: BlackboardReader, flags: tuple[tuple[str, str], ...]) -> None:
        self.blackboard = blackboard
        self.flags = flags

    def observe(self) -> dict[str, Value]:
        return read_flags(self.blackboard, self.flags)


class BlackboardClient:
    """``getData`` of a blackboard service over Thrift; every call bounded by ``timeout_s`` [s]."""

    def __init__(self, address: Address, timeout_s: float = 0.5) -> None:
        from carve.skills.interface import thrift

        self.address = address
        self.timeout_s = timeout_s
        self._service: Any = thrift.BlackBoardWrapper
        self._connection: Connection | None = None

    def getData(self, target: str) -> Mapping[str, str]:
        return dict(self._call("getData", target) or {})

    def listTarget(self) -> list[str]:
        return list(self._call("listTarget") or [])

    def _call(self, method: str, *args: Any) -> Any:
        try:
            if self._connection is None:
                self._connection = Connection(self._service, self.address, self.timeout_s)
            return getattr(self._connection.client, method)(*args)
        except Exception as exc:
            self.close()
            raise ObservationError(f"the blackboard service at {self.address} did not answer: "
                                   f"{exc.strerror if isinstance(exc, OSError) and exc.strerror else exc}") from None

    def close(self) -> None:
        if self._connection is not None:
            self._connection.close()
            self._connection = None
