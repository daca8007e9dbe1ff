"""The search box: bounds per coordinate, and which coordinates are periodic angles."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from pinik.core.errors import InvalidArgumentError
from pinik.core.stream import Stream

_TWO_PI = 2.0 * np.pi


@dataclass(frozen=True)
class Box:
    """A search box: bounds per coordinate, and which coordinates are periodic.

    A periodic coordinate is sampled over one turn centred on ``center`` and
    compared modulo 2π. The bounds must be finite, one per coordinate, with
    ``lower <= upper``; anything else raises :class:`~pinik.InvalidArgumentError`.

    Attributes:
        lower: lower bound per coordinate.
        upper: upper bound per coordinate.
        periodic: which coordinates are angles compared modulo 2π.
        center: centre of the sampled turn of each periodic coordinate.
    """

    lower: np.ndarray
    upper: np.ndarray
    periodic: np.ndarray
    center: np.ndarray
    sample_low: np.ndarray = field(init=False, repr=False)
    sample_span: np.ndarray = field(init=False, repr=False)
    scale: np.ndarray = field(init=False, repr=False)
    wraps: bool = field(init=False, repr=False)

    def __post_init__(self) -> None:
        try:
            lower = np.asarray(self.lower, dtype=float)
            upper = np.asarray(self.upper, dtype=float)
            center = np.asarray(self.center, dtype=float)
        except (TypeError, ValueError):
            raise InvalidArgumentError("box lower, upper and center must be numbers") from None
        periodic = np.asarray(self.periodic, dtype=bool)
        shape = lower.shape
        if (
            lower.ndim != 1
            or upper.shape != shape
            or center.shape != shape
            or (periodic.shape != shape)
        ):
            raise InvalidArgumentError(
                "box lower, upper, periodic and center must be 1-D and of one length, got shapes "
                f"{lower.shape}, {upper.shape}, {periodic.shape}, {center.shape}"
            )
        # one pass over the common case (a NaN or inf anywhere makes the sum non-finite)
        if not math.isfinite(float(lower.sum() + upper.sum() + center.sum())):
            if not (np.isfinite(lower).all() and np.isfinite(upper).all()):
                raise InvalidArgumentError("box bounds contain NaN or infinite entries")
            if not np.isfinite(center).all():
                raise InvalidArgumentError("box centre contains NaN or infinite entries")
        if (lower > upper).any():
            bad = np.flatnonzero(lower > upper).tolist()
            raise InvalidArgumentError(f"box lower bound above the upper bound in rows {bad}")
        object.__setattr__(self, "lower", lower)
        object.__setattr__(self, "upper", upper)
        object.__setattr__(self, "center", center)
        object.__setattr__(self, "periodic", periodic)
        object.__setattr__(self, "sample_low", np.where(periodic, center - np.pi, lower))
        span = np.where(periodic, _TWO_PI, upper - lower)
        object.__setattr__(self, "sample_span", span)
        object.__setattr__(self, "scale", np.where(span > 0, span, 1.0))
        object.__setattr__(self, "wraps", bool(periodic.any()))

    @classmethod
    def from_array(cls, box: np.ndarray) -> Box:
        """From the (d, 4) layout of :mod:`pinik.model.chain` (lower, upper, periodic, centre)."""
        return cls(box[:, 0].copy(), box[:, 1].copy(), box[:, 2] > 0.5, box[:, 3].copy())

    @property
    def dim(self) -> int:
        """Number of coordinates."""
        return int(self.lower.shape[0])

    def sample(self, stream: Stream, n: int) -> np.ndarray:
        """N points drawn uniformly (periodic coordinates over one turn)."""
        return stream.uniform(self.sample_low, self.sample_span, n)

    def delta(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Coordinate differences b − a, periodic ones taken the short way round."""
        d = np.asarray(b, dtype=float) - np.asarray(a, dtype=float)
        if self.wraps:
            d[..., self.periodic] = np.mod(d[..., self.periodic] + np.pi, _TWO_PI) - np.pi
        return d

    def distance(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Euclidean distance with periodic coordinates compared modulo 2π."""
        return np.linalg.norm(self.delta(a, b), axis=-1)
