# What `carve verify` must conclude about every shipped tree (checked by .ci/verify_trees).
# Verdicts: PROVED, VIOLATED, HOLDS_UP_TO, UNKNOWN (a reachable property: REACHABLE or
# UNREACHABLE); `exit` is carve verify's exit code.
- tree: trees/fetch_bottle.xml
  properties: properties/fetch_bottle.yaml
  exit: 0
  verdicts:
    base_still_while_grasping: PROVED
    no_grasp_before_found: PROVED
    gripper_and_flag_agree: PROVED
    grasp_ends_soon: PROVED
    held_or_help: PROVED
    mission_can_succeed: REACHABLE
    ends_within_46_ticks: PROVED
    resource_exclusion: PROVED
    contract_preconditions: PROVED
- tree: trees/unsafe/parallel_same_arm.xml
  properties: trees/unsafe/parallel_same_arm.yaml
  exit: 1
  verdicts:
    resource_exclusion: VIOLATED
    one_grasp_at_a_time: VIOLATED
    contract_preconditions: PROVED
- tree: trees/unsafe/grasp_before_find.xml
  properties: trees/unsafe/grasp_before_find.yaml
  exit: 1
  verdicts:
    no_grasp_before_found: VIOLATED
    resource_exclusion: PROVED
    contract_preconditions: VIOLATED
- tree: trees/unsafe/unbounded_retry.xml
  properties: trees/unsafe/unbounded_retry.yaml
  exit: 1
  verdicts:
    bottle_eventually_held: VIOLATED
    resource_exclusion: PROVED
    contract_preconditions: PROVED
