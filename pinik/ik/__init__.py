"""Inverse kinematics: targets, target sets, settings, options, problems and solve.

The problems are the chain, the target set and the collision-checked one;
:mod:`pinik.ik.problems` makes them and runs the one solve pipeline
(:func:`~pinik.ik.problems.make_problem`, :func:`~pinik.ik.problems.run`) on
:class:`~pinik.ik.options.SolveOptions`; the closest free configuration is found here too.
"""
