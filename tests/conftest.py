"""Test-wide settings: hypothesis runs derandomized so CI is reproducible."""

from hypothesis import settings

settings.register_profile("carve", derandomize=True, deadline=None, print_blob=True)
settings.load_profile("carve")
