"""The MuJoCo robot: the seed's robot services (base, arms, perception, speech) over physics.

:class:`MujocoRobot` implements :class:`~carve.skills.seed.services.SimulatedRobot`:
``advance(dt_s)`` runs the whole control periods of ``dt_s``: the controllers
(:mod:`carve.sim.base`, :mod:`carve.sim.arm`) once per ``CONTROL_PERIOD_S`` [s], the
physics steps in it (2 ms each in ``sim/kitchen.xml``; the servos run at every one), and
carries the rest of ``dt_s`` to the next call; nothing
moves between two calls, so a run in lock-step with the tree is deterministic: the
same commands give the same states, bit for bit. Time is counted in physics steps.

- base: ``drive_to`` / ``reached`` / ``stop`` / ``blocked`` / ``pose`` of the base
  controller (speed limits ``max_speed_m_s``, ``max_turn_rad_s`` and the tolerances
  ``goal_tolerance_m``, ``goal_tolerance_rad`` of the blackboard's ``[robot]``);
- arms: a grasp is refused (fails after the planning time) when the object is farther
  than ``arm_reach_m`` [m] horizontally from the shoulder or already held, else the
  arm controller's reach-approach-close-lift; ``holding`` is what the physics says
  (:func:`carve.sim.predicates.holds`: both pads touch it and it is off its support);
- perception: a detection takes ``detect_s`` [s]; it sees the object when it is in the
  head camera's view and not occluded at the end (:func:`carve.sim.predicates.in_view`);
- speech: saying a request takes ``speak_s`` [s].

Thread-safe (a lock around every call): remote skills reach it from the robot service's
threads. ``listeners`` are called after every control period (recording, plots).
"""

from __future__ import annotations

import threading
from pathlib import Path
from typing import Callable

import mujoco

from carve.sim import faults as fault_model
from carve.sim.arm import ArmController, horizontal_distance_m
from carve.sim.base import BaseController
from carve.sim.predicates import holds, in_view, touching
from carve.sim.scene import Scene, load_scene
from carve.skills.seed.services import ARMS, Pose
from carve.skills.seed.timed import TimedPerception, TimedSpeech
from carve.skills.seed.world import SeedWorld

CONTROL_PERIOD_S = 0.01


class MujocoRobot:
    """The robot services over a MuJoCo scene (see the module's docstring)."""

    def __init__(self, world: SeedWorld, scene_path: Path | None = None, fault: str | None = None) -> None:
        self.world = world
        self.parameters = p = world.robot
        self.fault = fault_model.check_fault(fault)
        self.scene: Scene = load_scene(world, scene_path)
        self.lock = threading.RLock()
        self.steps = 0
        self._carried_s = 0.0  # advance() time not yet stepped: less than a control period [s]
        self.base_controller = BaseController(self.scene, p.max_speed_m_s, p.max_turn_rad_s, p.goal_tolerance_m,
                                              p.goal_tolerance_rad)
        self.arm_controllers = {arm: ArmController(self.scene, arm, p.arm_reach_m) for arm in ARMS}
        self._drive_started_step: int | None = None
        self._moved = False
        #: the height [m] of each object's centre where it last stood (set when a grasp starts)
        self.support_z_m = {name: float(self.scene.data.xpos[body][2]) for name, body in self.scene.objects.items()}
        self.listeners: list[Callable[[MujocoRobot], None]] = []
        self.base = _Base(self)
        self.arms = _Arms(self)
        self.perception = TimedPerception(self.lock, self._steps(p.detect_s), self._in_view)
        self.speech = TimedSpeech(self.lock, self._steps(p.speak_s))
        self._apply_static_fault()

    @property
    def time_s(self) -> float:
        return self.steps * self.scene.timestep_s

    def _steps(self, seconds: float) -> int:
        return max(1, round(seconds / self.scene.timestep_s))

    # -- faults ------------------------------------------------------------------------------

    def _apply_static_fault(self) -> None:
        scene = self.scene
        if self.fault == "base_blocked":
            scene.data.mocap_pos[scene.obstacle_mocap] = fault_model.OBSTACLE_AT
        elif self.fault == "grasp_slip":
            model = scene.model
            pads = [g for ids in scene.arms.values() for g in ids.finger_geoms]
            for geom in pads + [g for g in range(model.ngeom) if model.geom_bodyid[g] in scene.objects.values()]:
                model.geom_friction[geom][0] = fault_model.SLIPPERY
        mujoco.mj_forward(scene.model, scene.data)

    def _dynamic_fault(self) -> None:
        if self.fault != "bottle_moved" or self._moved or self._drive_started_step is None:
            return
        if self.steps - self._drive_started_step >= self._steps(fault_model.MOVE_AFTER_S):
            self._moved = True
            for name in self.scene.objects:
                adr = self.scene.object_qpos[name]
                self.scene.data.qpos[adr:adr + 7] = (*fault_model.MOVED_TO, 1.0, 0.0, 0.0, 0.0)
                dof = int(self.scene.model.jnt_dofadr[self.scene.model.body_jntadr[self.scene.objects[name]]])
                self.scene.data.qvel[dof:dof + 6] = 0.0

    # -- time ------------------------------------------------------------------------------------

    def advance(self, dt_s: float) -> None:
        """Move time on by ``dt_s`` [s], in whole control periods: what is left of ``dt_s`` is
        carried to the next call, so the controllers' clocks and the physics' stay one."""
        with self.lock:
            model, data = self.scene.model, self.scene.data
            per_control = self._steps(CONTROL_PERIOD_S)
            control_s = per_control * self.scene.timestep_s
            self._carried_s += dt_s
            periods = int(self._carried_s / control_s + 1e-9)
            self._carried_s -= periods * control_s
            for _ in range(periods):
                self.base_controller.step(control_s)
                for controller in self.arm_controllers.values():
                    controller.step(control_s)
                self._dynamic_fault()
                mujoco.mj_step(model, data, nstep=per_control)
                self.steps += per_control
                self._count_down(per_control)
                self._note_held(control_s)
                for listener in self.listeners:
                    listener(self)

    def _note_held(self, dt_s: float) -> None:
        """Tells a closing gripper when its pads touch; a grasp is over once its object is held during the lift."""
        for arm, controller in self.arm_controllers.items():
            if controller.phase == "close":
                contacts = touching(self.scene, self.scene.objects[controller.target_object])
                controller.pads_touching(all(f in contacts for f in self.scene.arms[arm].finger_geoms), dt_s)
            elif not controller.held and controller.phase in ("lift", "settle") \
                    and self.holding(arm) == controller.target_object:
                controller.held = True

    def _count_down(self, steps: int) -> None:
        self.perception.advance(steps)
        self.speech.advance(steps)

    def _in_view(self, obj: str) -> bool:
        return in_view(self.scene, obj, self.parameters.camera_fov_rad, self.parameters.camera_range_m)

    # -- what the services ask ---------------------------------------------------------------

    def holder(self, obj: str) -> str:
        """The arm that holds ``obj`` now, or ``""``."""
        support = self.support_z_m.get(obj, 0.0)
        return next((arm for arm in ARMS if holds(self.scene, arm, obj, support)), "")

    def holding(self, arm: str) -> str:
        if arm not in ARMS:
            return ""
        return next((obj for obj in sorted(self.scene.objects)
                     if holds(self.scene, arm, obj, self.support_z_m[obj])), "")

    def busy(self, arm: str) -> bool:
        """The arm's gripper is moving: a grasp is over once its object is held (the lift goes on), an
        opening once the gripper holds nothing (the fingers go on opening)."""
        controller = self.arm_controllers.get(arm)
        if controller is None or not controller.busy():
            return False
        if controller.phase == "open":
            return self.holding(arm) != ""
        return not controller.held

    def grasp(self, arm: str, obj: str) -> None:
        if arm not in ARMS:
            return
        controller = self.arm_controllers[arm]
        why_not = ""
        if obj not in self.scene.objects:
            why_not = f"there is no '{obj}'"
        elif self.holder(obj):
            why_not = f"the {obj} is held already"
        else:
            shoulder = self.scene.data.xpos[self.scene.arms[arm].shoulder_body]
            distance = horizontal_distance_m(self.scene.data.xpos[self.scene.objects[obj]], shoulder)
            if distance > self.parameters.arm_reach_m:
                why_not = f"the {obj} is {distance:.2f} m from the shoulder, beyond reach"
            self.support_z_m[obj] = float(self.scene.data.xpos[self.scene.objects[obj]][2])
        controller.start_grasp(obj, not why_not, why_not)


class _Base:
    def __init__(self, robot: MujocoRobot) -> None:
        self._r = robot

    def drive_to(self, goal: Pose) -> None:
        with self._r.lock:
            self._r.base_controller.drive_to(goal)
            if self._r._drive_started_step is None:
                self._r._drive_started_step = self._r.steps

    def reached(self) -> bool:
        with self._r.lock:
            return self._r.base_controller.reached()

    def stop(self) -> None:
        with self._r.lock:
            self._r.base_controller.stop()

    def blocked(self) -> bool:
        with self._r.lock:
            return self._r.base_controller.blocked

    def pose(self) -> Pose:
        with self._r.lock:
            return self._r.base_controller.measured()


class _Arms:
    def __init__(self, robot: MujocoRobot) -> None:
        self._r = robot

    def grasp(self, arm: str, obj: str) -> None:
        with self._r.lock:
            self._r.grasp(arm, obj)

    def busy(self, arm: str) -> bool:
        with self._r.lock:
            return self._r.busy(arm)

    def holding(self, arm: str) -> str:
        with self._r.lock:
            return self._r.holding(arm)

    def open(self, arm: str) -> None:
        with self._r.lock:
            controller = self._r.arm_controllers.get(arm)
            if controller is not None:
                controller.open()
