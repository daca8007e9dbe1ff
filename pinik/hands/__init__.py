"""Hands and grasps: the hand model, the virtual shut chain, fingertip goals, grasp."""
