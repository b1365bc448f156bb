"""Verifying many trees at once, as CI does: which trees, which share, which are cached.

- :mod:`carve.batch.jobs`: the (tree, properties) pairs that command-line paths name.
- :mod:`carve.batch.shard`: ``--shard K/N``, the share of the work one CI machine does.
- :mod:`carve.batch.cache`: results kept by the content of everything a verdict depends on.
"""
