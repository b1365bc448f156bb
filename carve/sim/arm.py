"""The arm controller: a grasp as a few Cartesian moves of the gripper, by mink's differential IK.

A grasp of an object with one arm (:meth:`ArmController.start_grasp`) is planned as:

1. *reach check*: the object must be within ``reach_m`` [m] (horizontally) of the
   shoulder and held by no gripper; else the grasp fails after ``PLAN_S`` [s] (a
   planner's answer takes time);
2. *raise*: the grasp site up to the object's height, ``RAISE_M`` [m] ahead of the
   shoulder on the horizontal line from the shoulder to the object (up in front of the
   robot first: a gripper swung forward from the hanging arm would hit the counter's
   front), the gripper level (its x axis along that line, z up), open;
   *pregrasp*: on to ``PREGRASP_M`` [m] before the object on that line;
3. *approach*: to the object's centre;
4. *close* the gripper until both pads touch the object and ``SQUEEZE_S`` [s] more, at
   most ``CLOSE_S`` [s];
5. *lift* by ``LIFT_M`` [m], then wait ``SETTLE_S`` [s] (a slipping object falls out).

Each move sends the target of a mink ``FrameTask`` on the grasp site along a straight
line at a speed limit (in the base's frame: a held object goes with the base when it
drives), its orientation turning from the start's to the goal's on the
way (interpolated on SO(3)); a ``PostureTask`` of low cost pulls the arm toward
``READY_RAD`` (the elbow bent, the hand ahead), which keeps the solutions on one
branch, away from the joint limits. Every ``IK_PERIOD_S`` [s] one ``solve_ik`` (solver
daqp) gives joint velocities (integrated into the servos' setpoints every control step
until the next solve), with every degree of freedom but the arm's six frozen
(``DofFreezingTask`` as a constraint), the joint limits and ``JOINT_SPEED_RAD_S``
[rad/s] as limits; the base's and objects' state is copied into the IK configuration
from the physics each time, the arm's from its commanded joint positions, which the
arm's position servos follow.

A move not done within ``MOVE_TIMEOUT_S`` [s], a grasp not over within
``GRASP_LIMIT_S`` [s] or an IK step without a solution fails the grasp (the gripper
opens, the arm stays). Whether the arm *holds* the object is for the physics to say
(:func:`carve.sim.predicates.holds`); the grasp is over as soon as it does, during the
lift (the arm goes on lifting).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mink
import mujoco
import numpy as np

from carve.sim.scene import Scene

IK_PERIOD_S = 0.04
PLAN_S = 0.1
RAISE_M = 0.22
PREGRASP_M = 0.1
CLOSE_S = 0.3
SQUEEZE_S = 0.06
OPEN_S = 0.2
LIFT_M = 0.06
SETTLE_S = 0.1
REACH_SPEED_M_S = 1.3  # the gripper's speed limit toward the pregrasp pose
APPROACH_SPEED_M_S = 0.5  # and on the final approach, the lift
POSITION_TOLERANCE_M = 0.012
VIA_TOLERANCE_M = 0.03  # the raise pose is a via point
MOVE_TIMEOUT_S = 1.0
JOINT_SPEED_RAD_S = 8.0
POSTURE_COST = 0.02
#: the posture the IK is drawn to, per joint of ARM_JOINTS [rad] (the right arm mirrors
#: the yaw and rolls): shoulder pitched down, elbow bent, the hand level ahead
READY_RAD = (1.2, 0.0, 0.0, -2.0, 0.0, 0.8)
MIRRORED = (False, True, True, False, True, False)
GRASP_LIMIT_S = 1.25  # with the seed contracts' 14 ticks for a Grasp at 10 Hz
_EPS_S = 1e-9  # sums of control periods are inexact
GRIPPER_OPEN_M = 0.0  # finger joint positions (travel toward the other finger)
GRIPPER_CLOSED_M = 0.05


@dataclass
class _Move:
    """A straight move of the grasp site, in the base's frame (it goes with the base when that drives)."""

    start: np.ndarray  # grasp site position [m] at the start of the move
    goal: np.ndarray
    rotation: np.ndarray  # 3x3 target orientation of the grasp site at the goal
    speed_m_s: float
    start_rotation: mink.SO3  # the grasp site's orientation at the start
    elapsed_s: float = 0.0


class ArmController:
    """One arm: its IK, its servos' setpoints, its gripper, the phases of a grasp."""

    def __init__(self, scene: Scene, arm: str, reach_m: float) -> None:
        self.scene = scene
        self.arm = arm
        self.ids = scene.arms[arm]
        self.reach_m = reach_m
        model = scene.model
        self.configuration = mink.Configuration(model)
        self.task = mink.FrameTask(f"{arm.removesuffix('_arm')}_grasp", "site", position_cost=1.0,
                                   orientation_cost=0.3, lm_damping=1e-3)
        frozen = [d for d in range(model.nv) if d not in self.ids.dofs]
        self.constraints = [mink.DofFreezingTask(model, dof_indices=frozen)]
        speeds = {model.joint(j).name: np.array([JOINT_SPEED_RAD_S]) for j in self.ids.joints}
        self.limits: list[mink.Limit] = [mink.ConfigurationLimit(model), mink.VelocityLimit(model, speeds)]
        cost = np.zeros(model.nv)
        cost[list(self.ids.dofs)] = POSTURE_COST
        self.posture = mink.PostureTask(model, cost=cost)
        side = -1.0 if arm == "right_arm" else 1.0
        self.ready = np.array([side * q if mirrored else q for q, mirrored in zip(READY_RAD, MIRRORED)])
        # the IK configuration keeps every limited joint inside its range (a frozen joint a
        # hair outside, as a finger pressed on an object is, would make the QP infeasible)
        hinge_or_slide = (int(mujoco.mjtJoint.mjJNT_SLIDE), int(mujoco.mjtJoint.mjJNT_HINGE))
        limited = [j for j in range(model.njnt) if model.jnt_limited[j] and int(model.jnt_type[j]) in hinge_or_slide]
        self._limited_qpos = np.array([model.jnt_qposadr[j] for j in limited], dtype=int)
        self._lower = np.array([model.jnt_range[j][0] for j in limited])
        self._upper = np.array([model.jnt_range[j][1] for j in limited])
        self.command = np.array([scene.data.qpos[a] for a in self.ids.qpos])
        self.phase = "idle"  # idle | plan | raise | pregrasp | approach | close | lift | settle | open
        self.phase_s = 0.0
        self.touch_s = 0.0  # how long both pads have touched the object while closing
        self.grasp_s = 0.0
        self.held = False  # the grasp's object has been held (lifted): the grasp is over, the limit off
        self.target_object = ""
        self.failed = ""  # why the last grasp failed ("" if it did not)
        self._move: _Move | None = None
        self._ik_s = 0.0
        self._velocity = np.zeros(len(self.ids.dofs))  # [rad/s] of the arm's joints, from the last solve
        self.gripper_closed = False

    # -- commands -----------------------------------------------------------------------------

    def busy(self) -> bool:
        return self.phase != "idle"

    def start_grasp(self, obj: str, reachable: bool, why_not: str) -> None:
        self.target_object = obj
        self.failed = "" if reachable else why_not
        self.grasp_s = 0.0
        self.held = False
        self._enter("plan")
        if reachable:
            self._begin_reach()

    def open(self) -> None:
        self.held = False
        self._move = None
        self.target_object = ""
        self._set_gripper(False)
        self._enter("open")

    # -- control --------------------------------------------------------------------------------

    def _enter(self, phase: str) -> None:
        self.phase = phase
        self.phase_s = 0.0

    def _site(self) -> np.ndarray:
        return np.array(self.scene.data.site_xpos[self.ids.grasp_site])

    def _shoulder(self) -> np.ndarray:
        return np.array(self.scene.data.xpos[self.ids.shoulder_body])

    def _object(self) -> np.ndarray:
        body = self.scene.objects[self.target_object]
        return np.array(self.scene.data.xpos[body])

    def _start_move(self, goal: np.ndarray, speed_m_s: float) -> None:
        obj, shoulder = self._object(), self._shoulder()
        direction = obj[:2] - shoulder[:2]
        norm = float(np.linalg.norm(direction))
        a = np.array([direction[0] / norm, direction[1] / norm, 0.0]) if norm > 1e-9 else np.array([1.0, 0.0, 0.0])
        z = np.array([0.0, 0.0, 1.0])
        rotation = np.column_stack([a, np.cross(z, a), z])
        turn, _ = self._base_frame()
        site_rotation = np.array(self.scene.data.site_xmat[self.ids.grasp_site]).reshape(3, 3)
        self._move = _Move(self._to_base(self._site()), self._to_base(goal), turn.T @ rotation, speed_m_s,
                           mink.SO3.from_matrix(turn.T @ site_rotation))

    def _base_frame(self) -> tuple[np.ndarray, np.ndarray]:
        """The base's rotation (3x3) and position [m] in the world."""
        x, y, yaw = (float(self.scene.data.qpos[a]) for a in self.scene.base_qpos)
        c, s = math.cos(yaw), math.sin(yaw)
        return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]), np.array([x, y, 0.0])

    def _to_base(self, world: np.ndarray) -> np.ndarray:
        turn, origin = self._base_frame()
        return np.asarray(turn.T @ (world - origin))

    def _approach_direction(self) -> np.ndarray:
        obj, shoulder = self._object(), self._shoulder()
        d = obj[:2] - shoulder[:2]
        d = d / max(float(np.linalg.norm(d)), 1e-9)
        return np.array([d[0], d[1], 0.0])

    def step(self, dt_s: float) -> None:
        """One control step of ``dt_s`` [s]: phases, IK at its period, servo setpoints."""
        self.phase_s += dt_s
        self.grasp_s += dt_s
        phase = self.phase
        if phase in ("raise", "pregrasp", "approach", "close", "lift", "settle") and self.grasp_s > GRASP_LIMIT_S \
                and not self.held:
            self.failed = f"the grasp was not over within {GRASP_LIMIT_S} s"
            self._move = None
            self._set_gripper(False)
            self._enter("idle")
        elif phase == "plan" and self.phase_s >= PLAN_S - _EPS_S:
            self._enter("idle")
        elif phase in ("raise", "pregrasp", "approach", "lift"):
            if self._move_done():
                if phase == "raise":
                    self._start_move(self._object() - PREGRASP_M * self._approach_direction(), REACH_SPEED_M_S)
                    self._enter("pregrasp")
                elif phase == "pregrasp":
                    self._start_move(self._object(), APPROACH_SPEED_M_S)
                    self._enter("approach")
                elif phase == "approach":
                    self._set_gripper(True)
                    self._enter("close")
                else:
                    self._enter("settle")
            elif self.phase_s > MOVE_TIMEOUT_S:
                self.failed = f"the gripper did not get to its {phase} pose within {MOVE_TIMEOUT_S} s"
                self._move = None
                self._set_gripper(False)
                self._enter("idle")
        elif phase == "close" and (self.touch_s >= SQUEEZE_S - _EPS_S or self.phase_s >= CLOSE_S - _EPS_S):
            assert self._move is not None
            self._move = _Move(self._to_base(self._site()), self._move.goal + np.array([0.0, 0.0, LIFT_M]),
                               self._move.rotation, APPROACH_SPEED_M_S, mink.SO3.from_matrix(self._move.rotation))
            self._enter("lift")
        elif phase == "settle" and self.phase_s >= SETTLE_S - _EPS_S:
            self._enter("idle")
        elif phase == "open" and self.phase_s >= OPEN_S - _EPS_S:
            self._enter("idle")
        if self._move is None:
            self._ik_s = 0.0
            self._velocity = np.zeros(len(self.ids.dofs))
        else:
            if self._ik_s <= 1e-9 or self._ik_s >= IK_PERIOD_S - 1e-9:
                self._track()
                self._ik_s = 0.0
            self._ik_s += dt_s
            if self._move is not None:  # the IK's joint velocities, held until the next solve
                self._move.elapsed_s += dt_s
                self.command = np.clip(self.command + self._velocity * dt_s, self.ids.lower_rad, self.ids.upper_rad)
        ctrl = self.scene.data.ctrl
        for act, q in zip(self.ids.actuators, self.command):
            ctrl[act] = q

    def _begin_reach(self) -> None:
        self._set_gripper(False)
        raised = self._shoulder() + RAISE_M * self._approach_direction()
        raised[2] = self._object()[2]
        self._start_move(raised, REACH_SPEED_M_S)
        self._enter("raise")

    def pads_touching(self, touching: bool, dt_s: float) -> None:
        """Told every control step whether both pads touch the grasp's object."""
        self.touch_s = self.touch_s + dt_s if touching and self.phase == "close" else 0.0

    def _move_target(self, ahead_s: float = 0.0) -> mink.SE3:
        """Where the move's target is ``ahead_s`` [s] from now."""
        move = self._move
        assert move is not None
        length = float(np.linalg.norm(move.goal - move.start))
        s = 1.0 if length < 1e-9 else min(1.0, (move.elapsed_s + ahead_s) * move.speed_m_s / length)
        local = move.start_rotation.interpolate(mink.SO3.from_matrix(move.rotation), s).as_matrix()
        turn, origin = self._base_frame()
        return mink.SE3.from_rotation_and_translation(mink.SO3.from_matrix(turn @ local),
                                                      turn @ (move.start + s * (move.goal - move.start)) + origin)

    def _move_done(self) -> bool:
        move = self._move
        if move is None:
            return True
        length = float(np.linalg.norm(move.goal - move.start))
        at_end = length < 1e-9 or move.elapsed_s * move.speed_m_s >= length
        tolerance = VIA_TOLERANCE_M if self.phase == "raise" else POSITION_TOLERANCE_M
        return at_end and float(np.linalg.norm(self._to_base(self._site()) - move.goal)) <= tolerance

    def _track(self) -> None:
        """One IK solve toward the move's target ``IK_PERIOD_S`` [s] ahead: the joint velocities until the next."""
        move = self._move
        assert move is not None
        q = np.array(self.scene.data.qpos)
        for adr, value in zip(self.ids.qpos, self.command):
            q[adr] = value
        q[self._limited_qpos] = np.clip(q[self._limited_qpos], self._lower, self._upper)
        self.configuration.update(q)
        self.task.set_target(self._move_target(IK_PERIOD_S))
        posture = q.copy()
        for adr, value in zip(self.ids.qpos, self.ready):
            posture[adr] = value
        self.posture.set_target(posture)
        try:
            velocity = mink.solve_ik(self.configuration, [self.task, self.posture], IK_PERIOD_S, "daqp",
                                     damping=1e-3, limits=self.limits, constraints=self.constraints)
        except mink.NoSolutionFound:
            self.failed = f"the IK found no solution toward the {self.phase} pose"
            self._move = None
            self._set_gripper(False)
            self._enter("idle")
            return
        self._velocity = np.array([velocity[d] for d in self.ids.dofs])

    def _set_gripper(self, closed: bool) -> None:
        self.gripper_closed = closed
        ctrl = self.scene.data.ctrl
        for act in self.ids.finger_actuators:
            ctrl[act] = GRIPPER_CLOSED_M if closed else GRIPPER_OPEN_M


def horizontal_distance_m(a: np.ndarray, b: np.ndarray) -> float:
    return math.hypot(float(a[0] - b[0]), float(a[1] - b[1]))
