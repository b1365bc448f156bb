# pre-commit hooks that a robotics repository can use (see docs/ci.md).
# carve lint --only-bt skips, with a note, every XML file that is not a BehaviorTree.CPP
# file (its document element is not <root>: a ROS package.xml, a URDF, a launch file), so
# the hook can take every .xml of a ROS workspace.
- id: carve-lint
  name: carve lint (BehaviorTree.CPP XML)
  entry: carve lint --only-bt
  language: python
  files: \.xml$
- id: carve-verify
  name: carve verify (tree + properties given in args)
  entry: carve verify
  language: python
  pass_filenames: false
  files: \.(xml|yaml)$
