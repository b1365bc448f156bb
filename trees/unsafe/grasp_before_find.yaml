# Expected verdicts: no_grasp_before_found and contract_preconditions (added by carve)
# are VIOLATED: grasp_right starts right after the drive, with bottle_found still false.
description: Find and grasp swapped.
contracts: [carve:skills/contracts/seed.yaml]

properties:
  - name: no_grasp_before_found
    description: No grasp starts before the bottle has been found.
    precedence:
      no: started(grasp_right)
      before: bottle_found
