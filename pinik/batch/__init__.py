"""Many targets at once: solve_many, its array-backed results, track_many, grasp_many.

Checkpoints let a long batch resume. The work runs on :mod:`pinik.parallel`.
"""
