# The skills of trees/fetch_bottle.xml: a `carve skills serve` configuration
# (carve/skills/serve.py) that `carve run trees/fetch_bottle.xml` reads (next to the
# tree, <tree>.skills.yaml). With --skills local the same classes run in carve's process.
# carve run replaces "${robot}" with its robot: the robot object in-process, the
# address (host:port) of its robot service for --skills remote.
nameserver: 0                 # any free port: several runs may go on at once
blackboard:
  name: /blackboard
  ini: fetch_bottle.ini       # --blackboard replaces it
servers:
  - name: /navigation_module
    class: carve.skills.seed.skills:NavigationModule
    args: {robot: "${robot}"}
  - name: /perception_module
    class: carve.skills.seed.skills:PerceptionModule
    args: {robot: "${robot}"}
  - name: /grasping_module
    class: carve.skills.seed.skills:GraspingModule   # Grasp and Release
    args: {robot: "${robot}"}
  - name: /speech_module
    class: carve.skills.seed.skills:SpeechModule
    args: {robot: "${robot}"}
