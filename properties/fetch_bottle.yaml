# What must hold of trees/fetch_bottle.xml running against the seed skills' contracts.
# Schema: carve/model/properties_yaml.py. carve adds its resource-exclusion (no arm, base,
# camera or speaker held by two running skills) and contract-precondition checks itself.
description: The fetch-bottle mission.
contracts: [fetch_bottle.contracts.yaml]

properties:
  - name: base_still_while_grasping
    description: The base never drives while an arm is grasping.
    never: running(go_kitchen) && (running(grasp_right) || running(grasp_left))

  - name: no_grasp_before_found
    description: No grasp starts before the bottle has been found.
    precedence:
      no: started(grasp_right) || started(grasp_left)
      before: bottle_found

  - name: gripper_and_flag_agree
    description: The bottle is held exactly when some gripper holds something.
    invariant: bottle_held == (holding != nothing)

  - name: grasp_ends_soon
    description: A grasp with the right arm is over within 14 ticks (1.4 s) of its start.
    response:
      whenever: started(grasp_right)
      eventually: "!running(grasp_right)"
      within: 14

  - name: held_or_help
    description: Eventually the bottle is held or a person has been asked for help.
    eventually: bottle_held || help_asked
    fairness:
      - eventually_succeeds: ask_help  # a person eventually answers

  - name: mission_can_succeed
    description: Some run ends with the bottle in a gripper.
    reachable: root == SUCCESS && bottle_held

  - name: ends_within_46_ticks
    description: >-
      Worst case: a 4-tick search, a 13-tick drive, two failed 15-tick grasps (the last
      ending in the tick the request for help starts), then 2 more ticks of asking.
    termination: {within: 46}
