"""``carve init``: starter contracts and properties for a tree, checkable at once.

:func:`~carve.init.writer.write_starter` writes, for one BehaviorTree.CPP file, a
contracts file (the Nav2 node library for the Nav2 leaves it uses, a permissive contract
for every other leaf, types for the blackboard entries carve cannot infer) and a
properties file that ``carve verify`` decides without an edit. Both carry comments that
say what to tighten.
"""

from carve.init.writer import StarterFiles, write_starter

__all__ = ["StarterFiles", "write_starter"]
