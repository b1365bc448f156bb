"""The robot services the seed skills talk to: base, arms, perception, speech.

As CARVE's skills talked to the navigation and grasping modules of the R1 robot, a
seed skill is glue code over these four services. They are deliberately small: every
call returns at once; anything that takes time is *started* by one call and *polled*
by another (``drive_to`` / ``reached``), so a skill answers every tick within it and a
simulator can run in lock-step with the tree. Implementations:
:class:`~carve.skills.seed.kinematic.KinematicRobot` (no physics, deterministic),
:class:`~carve.skills.seed.remote.RemoteRobot` (the same services over Thrift), and
:class:`~carve.sim.robot.MujocoRobot` (physics, ``carve run``'s default).

Units: positions in [m], angles in [rad] in the map frame (x forward from home, y to
the left, theta counter-clockwise from x). An arm is named by the resource the seed
contracts use for it: ``"right_arm"`` or ``"left_arm"``. Objects and places are named
as the blackboard's targets are ("bottle", "kitchen"). No method raises for a name it
does not know: an unknown object is never visible nor reachable, an unknown arm holds
nothing.
"""

from __future__ import annotations

from typing import NamedTuple, Protocol

#: The arms, by the resource names of the seed contracts.
ARMS = ("right_arm", "left_arm")


class Pose(NamedTuple):
    """A planar pose: position ``x_m``, ``y_m`` [m] and heading ``theta_rad`` [rad]."""

    x_m: float
    y_m: float
    theta_rad: float


class Base(Protocol):
    """The mobile base."""

    def drive_to(self, goal: Pose) -> None:
        """Start driving toward ``goal`` (replacing any earlier goal)."""

    def reached(self) -> bool:
        """The base is at its goal, within its tolerance, and has stopped there."""

    def stop(self) -> None:
        """Stop where it is and forget the goal."""

    def blocked(self) -> bool:
        """Something blocks the base's way: it cannot move now."""

    def pose(self) -> Pose:
        """Where the base is now."""


class Arms(Protocol):
    """The two arms and their grippers."""

    def grasp(self, arm: str, obj: str) -> None:
        """Start closing the gripper of ``arm`` around ``obj`` (it holds it at the end if in reach)."""

    def busy(self, arm: str) -> bool:
        """The gripper of ``arm`` is still moving (closing or opening)."""

    def holding(self, arm: str) -> str:
        """The object in the gripper of ``arm``; ``""`` when it holds nothing."""

    def open(self, arm: str) -> None:
        """Start opening the gripper of ``arm`` (what it holds is put down when it is open)."""


class Perception(Protocol):
    """The object detector on the head camera."""

    def look_for(self, obj: str) -> None:
        """Start a detection of ``obj`` in the head camera's images."""

    def searching(self) -> bool:
        """A detection is still running."""

    def visible(self, obj: str) -> bool:
        """The result of the last finished detection of ``obj``: it was in view (False before any)."""

    def stop(self) -> None:
        """Abandon a running detection (the last result stays)."""


class Speech(Protocol):
    """Text to speech, to talk to the people around."""

    def ask_for_help(self, text: str) -> None:
        """Start saying ``text``, a request for help."""

    def speaking(self) -> bool:
        """Something is still being said."""

    def help_asked(self) -> bool:
        """A request for help has been said to the end."""

    def stop(self) -> None:
        """Stop talking (a request cut short does not count as asked)."""


class RobotServices(Protocol):
    """A robot as the seed skills see it: its four services."""

    @property
    def base(self) -> Base: ...

    @property
    def arms(self) -> Arms: ...

    @property
    def perception(self) -> Perception: ...

    @property
    def speech(self) -> Speech: ...


class SimulatedRobot(RobotServices, Protocol):
    """A robot whose time a run drives: ``advance(dt_s)`` moves it on by ``dt_s`` [s]."""

    def advance(self, dt_s: float) -> None: ...
