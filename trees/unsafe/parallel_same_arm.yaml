# Expected verdict: resource_exclusion is VIOLATED (grasp_a and grasp_b both hold
# right_arm in the first tick of the Parallel).
description: Two grasps with the same arm at once.
contracts: [carve:skills/contracts/seed.yaml]

properties:
  - name: resource_exclusion
    description: No arm is used by two skills at once.
    resource_exclusion: true

  - name: one_grasp_at_a_time
    description: The same, said with node observables.
    never: running(grasp_a) && running(grasp_b)
