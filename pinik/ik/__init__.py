"""Inverse kinematics: targets, target sets, settings, problems and solve.

The problems are the chain, the target set and the collision-checked one; the
closest free configuration is found here too.
"""
