"""Soilbag model: geometry, bag-link law, contact parameters and strength theory.

Plain numpy; only :mod:`bagmodel.yade_adapter` imports YADE.
"""
