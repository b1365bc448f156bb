"""Faults the MuJoCo world can inject (``carve run --fault NAME``), and what the mission then does.

- ``bottle_moved``: ``MOVE_AFTER_S`` [s] after the base starts its first drive, the
  bottle is moved to ``MOVED_TO`` (the far corner of the counter), out of both arms'
  reach: both grasps fail, the robot asks for help.
- ``grasp_slip``: the bottle is slippery (friction ``SLIPPERY`` on it and on every finger
  pad): the gripper closes and lifts, the bottle slides out, the grasp fails; the robot
  asks for help.
- ``base_blocked``: an obstacle stands between home and the kitchen
  (``OBSTACLE_AT``): the base stalls against it, reports itself blocked, the drive fails
  (GoTo's contract: FAILURE when path_blocked) and the robot asks for help.
"""

from __future__ import annotations

from carve.errors import CarveError

FAULTS = {
    "bottle_moved": "the bottle is moved out of reach while the robot drives to it",
    "grasp_slip": "the bottle is too slippery to hold: it slides out of the gripper on the lift",
    "base_blocked": "an obstacle blocks the base's way to the kitchen",
}
MOVE_AFTER_S = 0.3
MOVED_TO = (0.95, -0.6, 0.8)  # [m]
SLIPPERY = 0.02  # sliding friction coefficient
OBSTACLE_AT = (0.28, 0.0, 0.2)  # [m], the obstacle box's centre


def check_fault(name: str | None) -> str | None:
    """``name`` if it is a fault (None for none); else a CarveError listing the faults."""
    if name is None or name in FAULTS:
        return name
    raise CarveError(f"unknown --fault '{name}'", expected="a fault of the MuJoCo world", found=name,
                     choices=tuple(FAULTS))
