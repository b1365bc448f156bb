"""The seed skills: tick servers that are glue code over the robot services.

Every skill follows the same glue steps, as CARVE's did:

1. read the target's parameters (a tick's ``params`` are the blackboard properties of
   the leaf's target, e.g. ``x y theta`` of ``kitchen``, and the leaf's ports);
2. on the tick that starts the action, start the robot service and answer RUNNING
   (always: the seed contracts want at least ``min_ticks`` RUNNING answers, and
   nothing the robot does is instantaneous);
3. on every later tick, check whether the service is done: RUNNING until then, then
   SUCCESS or FAILURE;
4. on a halt, stop the service cleanly.

The skills are synchronous :class:`TickServer` s that poll: they never wait, so a tick
takes as long as a few robot-service calls and the run stays in lock-step. Skills:

- ``GoTo`` (target: a place): drive the base to the place's pose; FAILURE when the base
  is blocked; SUCCESS when it has reached it.
- ``FindObject`` (target: an object): one detection on the head camera; SUCCESS when it
  saw the object, else FAILURE.
- ``Grasp`` (target: an object, resources: ``right_arm`` | ``left_arm``): close that
  gripper on the object; SUCCESS when it holds it, else FAILURE.
- ``Release`` (resources: the arm): open its gripper; SUCCESS when it is open.
- ``AskForHelp`` (port ``text``, optional): say a request for help; SUCCESS when said.

A server may serve several skills (the tree's ``/grasping_module`` serves Grasp and
Release): each tick's ``_node_id`` parameter says which. Servers:
:class:`NavigationModule`, :class:`PerceptionModule`, :class:`GraspingModule`,
:class:`SpeechModule`, or :class:`SeedSkills` with a list of skills. Each takes the
robot: a :class:`~carve.skills.seed.services.RobotServices` object (in-process), or
the ``"host:port"`` of a robot service (:mod:`carve.skills.seed.remote`).
"""

from __future__ import annotations

import threading
from typing import Mapping, Sequence

from carve.runtime.status import Status
from carve.skills.interface import NODE_ID_PARAM, Action, SkillError
from carve.skills.seed.services import ARMS, Pose, RobotServices
from carve.skills.tick_server import Params, TickServer

DEFAULT_HELP_TEXT = "Could someone help me, please?"


class Glue:
    """One skill's glue steps; ``skill`` is its registration ID (``GoTo``)."""

    skill = ""

    def start(self, robot: RobotServices, action: Action, params: Params) -> None:
        raise NotImplementedError

    def poll(self, robot: RobotServices, action: Action, params: Params) -> Status:
        raise NotImplementedError

    def halt(self, robot: RobotServices, action: Action, params: Params) -> None:
        raise NotImplementedError


def _number(params: Params, key: str, what: str) -> float:
    text = params.get(key)
    if text is None:
        raise SkillError(f"{what} has no '{key}' on the blackboard")
    try:
        return float(text)
    except ValueError:
        raise SkillError(f"{what}: '{key}' is '{text}', not a number") from None


def _arm(action: Action, skill: str) -> str:
    if action.resources not in ARMS:
        raise SkillError(f"{skill} needs resources={' or '.join(ARMS)}, not '{action.resources}'")
    return action.resources


def _target(action: Action, skill: str) -> str:
    if not action.target:
        raise SkillError(f"{skill} needs a target")
    return action.target


class GoTo(Glue):
    skill = "GoTo"

    def start(self, robot: RobotServices, action: Action, params: Params) -> None:
        what = f"the place '{_target(action, self.skill)}'"
        robot.base.drive_to(Pose(*(_number(params, key, what) for key in ("x", "y", "theta"))))

    def poll(self, robot: RobotServices, action: Action, params: Params) -> Status:
        if robot.base.blocked():
            robot.base.stop()
            return Status.FAILURE
        if robot.base.reached():
            robot.base.stop()
            return Status.SUCCESS
        return Status.RUNNING

    def halt(self, robot: RobotServices, action: Action, params: Params) -> None:
        robot.base.stop()


class FindObject(Glue):
    skill = "FindObject"

    def start(self, robot: RobotServices, action: Action, params: Params) -> None:
        robot.perception.look_for(_target(action, self.skill))

    def poll(self, robot: RobotServices, action: Action, params: Params) -> Status:
        if robot.perception.searching():
            return Status.RUNNING
        return Status.SUCCESS if robot.perception.visible(action.target) else Status.FAILURE

    def halt(self, robot: RobotServices, action: Action, params: Params) -> None:
        robot.perception.stop()


class Grasp(Glue):
    skill = "Grasp"

    def start(self, robot: RobotServices, action: Action, params: Params) -> None:
        robot.arms.grasp(_arm(action, self.skill), _target(action, self.skill))

    def poll(self, robot: RobotServices, action: Action, params: Params) -> Status:
        arm = action.resources
        if robot.arms.busy(arm):
            return Status.RUNNING
        return Status.SUCCESS if robot.arms.holding(arm) == action.target else Status.FAILURE

    def halt(self, robot: RobotServices, action: Action, params: Params) -> None:
        robot.arms.open(action.resources)


class Release(Glue):
    skill = "Release"

    def start(self, robot: RobotServices, action: Action, params: Params) -> None:
        robot.arms.open(_arm(action, self.skill))

    def poll(self, robot: RobotServices, action: Action, params: Params) -> Status:
        return Status.RUNNING if robot.arms.busy(action.resources) else Status.SUCCESS

    def halt(self, robot: RobotServices, action: Action, params: Params) -> None:
        pass  # the gripper goes on opening: stopping half-open helps nobody


class AskForHelp(Glue):
    skill = "AskForHelp"

    def start(self, robot: RobotServices, action: Action, params: Params) -> None:
        robot.speech.ask_for_help(params.get("text") or DEFAULT_HELP_TEXT)

    def poll(self, robot: RobotServices, action: Action, params: Params) -> Status:
        if robot.speech.speaking():
            return Status.RUNNING
        return Status.SUCCESS if robot.speech.help_asked() else Status.FAILURE

    def halt(self, robot: RobotServices, action: Action, params: Params) -> None:
        robot.speech.stop()


SKILLS: Mapping[str, type[Glue]] = {glue.skill: glue for glue in (GoTo, FindObject, Grasp, Release, AskForHelp)}


def connect(robot: RobotServices | str) -> RobotServices:
    """The robot itself, or a :class:`RemoteRobot` for a robot service's ``"host:port"``."""
    if not isinstance(robot, str):
        return robot
    from carve.skills.seed.remote import RemoteRobot

    try:
        return RemoteRobot(robot)
    except ValueError as exc:
        raise ValueError(f"{exc} (carve run fills in \"${{robot}}\" with its robot service)") from None


class SeedSkills(TickServer):
    """A tick server for the seed skills named in ``skills`` (default: all of them)."""

    default_skills: tuple[str, ...] = tuple(SKILLS)

    def __init__(self, robot: RobotServices | str, skills: Sequence[str] | None = None,
                 name: str | None = None) -> None:
        super().__init__(name)
        chosen = tuple(skills) if skills is not None else self.default_skills
        unknown = [skill for skill in chosen if skill not in SKILLS]
        if unknown:
            raise ValueError(f"no seed skill '{unknown[0]}' (there are {', '.join(SKILLS)})")
        self.robot = connect(robot)
        self.glue = {skill: SKILLS[skill]() for skill in chosen}
        self._running: set[Action] = set()
        self._lock = threading.Lock()

    def _glue(self, params: Params) -> Glue:
        skill = params.get(NODE_ID_PARAM, "")
        glue = self.glue.get(skill)
        if glue is None and not skill and len(self.glue) == 1:
            glue = next(iter(self.glue.values()))
        if glue is None:
            raise SkillError(f"{self.name} serves {', '.join(self.glue)}, not '{skill}'")
        return glue

    def on_tick(self, action: Action, params: Params) -> Status:
        glue = self._glue(params)
        with self._lock:
            started = action in self._running
        try:
            if not started:
                glue.start(self.robot, action, params)
                status = Status.RUNNING
            else:
                status = glue.poll(self.robot, action, params)
        except Exception:
            with self._lock:  # a failed tick ends the action's run: the next tick starts it again
                self._running.discard(action)
            raise
        with self._lock:
            if status is Status.RUNNING:
                self._running.add(action)
            else:
                self._running.discard(action)
        return status

    def on_halt(self, action: Action, params: Params) -> None:
        with self._lock:
            self._running.discard(action)
        self._glue(params).halt(self.robot, action, params)


class NavigationModule(SeedSkills):
    default_skills = ("GoTo",)


class PerceptionModule(SeedSkills):
    default_skills = ("FindObject",)


class GraspingModule(SeedSkills):
    default_skills = ("Grasp", "Release")


class SpeechModule(SeedSkills):
    default_skills = ("AskForHelp",)
