"""The seed skills on a robot-services layer, and a kinematic robot to run them on.

- ``services``: the robot-services Protocol (base, arms, perception, speech), with units.
- ``world``: places, objects and robot parameters read from the blackboard ``.ini``.
- ``kinematic``: ``KinematicRobot``, a deterministic robot without physics.
- ``skills``: the tick servers (``GoTo``, ``FindObject``, ``Grasp``, ``Release``,
  ``AskForHelp`` glue; ``NavigationModule`` ... ``SeedSkills`` servers).
- ``observers``: ``SeedObserver``, the robot's state as the contracts' world variables.
- ``remote``: the robot services over Thrift (``serve_robot``, ``RemoteRobot``).
- ``skills.yaml``: the seed skill servers, a ``carve skills serve`` configuration.
"""
