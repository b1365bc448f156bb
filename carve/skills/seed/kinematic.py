"""A kinematic robot: the robot services without physics, deterministic, in lock-step.

Nothing moves between two calls of :meth:`KinematicRobot.advance`; a run calls it
once per tick with the period (``Executor.advance_world``), so the same commands give
the same states, bit for bit. Per ``advance(dt_s)``:

- the base moves straight toward its goal by at most ``max_speed_m_s * dt_s`` [m] and
  turns toward the goal's heading by at most ``max_turn_rad_s * dt_s`` [rad] (a
  holonomic base), unless it is blocked;
- a gripper that is closing or opening, a detection and a spoken request count down
  their duration (``grasp_s``, ``open_s``, ``detect_s``, ``speak_s`` [s]); what they
  do happens when it has run out: a closed gripper holds the object if it was within
  ``arm_reach_m`` [m] (horizontally) of that arm's shoulder and in no other gripper; a
  finished detection sees the object if it is within ``camera_range_m`` [m] and
  ``camera_fov_rad`` / 2 [rad] of the heading; a finished request counts as asked.

A held object moves with its shoulder. Thread-safe (a lock around every call), since
remote skills reach it from the robot service's threads.
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass

from carve.skills.seed.services import ARMS, Pose
from carve.skills.seed.timed import TimedPerception, TimedSpeech
from carve.skills.seed.world import SeedWorld

#: Durations are counted down; a remainder below this [s] is zero (sums of 0.1 are inexact).
_EPSILON_S = 1e-9


@dataclass
class _Countdown:
    what: str  # "close" / "open"
    left_s: float

    def run(self, dt_s: float) -> bool:
        """Count down; True when it has just run out."""
        self.left_s -= dt_s
        return self.left_s <= _EPSILON_S


def _angle(a_rad: float) -> float:
    """``a_rad`` in (-pi, pi]."""
    return math.atan2(math.sin(a_rad), math.cos(a_rad))


class KinematicRobot:
    """The seed's robot: ``base``, ``arms``, ``perception`` and ``speech`` over one state."""

    def __init__(self, world: SeedWorld) -> None:
        self.world = world
        self.parameters = world.robot
        self.lock = threading.RLock()
        self.time_s = 0.0
        self._pose = world.start_pose()
        self._goal: Pose | None = None
        self._blocked = False
        self.objects: dict[str, list[float]] = {name: list(xyz) for name, xyz in world.objects.items()}
        self._held: dict[str, str] = {}
        self._grippers: dict[str, _Countdown] = {}
        self._grasped_object: dict[str, str] = {}
        self.base = _Base(self)
        self.arms = _Arms(self)
        self.perception = TimedPerception(self.lock, self.parameters.detect_s, self._in_view)
        self.speech = TimedSpeech(self.lock, self.parameters.speak_s)

    # -- the world's side ---------------------------------------------------------------

    def set_blocked(self, blocked: bool) -> None:
        """People step into (True) or out of (False) the base's way."""
        with self.lock:
            self._blocked = blocked

    def advance(self, dt_s: float) -> None:
        """Move time on by ``dt_s`` [s]."""
        with self.lock:
            self.time_s += dt_s
            self._drive(dt_s)
            for arm in ARMS:
                countdown = self._grippers.get(arm)
                if countdown is not None and countdown.run(dt_s):
                    del self._grippers[arm]
                    self._finish_gripper(arm, countdown.what)
            self.perception.advance(dt_s)
            self.speech.advance(dt_s)
            for arm, obj in self._held.items():
                self.objects[obj][:2] = self.shoulder(arm)

    def _drive(self, dt_s: float) -> None:
        goal = self._goal
        if goal is None or self._blocked:
            return
        p = self.parameters
        x, y, theta = self._pose
        dx, dy = goal.x_m - x, goal.y_m - y
        distance = math.hypot(dx, dy)
        step = p.max_speed_m_s * dt_s
        if distance <= step:
            x, y = goal.x_m, goal.y_m
        else:
            x, y = x + dx / distance * step, y + dy / distance * step
        turn = _angle(goal.theta_rad - theta)
        max_turn = p.max_turn_rad_s * dt_s
        theta = goal.theta_rad if abs(turn) <= max_turn else _angle(theta + math.copysign(max_turn, turn))
        self._pose = Pose(x, y, theta)

    def _finish_gripper(self, arm: str, action: str) -> None:
        if action == "open":
            self._held.pop(arm, None)
            return
        obj = self._grasped_object.pop(arm, "")
        if arm in self._held or obj not in self.objects or obj in self._held.values():
            return
        sx, sy = self.shoulder(arm)
        ox, oy, _ = self.objects[obj]
        if math.hypot(ox - sx, oy - sy) <= self.parameters.arm_reach_m + _EPSILON_S:
            self._held[arm] = obj

    def _in_view(self, obj: str) -> bool:
        if obj not in self.objects:
            return False
        x, y, theta = self._pose
        ox, oy, _ = self.objects[obj]
        p = self.parameters
        bearing = _angle(math.atan2(oy - y, ox - x) - theta)
        return math.hypot(ox - x, oy - y) <= p.camera_range_m and abs(bearing) <= p.camera_fov_rad / 2

    def shoulder(self, arm: str) -> tuple[float, float]:
        """Where the shoulder of ``arm`` is, in [m] (right: to the right of the heading)."""
        x, y, theta = self._pose
        side = self.parameters.shoulder_offset_m * (1.0 if arm == "left_arm" else -1.0)
        return x - side * math.sin(theta), y + side * math.cos(theta)


class _Base:
    def __init__(self, robot: KinematicRobot) -> None:
        self._r = robot

    def drive_to(self, goal: Pose) -> None:
        with self._r.lock:
            self._r._goal = Pose(*goal)

    def reached(self) -> bool:
        r = self._r
        with r.lock:
            goal = r._goal
            if goal is None:
                return False
            x, y, theta = r._pose
            p = r.parameters
            return (math.hypot(goal.x_m - x, goal.y_m - y) <= p.goal_tolerance_m
                    and abs(_angle(goal.theta_rad - theta)) <= p.goal_tolerance_rad)

    def stop(self) -> None:
        with self._r.lock:
            self._r._goal = None

    def blocked(self) -> bool:
        with self._r.lock:
            return self._r._blocked

    def pose(self) -> Pose:
        with self._r.lock:
            return self._r._pose


class _Arms:
    def __init__(self, robot: KinematicRobot) -> None:
        self._r = robot

    def grasp(self, arm: str, obj: str) -> None:
        r = self._r
        with r.lock:
            if arm in ARMS:
                r._grippers[arm] = _Countdown("close", r.parameters.grasp_s)
                r._grasped_object[arm] = obj

    def busy(self, arm: str) -> bool:
        with self._r.lock:
            return arm in self._r._grippers

    def holding(self, arm: str) -> str:
        with self._r.lock:
            return self._r._held.get(arm, "")

    def open(self, arm: str) -> None:
        r = self._r
        with r.lock:
            if arm in ARMS:
                r._grippers[arm] = _Countdown("open", r.parameters.open_s)
                r._grasped_object.pop(arm, None)
