"""What the physics says, as the facts the contracts speak of: held, visible.

- :func:`holds`: the arm's two finger pads both touch the object, the object touches
  nothing of the environment (floor, counter, table: geom group 0) and it is at least
  ``LIFTED_M`` [m] above where it stood (``support_z_m``): lifted, carried by the
  gripper alone (the margin keeps a bottle just leaving the counter from flickering).
- :func:`in_view`: the object's centre is in the head camera's image (its vertical
  field of view ``fovy`` from the model, the horizontal one ``fov_rad`` [rad]), at most
  ``range_m`` [m] away, and the first thing a ray from the camera to it hits is the
  object (not occluded; the head itself is not in the way of its own camera).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from carve.sim.scene import Scene

LIFTED_M = 0.015


def touching(scene: Scene, body: int) -> set[int]:
    """The geoms in contact with a geom of ``body``."""
    model, data = scene.model, scene.data
    found: set[int] = set()
    for i in range(data.ncon):
        contact = data.contact[i]
        g1, g2 = int(contact.geom1), int(contact.geom2)
        if model.geom_bodyid[g1] == body:
            found.add(g2)
        elif model.geom_bodyid[g2] == body:
            found.add(g1)
    return found


def holds(scene: Scene, arm: str, obj: str, support_z_m: float) -> bool:
    """The gripper of ``arm`` holds ``obj``, lifted from ``support_z_m`` [m] (its centre's height when it stood)."""
    body = scene.objects.get(obj)
    if body is None or float(scene.data.xpos[body][2]) < support_z_m + LIFTED_M:
        return False
    contacts = touching(scene, body)
    fingers = scene.arms[arm].finger_geoms
    return all(f in contacts for f in fingers) and not contacts & scene.environment_geoms


def in_view(scene: Scene, obj: str, fov_rad: float, range_m: float) -> bool:
    """``obj`` is seen by the head camera now."""
    body = scene.objects.get(obj)
    if body is None:
        return False
    model, data = scene.model, scene.data
    camera = np.array(data.cam_xpos[scene.camera])
    frame = np.array(data.cam_xmat[scene.camera]).reshape(3, 3)
    target = np.array(data.xpos[body])
    offset = target - camera
    distance = float(np.linalg.norm(offset))
    if distance > range_m or distance < 1e-6:
        return False
    local = frame.T @ offset  # camera frame: x right, y up, looking along -z
    depth = -float(local[2])
    if depth <= 0:
        return False
    fovy_rad = math.radians(float(model.cam_fovy[scene.camera]))
    if abs(math.atan2(float(local[0]), depth)) > fov_rad / 2 or abs(math.atan2(float(local[1]), depth)) > fovy_rad / 2:
        return False
    geom = np.array([-1], dtype=np.int32)
    mujoco.mj_ray(model, data, camera, offset / distance, None, 1, scene.head_body, geom)
    return int(geom[0]) >= 0 and int(model.geom_bodyid[geom[0]]) == body
