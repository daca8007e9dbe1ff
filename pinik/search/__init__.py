"""The global stochastic minimiser: multi-level single linkage with local searches.

It knows nothing of robots: a problem is anything that keeps the
:class:`~pinik.search.minimize.Problem` protocol.
"""
