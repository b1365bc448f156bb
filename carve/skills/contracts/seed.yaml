# Contracts of the seed's skills: a mobile manipulator that finds a bottle, drives to the
# kitchen and grasps the bottle with its right or left arm, asking for help on failure.
# The schema is documented in carve/model/contracts_yaml.py. A mission includes this file
# (include: [carve:skills/contracts/seed.yaml]) and may change the initial values.
description: The seed's skills (navigation, perception, grasping, speech, blackboard service).

world:
  robot_at:
    type: enum
    values: [home, kitchen, table]
    initial: home
    description: The named place the base is at (or last left, while it drives).
  path_blocked:
    type: bool
    initial: false
    description: Something blocks the base's way; a GoTo then fails.
  bottle_visible:
    type: bool
    initial: false
    description: Perception has seen the bottle.
  bottle_found:
    type: bool
    initial: false
    description: The blackboard service's flag that the bottle is found (target bottle, flag found).
  holding:
    type: enum
    values: [nothing, right_arm, left_arm]
    initial: nothing
    description: The arm whose gripper holds an object.
  bottle_held:
    type: bool
    initial: false
    description: The bottle is in a gripper.
  help_asked:
    type: bool
    initial: false
    description: A person has been asked for help.

environment:
  - name: people_move
    description: Between two ticks, people may step into or out of the base's way.
    set: {path_blocked: "!path_blocked"}
    always: false

contracts:
  # The blackboard service (serverPort /blackboard): flags named <target>_<flag>.
  CheckCondition:
    kind: condition
    description: SUCCESS exactly when the flag <target>_<flag> is set.
    returns: ${target}_${flag}
  SetCondition:
    kind: action
    description: Sets the flag <target>_<flag>.
    running: false
    outcomes:
      - status: SUCCESS
        effects: {"${target}_${flag}": true}
  ResetCondition:
    kind: action
    description: Clears the flag <target>_<flag>.
    running: false
    outcomes:
      - status: SUCCESS
        effects: {"${target}_${flag}": false}

  FindObject:
    kind: action
    description: Looks for the target with the head camera for one to three ticks.
    resources: [head_camera]
    running: {min_ticks: 1, max_ticks: 3}
    outcomes:
      - status: SUCCESS
        effects: {"${target}_visible": true}
      - status: FAILURE

  GoTo:
    kind: action
    description: Drives the base to a named place; fails when the way is blocked.
    resources: [base]
    # 1.2 s at 10 Hz: the MuJoCo base drives the 0.3 m from home to the kitchen and stops
    # in 0.9 s (1 m/s, 2 m/s^2; 1.1 s from the table), the kinematic robot in 0.3 s
    running: {min_ticks: 1, max_ticks: 12}
    outcomes:
      - status: SUCCESS
        when: "!path_blocked"
        effects: {robot_at: $target}
      - status: FAILURE
        when: path_blocked
    on_halt:
      robot_at: any_of(robot_at, $target)  # stopped on the way: still at the start, or already there

  Grasp:
    kind: action
    description: Grasps the target with the arm named by resources; the grasp may slip.
    resources: [$resources]
    # the MuJoCo arm gives up a grasp not over within 1.25 s (raise, reach, approach, close,
    # lift: about 1 s when it holds), the kinematic gripper closes in 0.2 s
    running: {min_ticks: 1, max_ticks: 14}
    requires: robot_at == kitchen && ${target}_found
    outcomes:
      - status: SUCCESS
        effects: {holding: $resources, "${target}_held": true}
      - status: FAILURE

  Release:
    kind: action
    description: Opens the gripper of the arm named by resources.
    resources: [$resources]
    running: {min_ticks: 0, max_ticks: 2}
    outcomes:
      - status: SUCCESS
        when: holding == $resources
        effects: {holding: nothing, bottle_held: false}
      - status: SUCCESS
        when: holding != $resources

  AskForHelp:
    kind: action
    description: Asks a person for help; the request is always delivered.
    resources: [speaker]
    running: {min_ticks: 0, max_ticks: 2}
    outcomes:
      - status: SUCCESS
        effects: {help_asked: true}
