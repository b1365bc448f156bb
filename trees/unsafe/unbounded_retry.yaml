# Expected verdict: bottle_eventually_held is VIOLATED by a lasso: grasp_right starts,
# runs, fails and is retried forever. Without a fairness assumption nothing rules the
# loop out (with `fairness: [{eventually_succeeds: grasp_right}]` it would hold).
description: A grasp retried forever.
contracts: [unbounded_retry.contracts.yaml]

properties:
  - name: bottle_eventually_held
    description: Eventually the bottle is held (no fairness assumed).
    eventually: bottle_held
