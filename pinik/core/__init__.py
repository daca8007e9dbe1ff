"""The ground floor: what every layer above may use.

Errors, argument checks, the search box, the random stream, target kinds,
progress, output paths, shipped resources and text tables. It imports nothing of
pinik but the kernels.
"""
