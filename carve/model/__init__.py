"""carve.model"""
