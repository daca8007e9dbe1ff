"""The robot model: Robot, its loading, chain reduction, mimic joints, generated URDFs.

A Robot is a Pinocchio model with its tips and joint box, loaded from URDF,
MJCF, xacro or a pinocchio.Model.
"""
