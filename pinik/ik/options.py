"""What a solve is asked for, as values: :class:`SolveOptions` and :class:`CollisionOptions`.

:func:`pinik.solve`'s keywords are a shorthand for these: ``solve(robot, target,
max_solutions=4, world=w)`` is ``solve(robot, target, options=SolveOptions(
max_solutions=4, collision=CollisionOptions(world=w)))``. Both are frozen and
checked when made, so a bad value is refused before any search, with the same
:class:`~pinik.PinikError` as the keyword. The pipeline
(:func:`pinik.ik.problems.make_problem`, :func:`pinik.ik.problems.run`) passes one
value, not a list of names.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from pinik.core.box import Box
from pinik.core.checks import check_count, check_flag, check_number, check_seed, check_time_limit
from pinik.core.errors import InvalidArgumentError
from pinik.ik.settings import Settings, resolve_settings
from pinik.search.minimize import SearchOptions

if TYPE_CHECKING:
    from pinik.collision.model import CollisionModel
    from pinik.collision.world import World
    from pinik.model.robot import Robot

__all__ = ["CollisionOptions", "SolveOptions"]

SEARCH_SHARE = 0.85
"""Share of a ``time_limit`` given to the search; the rest is kept for packaging its answer."""

CLOSEST_SHARE = 0.95
"""Share of a ``time_limit`` after which a collision-checked solve that reached nothing
free starts no more searches for the closest free configuration."""


@dataclass(frozen=True, slots=True)
class CollisionOptions:
    """What a solve keeps clear of: the keywords ``world``, ``self_collision`` and ``clearance``.

    Attributes:
        world: static obstacles (a :class:`pinik.World`, in the frame targets are
            given in), or None.
        self_collision: check the robot against itself; None: True with a world,
            False without.
        clearance: the distance every solution keeps from obstacles and between the
            robot's own links [m] (needs a world or ``self_collision=True``).
        with_world: the world is checked (read only).
        with_self: the robot is checked against itself (read only).

    Raises:
        InvalidArgumentError: ``world`` is no :class:`pinik.World`, ``self_collision``
            no bool, ``clearance`` no finite number at least 0, or a clearance
            with nothing to keep it from.
    """

    world: World | None = None
    self_collision: bool | None = None
    clearance: float = 0.0
    with_world: bool = field(init=False, repr=False, compare=False)
    with_self: bool = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        set_field = object.__setattr__
        if self.world is None and self.self_collision is None and self.clearance == 0.0:
            set_field(self, "with_world", False)  # nothing asked: the common case, quickly
            set_field(self, "with_self", False)
            return
        from pinik.collision.world import World

        if self.world is not None and not isinstance(self.world, World):
            raise InvalidArgumentError(
                f"world must be a pinik.World, got {type(self.world).__name__}"
            )
        flag = self.self_collision
        if flag is not None:
            set_field(self, "self_collision", check_flag(flag, "self_collision"))
        clearance = check_number(self.clearance, "clearance", minimum=0.0, strict=False)
        set_field(self, "clearance", float(clearance))
        with_self = self.world is not None if self.self_collision is None else self.self_collision
        if self.world is None and not with_self and clearance:
            raise InvalidArgumentError("clearance= needs world= or self_collision=True")
        set_field(self, "with_world", self.world is not None)
        set_field(self, "with_self", bool(with_self))

    @property
    def enabled(self) -> bool:
        """Collisions are checked (against the world, the robot itself, or both)."""
        return self.with_world or self.with_self

    def model(self, robot: Robot) -> CollisionModel:
        """The collision model of ``robot`` that checks what these options ask for.

        Raises:
            NoCollisionGeometryError: ``robot`` has no collision geometry.
        """
        from pinik.collision.model import collision_model

        return collision_model(robot, self.world if self.with_world else None, self.with_self)


NO_COLLISIONS = CollisionOptions()
"""Collision options that check nothing (the default of a solve)."""


@dataclass(frozen=True, init=False)
class SolveOptions:
    """Everything :func:`pinik.solve` is asked besides the robot and the target.

    The fields are :func:`pinik.solve`'s keywords, with the same defaults and
    meanings (see there), and the collision keywords gathered in ``collision``.

    Attributes:
        all_solutions: look for every distinct solution, not only one.
        max_solutions: stop after this many distinct solutions (implies several).
        distinct: minimal joint distance between two solutions [rad] (None: the preset's).
        tolerance: position tolerance [m] (None: the preset's).
        orientation_tolerance: orientation tolerance [rad] (None: the preset's).
        preset: ``"precise"`` (default), ``"paper"`` or a :class:`~pinik.Settings`.
        seed: seed of the random search (an int, a ``numpy.random.Generator`` or None).
        time_limit: wall-clock budget of the whole call [s], or None.
        box: a :class:`pinik.core.box.Box` to search inside, or None (the whole
            joint box; checked against the robot's limits when the problem is made).
        start: configuration(s) (nq,) or (k, nq) to search from first, or None.
        collision: what solutions keep clear of (:class:`CollisionOptions`).
        method: how pose targets are solved: ``"auto"`` (the closed form where
            ``robot.kinematic_family`` has one, else the global search),
            ``"closed form"`` or ``"global search"``.
        settings: the solver settings the preset and overrides resolve to (read only).
        several: several solutions are wanted (read only).

    Raises:
        InvalidArgumentError: a flag, count, seed, time limit or preset of the wrong
            kind (the messages of :func:`pinik.solve`'s keywords).
    """

    all_solutions: bool = False
    max_solutions: int | None = None
    distinct: float | None = None
    tolerance: float | None = None
    orientation_tolerance: float | None = None
    preset: str | Settings | None = None
    seed: int | np.random.Generator | None = None
    time_limit: float | None = None
    box: Box | np.ndarray | None = None
    start: np.ndarray | None = None
    collision: CollisionOptions = NO_COLLISIONS
    method: str = "auto"
    settings: Settings = field(init=False, repr=False, compare=False)
    several: bool = field(init=False, repr=False, compare=False)

    def __init__(
        self,
        all_solutions: bool = False,
        max_solutions: int | None = None,
        distinct: float | None = None,
        tolerance: float | None = None,
        orientation_tolerance: float | None = None,
        preset: str | Settings | None = None,
        seed: int | np.random.Generator | None = None,
        time_limit: float | None = None,
        box: Box | np.ndarray | None = None,
        start: np.ndarray | None = None,
        collision: CollisionOptions = NO_COLLISIONS,
        method: str = "auto",
    ) -> None:
        # made once per solve: the fields go in at once (a frozen dataclass's own
        # __init__ sets them one by one through object.__setattr__, several times slower)
        if time_limit is not None:
            time_limit = check_time_limit(time_limit)
        if all_solutions is not False:
            all_solutions = check_flag(all_solutions, "all_solutions")
        if max_solutions is not None:
            max_solutions = check_count(max_solutions, "max_solutions")
        if seed is not None:
            seed = check_seed(seed)
        if distinct is None and tolerance is None and orientation_tolerance is None:
            settings = resolve_settings(preset)
        else:
            settings = resolve_settings(
                preset,
                distinct=distinct,
                tolerance=tolerance,
                orientation_tolerance=orientation_tolerance,
            )
        if type(collision) is not CollisionOptions:
            raise InvalidArgumentError(
                f"collision must be a pinik.CollisionOptions, got {type(collision).__name__}"
            )
        if method != "auto":
            method = check_method(method)
        several = bool(all_solutions) or (max_solutions is not None and max_solutions > 1)
        fields = self.__dict__
        fields["all_solutions"] = all_solutions
        fields["max_solutions"] = max_solutions
        fields["distinct"] = distinct
        fields["tolerance"] = tolerance
        fields["orientation_tolerance"] = orientation_tolerance
        fields["preset"] = preset
        fields["seed"] = seed
        fields["time_limit"] = time_limit
        fields["box"] = box
        fields["start"] = start
        fields["collision"] = collision
        fields["method"] = method
        fields["settings"] = settings
        fields["several"] = several

    @classmethod
    def of(
        cls,
        world: World | None = None,
        self_collision: bool | None = None,
        clearance: float = 0.0,
        **keywords,
    ) -> SolveOptions:
        """The options of :func:`pinik.solve`'s keywords.

        ``world``, ``self_collision`` and ``clearance`` are among them, as
        :func:`pinik.solve` takes them; they make the ``collision`` field.
        """
        collision = NO_COLLISIONS
        if world is not None or self_collision is not None or clearance != 0.0:
            collision = CollisionOptions(world, self_collision, clearance)
        return cls(**keywords, collision=collision)

    @property
    def first_only(self) -> bool:
        """One solution is wanted."""
        return not self.several

    @property
    def whole_search(self) -> bool:
        """One solution over the whole joint box, without a time limit or start configurations.

        The case the compiled first-solution search answers on its own.
        """
        return (
            not self.several and self.time_limit is None and self.box is None and self.start is None
        )

    @property
    def search(self) -> SearchOptions:
        """The global search's options for this mode (solutions wanted, time limit)."""
        wanted = self.max_solutions if self.several else None
        return mode_options(self.settings, not self.several, wanted, self.time_limit)

    def search_deadline(self, began: float, share: float = SEARCH_SHARE) -> float | None:
        """When the search must stop (a ``time.perf_counter()`` time), or None without a limit.

        Args:
            began: when the call began [s, ``time.perf_counter()``].
            share: the share of the time limit the search may use.
        """
        return None if self.time_limit is None else began + share * self.time_limit


AUTO = "auto"
"""``method=`` of the closed form where the chain has one, the global search elsewhere."""
CLOSED_FORM = "closed form"
"""``method`` of an answer found in closed form (and the ``method=`` that asks for one)."""
GLOBAL_SEARCH = "global search"
"""``method`` of an answer found by the global search (and the ``method=`` that asks for one)."""
ANSWERED_IN_CLOSED_FORM = "closed_form"
"""``stats.stop_reason`` of an answer found in closed form: no search ran."""
METHODS = (AUTO, CLOSED_FORM, GLOBAL_SEARCH)
"""What ``solve(method=)`` accepts: ``"auto"`` is the closed form where the chain has one."""


def check_method(method: object) -> str:
    """``method`` checked to be one of :data:`METHODS` (``"closed_form"`` means ``"closed form"``).

    Raises:
        InvalidArgumentError: another value.
    """
    spelled = method.replace("_", " ") if isinstance(method, str) else method
    if spelled not in METHODS:
        raise InvalidArgumentError(f"method must be one of {list(METHODS)}, got {method!r}")
    return str(spelled)


@functools.lru_cache(maxsize=256)
def mode_options(
    settings: Settings,
    first_only: bool,
    max_minima: int | None = None,
    time_limit: float | None = None,
) -> SearchOptions:
    """:func:`search_options` for one mode of :func:`pinik.solve` (cached)."""
    return search_options(
        settings, first_only=first_only, max_minima=max_minima, time_limit=time_limit
    )


STALL_REPEATS = 4
"""A solve's search without a success stops once its closest end point was found again this often.

Together with ``SearchOptions.stall_after`` (at least 12 local searches) and
``stall_tolerance`` (3 %), it tells a target out of reach (its local searches
keep ending at one closest minimum) from a reachable one whose solution has not
been found yet (failed end points scatter). ``scripts/bench_unreachable.py``
measures both sides: the poses found and the local searches an unreachable
target costs."""


def search_options(settings: Settings, **changes) -> SearchOptions:
    """The global search's options for a set of solver settings.

    They stop a search without a success on its converged closest minimum
    (:data:`STALL_REPEATS`), unless ``changes`` say otherwise.
    """
    stop_value = None
    if settings.stop_factor is not None:
        stop_value = settings.stop_factor * settings.tolerance
    changes.setdefault("stall_repeats", STALL_REPEATS)
    return SearchOptions(
        distinct=settings.distinct,
        samples_per_round=settings.samples_per_round,
        keep_fraction=settings.keep_fraction,
        sigma=settings.sigma,
        max_rounds=settings.max_rounds,
        max_local=settings.max_local,
        stop_value=stop_value,
        **changes,
    )
