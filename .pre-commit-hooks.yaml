# pre-commit hooks that a robotics repository can use (see README, "carve in CI").
- id: carve-lint
  name: carve lint (BehaviorTree.CPP XML)
  entry: carve lint
  language: python
  files: \.xml$
- id: carve-verify
  name: carve verify (tree + properties given in args)
  entry: carve verify
  language: python
  pass_filenames: false
  files: \.(xml|yaml)$
