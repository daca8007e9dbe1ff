"""Applications built from the library.

An arm with a hand (the rig), grasp-and-transport, grasps with the whole arm, data
sets, the demo and the kernel warm-up.
"""
