// The robot services of the seed skills (carve/skills/seed/services.py) over Thrift:
// a skill server in another process reaches the robot of a run through this service.
// Units: [m] and [rad] in the map frame. No method raises for a name it does not know.

struct Pose {
  1: double x_m;
  2: double y_m;
  3: double theta_rad;
}

service RobotServices {
  void base_drive_to(1: Pose goal),
  bool base_reached(),
  void base_stop(),
  bool base_blocked(),
  Pose base_pose(),

  void arms_grasp(1: string arm, 2: string obj),
  bool arms_busy(1: string arm),
  string arms_holding(1: string arm),
  void arms_open(1: string arm),

  void perception_look_for(1: string obj),
  bool perception_searching(),
  bool perception_visible(1: string obj),
  void perception_stop(),

  void speech_ask_for_help(1: string text),
  bool speech_speaking(),
  bool speech_help_asked(),
  void speech_stop(),
}
