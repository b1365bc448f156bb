"""The base controller: drive to a planar pose along a limited path, then hold it.

The base's three joints (x, y [m], yaw [rad], in the map frame) are stiff position
servos. :meth:`BaseController.step` moves their setpoint toward the goal, the position
along a straight line and the heading each under a speed limit (``max_speed_m_s``,
``max_turn_rad_s``) and an acceleration limit (``ACCEL_M_S2``, ``ANGULAR_ACCEL_RAD_S2``),
with velocity feed-forward so that the servo does not lag; at the goal the setpoint
stays: the base holds its pose against the arms' reactions. When the base falls behind
its setpoint by more than ``STALL_M`` [m] (something is in the way, and the force
limit of the servos is reached), the base is *blocked*: the setpoint is moved back to
where the base is and the goal dropped, so it does not push on.
"""

from __future__ import annotations

import math

import numpy as np

from carve.sim.scene import Scene
from carve.skills.seed.services import Pose

ACCEL_M_S2 = 2.0
ANGULAR_ACCEL_RAD_S2 = 6.0
STALL_M = 0.06  # behind the setpoint by this much: blocked
STILL_M_S = 0.03  # slower than this: stopped
STILL_RAD_S = 0.1


def angle(a_rad: float) -> float:
    """``a_rad`` in (-pi, pi]."""
    return math.atan2(math.sin(a_rad), math.cos(a_rad))


class BaseController:
    def __init__(self, scene: Scene, max_speed_m_s: float, max_turn_rad_s: float, tolerance_m: float,
                 tolerance_rad: float) -> None:
        self.scene = scene
        self.max_speed_m_s = max_speed_m_s
        self.max_turn_rad_s = max_turn_rad_s
        self.tolerance_m = tolerance_m
        self.tolerance_rad = tolerance_rad
        self.goal: Pose | None = None
        self.blocked = False
        self.setpoint = np.array(self.measured(), dtype=float)
        self.speed_m_s = 0.0
        self.turn_rad_s = 0.0
        model = scene.model
        # position servos: force = kp (ctrl - q) - kv qdot; ctrl = q_ref + kv / kp * v_ref cancels the lag
        self._feedforward_s = np.array([-float(model.actuator_biasprm[a][2]) / float(model.actuator_gainprm[a][0])
                                        for a in scene.base_actuators])

    def measured(self) -> Pose:
        q = self.scene.data.qpos
        x, y, yaw = (float(q[a]) for a in self.scene.base_qpos)
        return Pose(x, y, angle(yaw))

    def velocity(self) -> tuple[float, float, float]:
        v = self.scene.data.qvel
        vx, vy, w = (float(v[a]) for a in self.scene.base_dofs)
        return vx, vy, w

    def drive_to(self, goal: Pose) -> None:
        self.goal = Pose(*goal)
        self.blocked = False

    def stop(self) -> None:
        """Hold where the base is now."""
        self.goal = None
        self._hold_here()

    def _hold_here(self) -> None:
        x, y, yaw = self.measured()
        self.setpoint[:] = (x, y, float(self.scene.data.qpos[self.scene.base_qpos[2]]))
        self.speed_m_s = self.turn_rad_s = 0.0
        self._command(0.0, 0.0, 0.0)

    def reached(self) -> bool:
        goal = self.goal
        if goal is None:
            return False
        x, y, yaw = self.measured()
        vx, vy, w = self.velocity()
        return (math.hypot(goal.x_m - x, goal.y_m - y) <= self.tolerance_m
                and abs(angle(goal.theta_rad - yaw)) <= self.tolerance_rad
                and math.hypot(vx, vy) <= STILL_M_S and abs(w) <= STILL_RAD_S)

    def step(self, dt_s: float) -> None:
        """One control step of ``dt_s`` [s] (before the physics steps of the period)."""
        goal = self.goal
        if goal is None:
            self._command(0.0, 0.0, 0.0)
            return
        sx, sy, syaw = (float(v) for v in self.setpoint)
        dx, dy = goal.x_m - sx, goal.y_m - sy
        distance = math.hypot(dx, dy)
        self.speed_m_s = _profile(distance, self.speed_m_s, self.max_speed_m_s, ACCEL_M_S2, dt_s)
        move = min(distance, self.speed_m_s * dt_s)
        vx = vy = 0.0
        if distance > 1e-12:
            sx, sy = sx + dx / distance * move, sy + dy / distance * move
            vx, vy = dx / distance * self.speed_m_s, dy / distance * self.speed_m_s
        turn = angle(goal.theta_rad - syaw)
        self.turn_rad_s = _profile(abs(turn), self.turn_rad_s, self.max_turn_rad_s, ANGULAR_ACCEL_RAD_S2, dt_s)
        rotate = math.copysign(min(abs(turn), self.turn_rad_s * dt_s), turn)
        syaw += rotate
        w = math.copysign(self.turn_rad_s, turn) if abs(turn) > 1e-12 else 0.0
        self.setpoint[:] = (sx, sy, syaw)
        x, y, _ = self.measured()
        if math.hypot(sx - x, sy - y) > STALL_M:
            self.blocked = True
            self.goal = None
            self._hold_here()
            return
        self._command(vx, vy, w)

    def _command(self, vx: float, vy: float, w: float) -> None:
        ctrl = self.scene.data.ctrl
        for i, (act, v) in enumerate(zip(self.scene.base_actuators, (vx, vy, w))):
            ctrl[act] = self.setpoint[i] + self._feedforward_s[i] * v


def _profile(remaining: float, speed: float, max_speed: float, accel: float, dt_s: float) -> float:
    """The next speed: up by ``accel * dt_s`` to ``max_speed``, down to stop at ``remaining``."""
    braking = math.sqrt(2.0 * accel * max(remaining, 0.0))
    return max(0.0, min(max_speed, speed + accel * dt_s, braking))
