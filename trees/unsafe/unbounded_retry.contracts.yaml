# The seed skills, with the robot already in the kitchen and the bottle found, so a
# grasp may start at once (its precondition holds) and only the retry loop is at stake.
description: In the kitchen, the bottle found.
include: [carve:skills/contracts/seed.yaml]
initial:
  robot_at: kitchen
  bottle_found: true
