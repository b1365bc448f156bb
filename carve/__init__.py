"""carve: verify BehaviorTree.CPP trees against skill contracts, and run them."""

#: The release; pyproject.toml reads it, so the installed metadata says the same.
__version__ = "0.1.0"
#: The name carve is installed under: PyPI's "carve" is an unrelated project.
DISTRIBUTION = "carve-bt"
