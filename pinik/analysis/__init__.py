"""Analysis of designs: evaluate and compare them, their reports and pages.

Base placement and reachability maps are built on the same batches.
"""
