# The seed skill servers, one per module, as a `carve skills serve` configuration.
# carve run replaces "${robot}" with its robot: the robot object for --skills local,
# the address of its robot service (host:port) for --skills remote.
nameserver: 0
servers:
  - name: /navigation_module
    class: carve.skills.seed.skills:NavigationModule
    args: {robot: "${robot}"}
  - name: /perception_module
    class: carve.skills.seed.skills:PerceptionModule
    args: {robot: "${robot}"}
  - name: /grasping_module
    class: carve.skills.seed.skills:GraspingModule
    args: {robot: "${robot}"}
  - name: /speech_module
    class: carve.skills.seed.skills:SpeechModule
    args: {robot: "${robot}"}
