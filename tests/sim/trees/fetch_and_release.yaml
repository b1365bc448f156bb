# Properties of tests/sim/trees/fetch_and_release.xml against the seed contracts.
description: Fetch the bottle, carry it home, let go of it.
contracts: [../../../properties/fetch_bottle.contracts.yaml]
properties:
  - name: gripper_and_flag_agree
    description: The bottle is held exactly when some gripper holds something.
    invariant: bottle_held == (holding != nothing)
