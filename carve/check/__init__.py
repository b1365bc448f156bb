"""carve.check"""
