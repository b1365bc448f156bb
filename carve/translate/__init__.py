"""carve.translate"""
