"""The search's random numbers: a splitmix64 stream shared with the compiled kernels."""

from __future__ import annotations

import os

import numpy as np

from pinik.core.checks import check_seed
from pinik.kernels.mlsl import (
    fill_uniform,
    next_u64,
)


class Stream:
    """The search's random numbers: a splitmix64 stream, cheap to seed, shared with compiled code.

    The same seed gives the same stream on every platform. A seed is a whole
    number in [0, 2**64); ``Stream(None)`` draws one from the operating system; a
    ``numpy.random.Generator`` seeds the stream from its next number. Anything
    else (a negative number, a bool, a string) raises
    :class:`~pinik.InvalidArgumentError`.
    """

    __slots__ = ("state",)

    def __init__(self, seed: int | np.random.Generator | None = None) -> None:
        if type(seed) is int and 0 <= seed < 1 << 64:
            self.state = np.array([seed], dtype=np.uint64)
            return
        if isinstance(seed, Stream):
            self.state = seed.state
            return
        seed = check_seed(seed)
        if isinstance(seed, np.random.Generator):
            value = int(seed.integers(0, 2**63))
        elif seed is None:
            value = int.from_bytes(os.urandom(8), "little")  # what SeedSequence() reads, 30x sooner
        else:
            value = seed
        self.state = np.array([value], dtype=np.uint64)

    def uniform(self, low: np.ndarray, span: np.ndarray, n: int) -> np.ndarray:
        """N points uniform in the box ``low + [0, span)``."""
        out = np.empty((n, low.shape[0]))
        fill_uniform(self.state, low, span, out)
        return out

    def next_seed(self) -> int:
        """A seed drawn from this stream, for a sub-search of its own."""
        return int(next_u64(self.state) >> np.uint64(1))
