# The world of trees/fetch_bottle.xml: the seed skills, and where things start.
description: The fetch-bottle mission, starting at home or at the table.
include: [carve:skills/contracts/seed.yaml]
initial:
  robot_at: {any_of: [home, table]}
  bottle_found: {any_of: [false, true]}  # an earlier search may already have found it
