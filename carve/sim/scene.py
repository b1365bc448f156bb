"""The MuJoCo kitchen (``sim/kitchen.xml``) loaded, with the names carve's controllers use.

:func:`load_scene` compiles the MJCF, resolves every joint, actuator, site and geom the
controllers need (an MJCF without them is a :class:`~carve.errors.CarveError` naming
the missing element), checks that the model's place sites (``place_<name>``) agree with
the blackboard's places, puts the robot on its start place and the objects (a body with
a free joint named like the blackboard's object) where the blackboard says.

Units: [m], [rad], [s], as in the MJCF.
"""

from __future__ import annotations

import importlib.resources
import math
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from carve.errors import CarveError, SourceLocation
from carve.skills.seed.services import ARMS
from carve.skills.seed.world import SeedWorld

#: The model carve runs by default, package data (so an installed carve finds it): a copy of
#: the repository's ``sim/kitchen.xml``, the example a user edits and passes with ``--scene``.
DEFAULT_SCENE = Path(str(importlib.resources.files("carve.sim").joinpath("kitchen.xml")))

#: The joints of one arm, shoulder to wrist, after the arm's prefix (``left_``).
ARM_JOINTS = ("shoulder_pitch", "shoulder_yaw", "shoulder_roll", "elbow", "wrist_roll", "wrist_pitch")
BASE_JOINTS = ("base_x", "base_y", "base_yaw")
#: How far a place site may be from the blackboard's place [m], [rad].
PLACE_TOLERANCE_M = 0.01
PLACE_TOLERANCE_RAD = 0.02


def prefix(arm: str) -> str:
    """``"left"`` for ``"left_arm"``."""
    return arm.removesuffix("_arm")


@dataclass(frozen=True)
class ArmIds:
    """One arm's indices in the model."""

    joints: tuple[int, ...]
    qpos: tuple[int, ...]  # qpos addresses of the six joints
    dofs: tuple[int, ...]  # dof addresses
    actuators: tuple[int, ...]
    fingers_qpos: tuple[int, int]
    finger_actuators: tuple[int, int]
    finger_geoms: tuple[int, int]
    grasp_site: int
    shoulder_body: int
    lower_rad: np.ndarray
    upper_rad: np.ndarray


@dataclass
class Scene:
    """A compiled model, its data, and the ids the controllers use."""

    path: Path
    model: mujoco.MjModel
    data: mujoco.MjData
    base_qpos: tuple[int, int, int]
    base_dofs: tuple[int, int, int]
    base_actuators: tuple[int, int, int]
    torso_actuator: int
    arms: dict[str, ArmIds]
    objects: dict[str, int]  # object name -> body id (bodies with a free joint)
    object_qpos: dict[str, int]  # object name -> qpos address of its free joint
    environment_geoms: frozenset[int]  # geoms of group 0 (floor, counter, table, obstacle)
    head_body: int
    camera: int
    obstacle_mocap: int

    @property
    def timestep_s(self) -> float:
        return float(self.model.opt.timestep)


def _id(model: mujoco.MjModel, kind: mujoco.mjtObj, name: str, path: Path) -> int:
    index = int(mujoco.mj_name2id(model, kind, name))
    if index < 0:
        what = str(kind).split(".")[-1].removeprefix("mjOBJ_").lower()
        raise CarveError(f"the MuJoCo model has no {what} '{name}' (carve's robot needs it)", SourceLocation(str(path)),
                         expected=f"a {what} named {name}")
    return index


def load_scene(world: SeedWorld, path: Path | None = None) -> Scene:
    """The scene of ``path`` (default :data:`DEFAULT_SCENE`) set up for ``world``."""
    path = path or DEFAULT_SCENE
    if not path.is_file():
        raise CarveError(f"no MuJoCo model at {path}", SourceLocation(str(path)), expected="an MJCF file")
    try:
        model = mujoco.MjModel.from_xml_path(str(path))
    except ValueError as exc:
        raise CarveError(f"the MuJoCo model does not load: {exc}", SourceLocation(str(path))) from None
    data = mujoco.MjData(model)
    obj = mujoco.mjtObj
    J, A, S, G, B = obj.mjOBJ_JOINT, obj.mjOBJ_ACTUATOR, obj.mjOBJ_SITE, obj.mjOBJ_GEOM, obj.mjOBJ_BODY

    def joints(names: tuple[str, ...]) -> tuple[int, ...]:
        return tuple(_id(model, J, n, path) for n in names)

    base = joints(BASE_JOINTS)
    arms: dict[str, ArmIds] = {}
    for arm in ARMS:
        p = prefix(arm)
        ids = joints(tuple(f"{p}_{j}" for j in ARM_JOINTS))
        fingers = joints((f"{p}_finger_l", f"{p}_finger_r"))
        arms[arm] = ArmIds(
            joints=ids,
            qpos=tuple(int(model.jnt_qposadr[j]) for j in ids),
            dofs=tuple(int(model.jnt_dofadr[j]) for j in ids),
            actuators=tuple(_id(model, A, f"{p}_{j}", path) for j in ARM_JOINTS),
            fingers_qpos=(int(model.jnt_qposadr[fingers[0]]), int(model.jnt_qposadr[fingers[1]])),
            finger_actuators=(_id(model, A, f"{p}_finger_l", path), _id(model, A, f"{p}_finger_r", path)),
            finger_geoms=(_id(model, G, f"{p}_finger_l", path), _id(model, G, f"{p}_finger_r", path)),
            grasp_site=_id(model, S, f"{p}_grasp", path),
            shoulder_body=_id(model, B, f"{p}_shoulder", path),
            lower_rad=np.array([model.jnt_range[j][0] for j in ids]),
            upper_rad=np.array([model.jnt_range[j][1] for j in ids]),
        )
    objects: dict[str, int] = {}
    object_qpos: dict[str, int] = {}
    for name in sorted(world.objects):
        body = _id(model, B, name, path)
        free = [j for j in range(model.njnt) if model.jnt_bodyid[j] == body
                and int(model.jnt_type[j]) == int(mujoco.mjtJoint.mjJNT_FREE)]
        if not free:
            raise CarveError(f"the MuJoCo body '{name}' has no free joint: it cannot be grasped",
                             SourceLocation(str(path)), expected=f"<freejoint/> in body {name}")
        objects[name] = body
        object_qpos[name] = int(model.jnt_qposadr[free[0]])
    obstacle = _id(model, B, "obstacle", path)
    scene = Scene(
        path=path, model=model, data=data,
        base_qpos=(int(model.jnt_qposadr[base[0]]), int(model.jnt_qposadr[base[1]]), int(model.jnt_qposadr[base[2]])),
        base_dofs=(int(model.jnt_dofadr[base[0]]), int(model.jnt_dofadr[base[1]]), int(model.jnt_dofadr[base[2]])),
        base_actuators=tuple(_id(model, A, n, path) for n in BASE_JOINTS),  # type: ignore[arg-type]
        torso_actuator=_id(model, A, "torso_lift", path),
        arms=arms, objects=objects, object_qpos=object_qpos,
        environment_geoms=frozenset(g for g in range(model.ngeom) if model.geom_group[g] == 0),
        head_body=_id(model, B, "head", path),
        camera=_id(model, obj.mjOBJ_CAMERA, "head_camera", path),
        obstacle_mocap=int(model.body_mocapid[obstacle]),
    )
    _check_places(scene, world)
    reset(scene, world)
    return scene


def _check_places(scene: Scene, world: SeedWorld) -> None:
    """Every place site of the model is where the blackboard says."""
    model, data = scene.model, scene.data
    mujoco.mj_forward(model, data)
    for name, pose in sorted(world.places.items()):
        site = int(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, f"place_{name}"))
        if site < 0:
            continue
        x, y = float(data.site_xpos[site][0]), float(data.site_xpos[site][1])
        xmat = data.site_xmat[site]
        heading = math.atan2(float(xmat[3]), float(xmat[0]))
        turn = math.atan2(math.sin(heading - pose.theta_rad), math.cos(heading - pose.theta_rad))
        if math.hypot(x - pose.x_m, y - pose.y_m) > PLACE_TOLERANCE_M or abs(turn) > PLACE_TOLERANCE_RAD:
            raise CarveError(f"the place '{name}' is at x={pose.x_m} y={pose.y_m} theta={pose.theta_rad} on the "
                             f"blackboard but its site place_{name} in the MuJoCo model is at x={x:.3f} y={y:.3f} "
                             f"theta={heading:.3f}", SourceLocation(str(scene.path)),
                             expected="the same pose in both (or no site)")


def reset(scene: Scene, world: SeedWorld) -> None:
    """The rest pose (keyframe ``rest``, else the model's qpos0), the robot at its start, objects in place."""
    model, data = scene.model, scene.data
    key = int(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, "rest"))
    if key >= 0:
        mujoco.mj_resetDataKeyframe(model, data, key)
    else:
        mujoco.mj_resetData(model, data)
    start = world.start_pose()
    for adr, act, value in zip(scene.base_qpos, scene.base_actuators, start):
        data.qpos[adr] = value
        data.ctrl[act] = value
    for name, (x, y, z) in world.objects.items():
        adr = scene.object_qpos[name]
        data.qpos[adr:adr + 7] = (x, y, z, 1.0, 0.0, 0.0, 0.0)
    data.qvel[:] = 0.0
    mujoco.mj_forward(model, data)
