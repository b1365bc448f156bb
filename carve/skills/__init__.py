"""carve.skills"""
