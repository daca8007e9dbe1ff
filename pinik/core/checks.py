"""Checks of the arguments shared by the public calls (solve, track, grasp, solve_many, ...).

Each check returns the value in the form the code uses and raises
:class:`~pinik.InvalidArgumentError` (a ``ValueError``) with a message that says
what to pass instead. They are cheap: the common values (``None``, a plain
``int`` or ``float``) pass after one or two type tests, so the single-solve
hot path does not notice them. Booleans are refused where a number is meant
(``True`` is an ``int`` in Python, but ``time_limit=True`` is a mistake).
"""

from __future__ import annotations

import math
import numbers
import operator
from collections.abc import Mapping
from typing import Any, Literal, TypeVar, overload

import numpy as np

from pinik.core.errors import InvalidArgumentError

_MAX_SEED = 2**64


def _describe(value) -> str:
    return f"{value!r} ({type(value).__name__})"


@overload
def check_number(
    value, name: str, *, minimum: float = ..., strict: bool = ..., none: Literal[False] = ...
) -> float: ...
@overload
def check_number(
    value, name: str, *, minimum: float = ..., strict: bool = ..., none: bool
) -> float | None: ...
def check_number(
    value, name: str, *, minimum: float = 0.0, strict: bool = True, none: bool = False
) -> float | None:
    """A finite real number above ``minimum`` (or at least it, with ``strict=False``).

    Args:
        value: what was passed.
        name: the argument's name, for the message.
        minimum: the bound.
        strict: the bound itself is refused.
        none: ``None`` is allowed (and returned).
    """
    if value is None and none:
        return None
    kind = type(value)
    if kind is not float and kind is not int:
        if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
            raise InvalidArgumentError(f"{name} must be a number, got {_describe(value)}")
    number = float(value)
    if not math.isfinite(number) or number < minimum or (strict and number == minimum):
        bound = "above" if strict else "at least"
        raise InvalidArgumentError(
            f"{name} must be a finite number {bound} {minimum:g}, got {value!r}"
        )
    return number


def check_time_limit(value, name: str = "time_limit") -> float | None:
    """``None`` (no limit) or a positive, finite number of seconds."""
    if value is None:
        return None
    kind = type(value)
    if (kind is float or kind is int) and 0 < value < math.inf:
        return float(value)
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise InvalidArgumentError(
            f"{name} must be a positive number of seconds (or None), got {_describe(value)}"
        )
    if not (0 < float(value) < math.inf):
        raise InvalidArgumentError(
            f"{name} must be a positive, finite number of seconds, got {value!r}"
        )
    return float(value)


@overload
def check_count(value, name: str, *, minimum: int = ..., none: Literal[False] = ...) -> int: ...
@overload
def check_count(value, name: str, *, minimum: int = ..., none: bool) -> int | None: ...
def check_count(value, name: str, *, minimum: int = 1, none: bool = False) -> int | None:
    """A whole number at least ``minimum`` (``3.0`` passes as 3; ``"3"``, ``True``, 2.5 do not).

    Args:
        value: what was passed.
        name: the argument's name, for the message.
        minimum: the smallest value allowed.
        none: ``None`` is allowed (and returned).
    """
    if value is None and none:
        return None
    if type(value) is int:
        count = value
    elif isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise InvalidArgumentError(f"{name} must be a whole number, got {_describe(value)}")
    elif isinstance(value, numbers.Integral):
        count = operator.index(value)
    elif math.isfinite(float(value)) and float(value).is_integer():
        count = int(float(value))
    else:
        raise InvalidArgumentError(f"{name} must be a whole number, got {value!r}")
    if count < minimum:
        raise InvalidArgumentError(f"{name} must be at least {minimum}, got {value!r}")
    return count


def check_flag(value, name: str) -> bool:
    """``True`` or ``False`` (numpy booleans too), not a number or a string."""
    if value is True or value is False:
        return value
    if isinstance(value, np.bool_):
        return bool(value)
    raise InvalidArgumentError(f"{name} must be True or False, got {_describe(value)}")


def check_seed(value, *, generator: bool = True, none: bool = True):
    """A seed: a non-negative whole number below 2**64, ``None`` or a ``numpy.random.Generator``.

    Args:
        value: what was passed.
        generator: a ``numpy.random.Generator`` is allowed (returned as is).
        none: ``None`` (a seed drawn from the operating system) is allowed.

    Returns:
        The seed as a Python ``int``, or ``None`` / the generator.
    """
    if type(value) is int and 0 <= value < _MAX_SEED:
        return value
    if value is None and none:
        return None
    if generator and isinstance(value, np.random.Generator):
        return value
    allowed = (
        "a non-negative whole number"
        + (", a numpy Generator" if generator else "")
        + (" or None" if none else "")
    )
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise InvalidArgumentError(f"seed must be {allowed}, got {_describe(value)}")
    if isinstance(value, numbers.Integral):
        seed = operator.index(value)
    elif math.isfinite(float(value)) and float(value).is_integer():
        seed = int(float(value))
    else:
        raise InvalidArgumentError(f"seed must be {allowed}, got {value!r}")
    if not 0 <= seed < _MAX_SEED:
        raise InvalidArgumentError(f"seed must be {allowed} (0 ≤ seed < 2**64), got {value!r}")
    return seed


_BOX_MAGNITUDE = 1e6
"""Largest |entry| of a search box on a continuous joint [rad]: beyond it, angles lose precision."""


Options = TypeVar("Options")


def check_options_alone(
    options: object,
    kind: type[Options],
    keywords: Mapping[str, Any],
    defaults: Mapping[str, Any],
    what: str = "keywords",
) -> Options:
    """``options``, checked to be a ``kind`` that came without any of the call's other keywords.

    A call takes its options as one value (``options=``) or as keywords, not both:
    a keyword away from its default next to ``options=`` would be a second value.

    Args:
        options: what the call got as ``options=``.
        kind: the options' class (e.g. :class:`pinik.SolveOptions`).
        keywords: the call's keywords that ``options`` stands for, by name.
        defaults: those keywords' defaults, by name.
        what: how the message names the keywords.

    Raises:
        InvalidArgumentError: ``options`` is no ``kind``, or a keyword is not at its
            default (the same object, or an equal value of its type).
    """
    if not isinstance(options, kind):
        raise InvalidArgumentError(
            f"options must be a pinik.{kind.__name__}, got {type(options).__name__}"
        )
    given = [
        name
        for name, value in keywords.items()
        if not (
            value is defaults[name]
            or (type(value) is type(defaults[name]) and value == defaults[name])
        )
    ]
    if given:
        shown = ", ".join(f"{name}=" for name in given)
        raise InvalidArgumentError(
            f"pass either options= or {what}, not both: {shown} came with options=; "
            f"put them in the options (dataclasses.replace(options, {given[0]}=...))"
        )
    return options


def check_box(box, lower: np.ndarray, upper: np.ndarray, continuous: np.ndarray) -> np.ndarray:
    """A search box as the contiguous (dof, 4) array the kernels take, checked.

    Args:
        box: a (dof, 4) array (lower, upper, periodic, centre) or a
            :class:`pinik.core.box.Box`.
        lower: the robot's lower joint limits (tangent coordinates) (dof,).
        upper: the robot's upper joint limits (dof,).
        continuous: which joints are continuous (no limits) (dof,).

    Rows of bounded joints are cut at the joint limits (the answers stay inside
    them); a box that leaves nothing of a joint's range, NaN or infinite entries,
    a lower bound above the upper one, a periodic flag other than 0 or 1, a
    periodic row on a bounded joint without a full turn around its centre
    inside the limits, or entries beyond ±1e6 on a continuous joint raise
    :class:`~pinik.InvalidArgumentError`.
    """
    dof = lower.shape[0]
    if hasattr(box, "lower") and hasattr(box, "periodic") and hasattr(box, "center"):
        # a pinik.core.box.Box (or anything with its parts): its rows, checked like an array's
        if np.shape(box.lower) != (dof,):
            raise InvalidArgumentError(
                f"box has {np.size(box.lower)} coordinates; the robot has {dof}"
            )
        try:
            box = np.column_stack([box.lower, box.upper, box.periodic, box.center])
        except ValueError:
            raise InvalidArgumentError("box parts have different lengths") from None
    try:
        arr = np.array(box, dtype=float)
    except (TypeError, ValueError):
        raise InvalidArgumentError(
            f"box must be a ({dof}, 4) array (lower, upper, periodic, centre) or a "
            f"pinik.core.box.Box, got {type(box).__name__}"
        ) from None
    if arr.shape != (dof, 4):
        raise InvalidArgumentError(
            f"box must have shape ({dof}, 4): one row (lower, upper, periodic, centre) per joint, "
            f"got shape {arr.shape}"
        )
    if not np.all(np.isfinite(arr)):
        rows = np.flatnonzero(~np.isfinite(arr).all(axis=1)).tolist()
        raise InvalidArgumentError(f"box contains NaN or infinite entries (rows {rows})")
    flags = arr[:, 2]
    if not np.all((flags == 0.0) | (flags == 1.0)):
        raise InvalidArgumentError("box column 2 (periodic) must be 0 or 1")
    if np.any(arr[:, 0] > arr[:, 1]):
        rows = np.flatnonzero(arr[:, 0] > arr[:, 1]).tolist()
        raise InvalidArgumentError(f"box lower bound above the upper bound (rows {rows})")
    return _within_limits(arr, lower, upper, continuous)


def _within_limits(
    arr: np.ndarray, lower: np.ndarray, upper: np.ndarray, continuous: np.ndarray
) -> np.ndarray:
    """The checks of :func:`check_box` against the joint limits; bounded rows cut at them."""
    flags = arr[:, 2]
    if not continuous.any() and not flags.any():  # the common case: is it inside already?
        if (arr[:, 0] >= lower).all() and (arr[:, 1] <= upper).all():
            return arr
    bounded = ~continuous
    if np.any(np.abs(arr[continuous]) > _BOX_MAGNITUDE):
        raise InvalidArgumentError(
            f"box entries of continuous joints must be within ±{_BOX_MAGNITUDE:g} rad"
        )
    if bounded.any():
        lo = np.maximum(arr[:, 0], lower)
        hi = np.minimum(arr[:, 1], upper)
        empty = bounded & (lo > hi)
        if empty.any():
            rows = np.flatnonzero(empty).tolist()
            raise InvalidArgumentError(
                f"box rows {rows} lie outside the joint limits: nothing is left to search"
            )
        arr[bounded, 0] = lo[bounded]
        arr[bounded, 1] = hi[bounded]
        turn = bounded & (flags == 1.0)
        if turn.any() and np.any(
            (arr[turn, 3] - np.pi < lower[turn] - 1e-9)
            | (arr[turn, 3] + np.pi > upper[turn] + 1e-9)
        ):
            raise InvalidArgumentError(
                "a periodic box row of a bounded joint needs a full turn around its centre "
                "inside the joint limits"
            )
    return arr
