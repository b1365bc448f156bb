"""carve: verify BehaviorTree.CPP trees against skill contracts, and run them."""

__version__ = "0.1.0"
