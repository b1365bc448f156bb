# Contracts of the monitor tests' leaves: only blackboard entries, which the Groot2
# protocol shows (no world variable: the executor's world is not observed).
blackboard:
  found: {type: bool, initial: false}
contracts:
  Check:
    kind: condition
  Move:
    kind: action
    resources: [base]
    running: {min_ticks: 1, max_ticks: 5}
    outcomes: [SUCCESS, FAILURE]
  GraspRight:
    kind: action
    resources: [right_arm]
    running: {min_ticks: 1, max_ticks: 4}
    requires: found
    outcomes: [SUCCESS, FAILURE]
  GraspLeft:
    kind: action
    resources: [left_arm]
    running: {min_ticks: 1, max_ticks: 4}
    requires: found
    outcomes: [SUCCESS, FAILURE]
