"""Collision geometry, over Pinocchio and coal.

Shapes (grasp objects), the World of obstacles, a robot's collision model, hand
collisions and self-collision pairs. It knows a robot only through the
:class:`~pinik.collision.model.RobotGeometry` protocol.
"""
