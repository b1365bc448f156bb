"""The MuJoCo world of carve run: the kitchen model (``sim/kitchen.xml``) and a robot over it.

- ``scene``: loads the MJCF, resolves the names the controllers need, places the robot
  and the objects as the blackboard says.
- ``base``: the base controller (drive to a pose along a limited path, hold it, stall
  detection).
- ``arm``: the arm controller (a grasp as Cartesian moves by mink's differential IK).
- ``predicates``: held (contacts, lifted) and in view (camera field of view, ray cast).
- ``robot``: ``MujocoRobot``, the seed's robot services over the physics.
- ``faults``: the faults ``carve run --fault`` injects.
- ``record``: offscreen video frames, the base's path and the skills' timeline.
"""

import os

# Offscreen rendering on the CPU by default (Mesa's EGL; osmesa needs libosmesa6). Read by
# mujoco when it is imported, so before any module of this package imports it.
os.environ.setdefault("MUJOCO_GL", "egl")
