"""carve.runtime"""
