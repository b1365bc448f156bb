# Nav2's BT leaves (nav2_behavior_tree's action and condition plugins, Humble and Jazzy),
# as contracts: what Nav2's documentation promises of each node, and nothing more.
#
# Include it from a contracts file (carve init writes one for a tree):
#     include: [carve:contracts/nav2.yaml]
# The schema is documented in carve/model/contracts_yaml.py.
#
# Source of every promise: the node's page under "Behavior Tree XML Nodes" of the Nav2
# configuration guide (docs.nav2.org, configuration/packages/bt-plugins/...), and the
# class pages of the nav2_behavior_tree API documentation (docs.ros.org) for the base
# class (SyncActionNode: answers within its tick). What that means here:
#
# - An action's outcomes are free (SUCCESS or FAILURE, after any number of RUNNING ticks)
#   unless its page says otherwise; no documented duration bound, no max_ticks. Nav2's
#   behaviors give up after `time_allowance` seconds, but the bound depends on the port's
#   value and on the tick period, so it is left to you: at carve verify's default period
#   (--period-ms 100), time_allowance="10" is about running: {max_ticks: 100}.
# - A condition answers from the world variables below, which change between any two
#   ticks as the robot's world may change them (the environment updates).
# - Resources: every action that moves the base holds `base` while RUNNING; a costmap
#   clearing holds the costmap service it calls (its service_name), so two clearings of
#   one costmap never overlap (carve's resource_exclusion property checks both).
# - No contract here has a `requires`: Nav2 documents no precondition of a node.
#
# - The world variables are `optional`: a tree is checked only with those its nodes and
#   properties use.
#
# To tighten for your robot: a contract is found by the node's ID, and an ID has one
# contract, so copy this file next to your tree, include the copy instead, and edit it:
# set max_ticks from your time allowances and controller timeouts, remove outcomes your
# servers cannot give, add effects (a ClearEntireCostmap that unblocks the path:
# effects {path_valid: true}), and narrow the environment updates.
description: Nav2's BT leaves (nav2_behavior_tree, Humble and Jazzy), as far as Nav2's documentation promises.

world:
  goal_updated:
    type: bool
    initial: {any_of: [true, false]}
    optional: true
    description: A new goal (or goals) arrived since the tree last looked (GoalUpdated, GlobalUpdatedGoal).
  goal_reached:
    type: bool
    initial: {any_of: [true, false]}
    optional: true
    description: The robot is within goal_reached_tol of the goal (GoalReached).
  path_valid:
    type: bool
    initial: {any_of: [true, false]}
    optional: true
    description: The current path is free of obstacles in the costmap (IsPathValid).
  robot_stuck:
    type: bool
    initial: {any_of: [true, false]}
    optional: true
    description: The robot's odometry says it is not progressing (IsStuck).
  battery_low:
    type: bool
    initial: {any_of: [true, false]}
    optional: true
    description: The battery is below min_battery (IsBatteryLow).
  battery_charging:
    type: bool
    initial: {any_of: [true, false]}
    optional: true
    description: The battery reports that it is charging (IsBatteryCharging).
  transform_available:
    type: bool
    initial: {any_of: [true, false]}
    optional: true
    description: The TF transform the tree checks is available (TransformAvailable).
  initial_pose_received:
    type: bool
    initial: {any_of: [true, false]}
    optional: true
    description: The initial pose was sent to the localization (InitialPoseReceived).

environment:
  # The world changes without the tree: a new goal, an obstacle, the battery, odometry.
  # Each may flip between any two ticks; narrow these for your robot (a battery that only
  # drains: when: "!battery_low", set: {battery_low: true}).
  - name: goal_changes
    description: The navigator receives a new goal, or the tree has seen the last one.
    set: {goal_updated: "!goal_updated"}
    always: false
  - name: robot_moves
    description: The robot gets into, or out of, the goal's tolerance.
    set: {goal_reached: "!goal_reached"}
    always: false
  - name: obstacles_move
    description: An obstacle appears on, or leaves, the current path.
    set: {path_valid: "!path_valid"}
    always: false
  - name: odometry_changes
    description: The robot gets stuck, or free again.
    set: {robot_stuck: "!robot_stuck"}
    always: false
  - name: battery_changes
    description: The battery crosses min_battery, either way.
    set: {battery_low: "!battery_low"}
    always: false
  - name: charger_changes
    description: The robot is put on or taken off its charger.
    set: {battery_charging: "!battery_charging"}
    always: false
  - name: transform_appears
    # TransformAvailable's page: once found, it always returns SUCCESS.
    description: The transform becomes available; it then stays.
    when: "!transform_available"
    set: {transform_available: true}
    always: false
  - name: initial_pose_changes
    description: The localization gets an initial pose, or is reset.
    set: {initial_pose_received: "!initial_pose_received"}
    always: false

contracts:
  # --- planning (nav2_planner's action servers) -------------------------------------------
  ComputePathToPose:
    kind: action
    # ports: start, use_start, goal, viapoints, planner_id, server_name, server_timeout;
    # out: path, error_code_id, error_msg. No duration bound is documented.
    description: Asks the planner server for a path to the goal (no duration bound documented).
    running: {min_ticks: 0}
    outcomes: [SUCCESS, FAILURE]
  ComputePathThroughPoses:
    kind: action
    # ports: start, goals, planner_id, server_name, server_timeout; out: path, error_code_id
    description: Asks the planner server for a path through the goals (no duration bound documented).
    running: {min_ticks: 0}
    outcomes: [SUCCESS, FAILURE]
  SmoothPath:
    kind: action
    # ports: unsmoothed_path, smoother_id, max_smoothing_duration, check_for_collisions;
    # out: smoothed_path, smoothing_duration, was_completed, error_code_id. The
    # max_smoothing_duration bounds the smoother's own work, not the action's answer.
    description: Asks the smoother server to smooth a path.
    running: {min_ticks: 0}
    outcomes: [SUCCESS, FAILURE]

  # --- control and navigation (they drive the base) ---------------------------------------
  FollowPath:
    kind: action
    # ports: path, controller_id, goal_checker_id, progress_checker_id, server_name,
    # server_timeout; out: error_code_id. It runs until the goal checker is satisfied or
    # the controller gives up: tighten with your progress checker's movement_time_allowance.
    description: Asks the controller server to follow the path; drives the base (no duration bound documented).
    resources: [base]
    running: {min_ticks: 0}
    outcomes: [SUCCESS, FAILURE]
  NavigateToPose:
    kind: action
    # ports: goal, behavior_tree, server_name, server_timeout; out: error_code_id
    description: Asks a BT navigator to navigate to a pose; drives the base.
    resources: [base]
    running: {min_ticks: 0}
    outcomes: [SUCCESS, FAILURE]
  NavigateThroughPoses:
    kind: action
    # ports: goals, behavior_tree, server_name, server_timeout; out: error_code_id
    description: Asks a BT navigator to navigate through poses; drives the base.
    resources: [base]
    running: {min_ticks: 0}
    outcomes: [SUCCESS, FAILURE]

  # --- behaviors (nav2_behaviors' action servers) ----------------------------------------
  # Spin, BackUp, DriveOnHeading and AssistedTeleop fail once their time_allowance
  # (default 10 s) is exceeded: set max_ticks to time_allowance / period for your tree.
  Spin:
    kind: action
    # ports: spin_dist (1.57), time_allowance (10), is_recovery, disable_collision_checks
    description: Rotates the base in place by spin_dist; gives up after time_allowance.
    resources: [base]
    running: {min_ticks: 0}
    outcomes: [SUCCESS, FAILURE]
  BackUp:
    kind: action
    # ports: backup_dist (-0.15), backup_speed (0.025), time_allowance (10), disable_collision_checks
    description: Drives the base backwards by backup_dist; gives up after time_allowance.
    resources: [base]
    running: {min_ticks: 0}
    outcomes: [SUCCESS, FAILURE]
  DriveOnHeading:
    kind: action
    # ports: dist_to_travel (0.15), speed (0.025), time_allowance (10), disable_collision_checks
    description: Drives the base along its heading by dist_to_travel; gives up after time_allowance.
    resources: [base]
    running: {min_ticks: 0}
    outcomes: [SUCCESS, FAILURE]
  AssistedTeleop:
    kind: action
    # ports: is_recovery, time_allowance (10)
    description: Passes teleoperation commands to the base, filtered against collisions.
    resources: [base]
    running: {min_ticks: 0}
    outcomes: [SUCCESS, FAILURE]
  Wait:
    kind: action
    # ports: wait_duration (1.0 s). It waits that long, on the behavior server; at
    # --period-ms 100, wait_duration="5" is about running: {min_ticks: 49, max_ticks: 51}.
    description: Waits wait_duration seconds on the behavior server; moves nothing.
    running: {min_ticks: 0}
    outcomes: [SUCCESS, FAILURE]

  # --- cancellations (BtCancelActionNode: a cancel request to an action server) ----------
  CancelControl:
    kind: action
    description: Cancels the controller server's goals.
    running: {min_ticks: 0}
    outcomes: [SUCCESS, FAILURE]
  CancelSpin:
    kind: action
    description: Cancels the Spin behavior.
    running: {min_ticks: 0}
    outcomes: [SUCCESS, FAILURE]
  CancelBackUp:
    kind: action
    description: Cancels the BackUp behavior.
    running: {min_ticks: 0}
    outcomes: [SUCCESS, FAILURE]
  CancelDriveOnHeading:
    kind: action
    description: Cancels the DriveOnHeading behavior.
    running: {min_ticks: 0}
    outcomes: [SUCCESS, FAILURE]
  CancelWait:
    kind: action
    description: Cancels the Wait behavior.
    running: {min_ticks: 0}
    outcomes: [SUCCESS, FAILURE]
  CancelAssistedTeleop:
    kind: action
    description: Cancels the AssistedTeleop behavior.
    running: {min_ticks: 0}
    outcomes: [SUCCESS, FAILURE]

  # --- costmaps and localization (services) -------------------------------------------------
  ClearEntireCostmap:
    kind: action
    # ports: service_name (which costmap: local_costmap/clear_entirely_local_costmap, ...), server_timeout
    description: Clears a whole costmap through its service.
    resources: [$service_name]
    running: {min_ticks: 0}
    outcomes: [SUCCESS, FAILURE]
  ClearCostmapExceptRegion:
    kind: action
    # ports: service_name, reset_distance, server_timeout
    description: Clears a costmap except a square around the robot.
    resources: [$service_name]
    running: {min_ticks: 0}
    outcomes: [SUCCESS, FAILURE]
  ClearCostmapAroundRobot:
    kind: action
    # ports: service_name, reset_distance, server_timeout
    description: Clears a square of a costmap around the robot.
    resources: [$service_name]
    running: {min_ticks: 0}
    outcomes: [SUCCESS, FAILURE]
  ClearCostmapAroundPose:
    kind: action
    # ports: service_name, pose, reset_distance, server_timeout (Jazzy)
    description: Clears a square of a costmap around a pose.
    resources: [$service_name]
    running: {min_ticks: 0}
    outcomes: [SUCCESS, FAILURE]
  ReinitializeGlobalLocalization:
    kind: action
    # ports: service_name, server_timeout: AMCL's reinitialize_global_localization service
    description: Asks the localization to spread its particles over the whole map again.
    running: {min_ticks: 0}
    outcomes: [SUCCESS, FAILURE]

  # --- path and goal editing (BT-side computations) -------------------------------------------
  TruncatePath:
    kind: action
    # ports: input_path, distance (1.0); out: output_path
    description: Removes the end of a path closer than distance to the goal.
    running: {min_ticks: 0}
    outcomes: [SUCCESS, FAILURE]
  TruncatePathLocal:
    kind: action
    # ports: input_path, distance_forward (8.0), distance_backward (4.0), robot_frame,
    # transform_tolerance, pose, angular_distance_weight, max_robot_pose_search_dist; out: output_path
    description: Keeps the part of a path around the robot.
    running: {min_ticks: 0}
    outcomes: [SUCCESS, FAILURE]
  RemovePassedGoals:
    kind: action
    # ports: input_goals, radius (0.5), robot_base_frame; out: output_goals
    description: Removes the goals the robot has passed from a list of goals.
    running: {min_ticks: 0}
    outcomes: [SUCCESS, FAILURE]
  GetPoseFromPath:
    kind: action
    # ports: path, index; out: pose (Jazzy)
    description: Reads one pose of a path.
    running: {min_ticks: 0}
    outcomes: [SUCCESS, FAILURE]

  # --- selectors: SyncActionNodes (the API docs' base class), answered within their tick ---
  PlannerSelector:
    kind: action
    # ports: topic_name (planner_selector), default_planner; out: selected_planner
    description: Outputs the planner last requested on its topic, else default_planner.
    running: false
    outcomes: [SUCCESS, FAILURE]
  ControllerSelector:
    kind: action
    # ports: topic_name (controller_selector), default_controller; out: selected_controller
    description: Outputs the controller last requested on its topic, else default_controller.
    running: false
    outcomes: [SUCCESS, FAILURE]
  GoalCheckerSelector:
    kind: action
    # ports: topic_name (goal_checker_selector), default_goal_checker; out: selected_goal_checker
    description: Outputs the goal checker last requested on its topic, else default_goal_checker.
    running: false
    outcomes: [SUCCESS, FAILURE]
  SmootherSelector:
    kind: action
    # ports: topic_name (smoother_selector), default_smoother; out: selected_smoother
    description: Outputs the smoother last requested on its topic, else default_smoother.
    running: false
    outcomes: [SUCCESS, FAILURE]
  ProgressCheckerSelector:
    kind: action
    # ports: topic_name (progress_checker_selector), default_progress_checker; out: selected_progress_checker
    description: Outputs the progress checker last requested on its topic, else default_progress_checker.
    running: false
    outcomes: [SUCCESS, FAILURE]

  # --- conditions -----------------------------------------------------------------------------
  GoalUpdated:
    kind: condition
    # no ports of its own (reads the blackboard's goal/goals): SUCCESS when they changed
    description: SUCCESS when a new goal arrived.
    returns: goal_updated
  GlobalUpdatedGoal:
    kind: condition
    # registered as GlobalUpdatedGoal (class GloballyUpdatedGoalCondition); ports goal, goals
    description: SUCCESS when the goal changed anywhere in the tree since it last looked.
    returns: goal_updated
  GoalReached:
    kind: condition
    # ports: goal, robot_base_frame; tolerance: the navigator's goal_reached_tol (0.25 m)
    description: SUCCESS when the robot is within goal_reached_tol of the goal.
    returns: goal_reached
  IsPathValid:
    kind: condition
    # ports: path, server_timeout, max_cost, consider_unknown_as_obstacle
    description: SUCCESS when the path has no obstacle on it.
    returns: path_valid
  IsStuck:
    kind: condition
    description: SUCCESS when the robot is not progressing.
    returns: robot_stuck
  IsBatteryLow:
    kind: condition
    # ports: min_battery, battery_topic (/battery_status), is_voltage (false)
    description: SUCCESS when the battery is below min_battery.
    returns: battery_low
  IsBatteryCharging:
    kind: condition
    # ports: battery_topic (/battery_status)
    description: SUCCESS when the battery is charging.
    returns: battery_charging
  TransformAvailable:
    kind: condition
    # ports: child, parent; once found, SUCCESS from then on (the environment keeps it)
    description: SUCCESS when the transform between parent and child is available.
    returns: transform_available
  InitialPoseReceived:
    kind: condition
    # port: initial_pose_received (the blackboard flag {initial_pose_received})
    description: SUCCESS when the initial pose was received.
    returns: initial_pose_received
  # The next ones decide from a clock, a distance or an error code that carve does not
  # model yet: they answer SUCCESS or FAILURE freely. Tighten with your own variables.
  TimeExpired:
    kind: condition
    # port: seconds (1.0): SUCCESS each time that much time has passed
    description: SUCCESS each time `seconds` have passed.
  DistanceTraveled:
    kind: condition
    # ports: distance (1.0), global_frame, robot_base_frame
    description: SUCCESS each time the robot has travelled `distance`.
  PathExpiringTimer:
    kind: condition
    # ports: seconds (1.0), path: SUCCESS when the timer expired; it restarts on a new path
    description: SUCCESS when `seconds` have passed since the path last changed.
  ArePosesNear:
    kind: condition
    # ports: ref_pose, target_pose, tolerance, global_frame (Jazzy)
    description: SUCCESS when two poses are within tolerance of each other.
  AreErrorCodesPresent:
    kind: condition
    # ports: error_code, error_codes_to_check
    description: SUCCESS when error_code is one of error_codes_to_check.
  WouldAControllerRecoveryHelp:
    kind: condition
    # port: error_code: SUCCESS for UNKNOWN, PATIENCE_EXCEEDED, FAILED_TO_MAKE_PROGRESS, NO_VALID_CONTROL
    description: SUCCESS when the controller's error code is one a recovery may fix.
  WouldAPlannerRecoveryHelp:
    kind: condition
    # port: error_code: SUCCESS for UNKNOWN, NO_VALID_PATH, TIMEOUT
    description: SUCCESS when the planner's error code is one a recovery may fix.
  WouldASmootherRecoveryHelp:
    kind: condition
    # port: error_code
    description: SUCCESS when the smoother's error code is one a recovery may fix.
