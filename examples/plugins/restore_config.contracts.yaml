# The world of restore_config.xml: the slow-mode flag on the blackboard, and what a
# drive promises (it runs one to three ticks, and it may fail).
blackboard:
  slow: {type: bool, initial: false, description: the base drives slowly}
contracts:
  Drive:
    kind: action
    description: Drive the base to a named place.
    running: {min_ticks: 1, max_ticks: 3}
    outcomes: [SUCCESS, FAILURE]
