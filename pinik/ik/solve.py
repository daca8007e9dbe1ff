"""``solve``: one, several or all inverse kinematics solutions of a target, found globally.

The target's objective is minimised over the robot's whole joint box by the
multi-level single linkage search of :mod:`pinik.search.minimize`, with
Levenberg-Marquardt local searches (:mod:`pinik.ik.local`). No start configuration
is needed or used. Every solution returned is checked again with Pinocchio's
forward kinematics; solutions are pairwise at least ``distinct`` apart (joint
distance, periodic joints modulo 2π) and sorted best first.

When no configuration meets the tolerance, the answer is still an answer:
``reached`` is False and ``best`` is the closest configuration found.

:func:`solve`'s keywords build a :class:`pinik.ik.options.SolveOptions`; the solve
is :func:`pinik.ik.problems.make_problem` and :func:`pinik.ik.problems.run` on it.
"""

from __future__ import annotations

import functools
import inspect
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from pinik.core.box import Box
from pinik.core.checks import check_box, check_options_alone
from pinik.core.errors import InvalidArgumentError
from pinik.ik.options import (
    CLOSED_FORM,
    GLOBAL_SEARCH,
    NO_COLLISIONS,
    CollisionOptions,
    SolveOptions,
)
from pinik.ik.problems import check_start, make_problem, run
from pinik.ik.result import IKResult
from pinik.ik.settings import Settings
from pinik.ik.targets import Target
from pinik.ik.targetset import TargetSet
from pinik.kernels.jit import compile_seconds
from pinik.model.robot import Robot

if TYPE_CHECKING:
    from pinik.collision.world import World

__all__ = [
    "CheckedOptions",
    "check_solve_options",
    "solve",
    "solve_option_names",
]


def counts_compile_time(solver: Callable[..., IKResult]) -> Callable[..., IKResult]:
    """``solver``, its result's ``stats.compile_time`` the seconds it spent compiling kernels."""

    @functools.wraps(solver)
    def counted(*args, **kwargs) -> IKResult:
        before = compile_seconds()
        result = solver(*args, **kwargs)
        spent = compile_seconds() - before
        if spent > 0.0:
            result = replace(result, stats=result.stats._replace(compile_time=spent))
        return result

    return counted


@counts_compile_time
def solve(
    robot: Robot,
    target: Target
    | pin.SE3
    | np.ndarray
    | tuple
    | TargetSet
    | Mapping[str, Target]
    | Sequence[Target],
    *,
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
    world: World | None = None,
    self_collision: bool | None = None,
    clearance: float = 0.0,
    method: str = "auto",
    options: SolveOptions | None = None,
) -> IKResult:
    """Find inverse kinematics solutions of ``target`` over the robot's whole joint box.

    Args:
        robot: the chain, from :func:`pinik.load_robot` (a tree with ``tips=[...]``
            for target sets).
        target: a :class:`~pinik.Target` for the tip, or a pose in any form
            (a ``pinocchio.SE3``, a 4x4 homogeneous matrix, (position, quaternion
            x y z w) or (position, 3x3 rotation); see :func:`pinik.ik.targets.as_target`);
            or a target set: a mapping ``{frame: Target}``, a list of targets
            made with ``frame=`` or :meth:`~pinik.Target.relative`, or a
            :class:`pinik.ik.targetset.TargetSet`. Every term of a set must be met;
            each solution then carries every term's errors (``target_errors``)
            and :attr:`IKResult.failed_targets` names the terms an unreachable
            set misses. Sets take every option below; with a world, both arms
            of a dual-arm robot are also checked against each other.
        all_solutions: look for every distinct solution, not only one.
        max_solutions: stop after this many distinct solutions (implies several).
        distinct: minimal joint distance between two solutions [rad] (default 0.2).
        tolerance: position tolerance [m] (default 1e-6; the paper preset: 0.02).
        orientation_tolerance: orientation tolerance [rad] (default 1e-6).
        preset: ``"precise"`` (default), ``"paper"`` or a :class:`~pinik.Settings`.
        seed: seed of the random search; the same seed gives the same result.
        time_limit: wall-clock budget [s]; the best answer so far is returned.
        box: the search box, a :class:`pinik.SearchBox` (the class
            :class:`pinik.core.box.Box`: bounds per joint coordinate), for searches
            inside part of the joint space; default the whole box. Not
            :class:`pinik.Box`, which is a grasp object (a shape). (A (dof, 4) array
            of rows (lower, upper, periodic, centre) is still accepted; it is
            deprecated.)
        start: optional configuration(s) (nq,) or (k, nq) to run local searches
            from before the global rounds: a solution near ``start`` is found
            first when one exists (useful when the robot's current configuration
            is known), and periodic joints of the answers are given the turn
            nearest the (first) start that the limits allow.
        world: static obstacles (:class:`pinik.World`, in the frame targets are
            given in). Every returned solution is then free of collisions with
            them, and with the robot itself (unless ``self_collision=False``),
            on the robot's collision geometry.
        self_collision: check the robot against itself (default: True with a
            world, False without).
        clearance: with collision checking, the distance every solution keeps
            from obstacles and between the robot's own links [m].
        method: how a pose target is solved. ``"auto"`` (default): in closed form
            where ``robot.kinematic_family`` has one (every solution, exact, in
            microseconds; a seven-joint arm's curves of solutions sampled at
            ``distinct``), else by the global search. ``"closed form"`` insists
            (and refuses a chain without one); ``"global search"`` always searches.
            The result's ``method`` says which answered.
        options: all of the above as one :class:`~pinik.SolveOptions` value
            (the collision keywords in its ``collision``); then pass no other keyword.

    Returns:
        An :class:`IKResult`. ``reached`` is False when no configuration meets the
        tolerances (free of collisions, when they are checked); ``best`` is then
        the closest configuration found (a free one, if any was met), and
        ``status`` says why.

    Raises:
        InvalidArgumentError: a keyword of the wrong kind (before any search), or
            ``options`` together with other keywords.
        NoCollisionGeometryError: collision checking on a robot without collision geometry.
    """
    began = time.perf_counter()
    if options is None:
        collision = NO_COLLISIONS
        if world is not None or self_collision is not None or clearance != 0.0:
            collision = CollisionOptions(world, self_collision, clearance)
        options = SolveOptions(
            all_solutions,
            max_solutions,
            distinct,
            tolerance,
            orientation_tolerance,
            preset,
            seed,
            time_limit,
            box,
            start,
            collision,
            method,
        )
    else:
        keywords = {name: value for name, value in locals().items() if name in _DEFAULTS}
        check_options_alone(options, SolveOptions, keywords, _DEFAULTS)
    return run(make_problem(robot, target, options, began=began), options, began)


_DEFAULTS = {
    name: parameter.default
    for name, parameter in inspect.signature(solve).parameters.items()
    if parameter.kind is inspect.Parameter.KEYWORD_ONLY and name != "options"
}
""":func:`solve`'s keywords (besides ``options``) and their defaults."""


def solve_option_names() -> tuple[str, ...]:
    """The keywords :func:`solve` takes besides the robot and the target (its options).

    ``options`` itself is not one of them: it holds them all.
    """
    return tuple(_DEFAULTS)


@dataclass(frozen=True)
class CheckedOptions:
    """Options of :func:`solve` checked once for many calls (a batch), and what they ask for.

    Attributes:
        options: the keywords, as given (each call passes them to :func:`solve`).
        settings: the solver settings they resolve to (preset and overrides).
        several: several solutions per target are wanted.
        max_solutions: the checked ``max_solutions`` (None: no cap).
        compiled: nothing but settings and solution counts (and no
            ``method="closed form"``, which refuses targets one by one): the
            compiled batch gives the same answers as a :func:`solve` per target.
        collision: what the solves keep clear of (checked).
        closed_form: pose targets are answered in closed form (the robot has one and
            ``method`` is not ``"global search"``); a compiled batch then gives
            each pose row the closed form's best answer in its chunk
            (:func:`pinik.batch.solve.exact_chunk`) and searches the rest.
    """

    options: Mapping[str, Any]
    settings: Settings
    several: bool
    max_solutions: int | None
    compiled: bool
    collision: CollisionOptions
    closed_form: bool = False


SETTINGS_OPTIONS = frozenset(
    {"all_solutions", "max_solutions", "distinct", "tolerance", "orientation_tolerance", "preset"}
)
"""The options of :func:`solve` that :class:`CheckedOptions` folds into its settings and counts."""


def check_solve_options(robot: Robot, options: Mapping[str, Any], caller: str) -> CheckedOptions:
    """Every keyword of :func:`solve` in ``options`` checked as :func:`solve` checks it.

    ``seed`` is not one of them: a batch gives every call its own.

    Raises:
        InvalidArgumentError: an unknown keyword (the message names the allowed
            ones), or a value :func:`solve` would refuse.
    """
    allowed = [name for name in solve_option_names() if name != "seed"]
    unknown = sorted(set(options) - set(allowed))
    if unknown:
        hint = " (pass seed= itself: target i uses seed + i)" if "seed" in unknown else ""
        raise InvalidArgumentError(
            f"{caller}() got unknown option(s) {unknown}{hint}; it takes every keyword of "
            f"pinik.solve: {', '.join(allowed)}"
        )
    value = SolveOptions.of(**options)
    if value.box is not None:
        check_box(value.box, robot.lower, robot.upper, robot.continuous)
    if value.start is not None:
        check_start(robot, value.start)
    family = robot.kinematic_family
    if value.method == CLOSED_FORM and not family.closed_form:
        raise InvalidArgumentError(
            f"{caller}(method='closed form') needs a chain with a closed form; this robot's "
            f"kinematic_family is {family}: use method='auto'"
        )
    collisions = ("world", "self_collision", "clearance", "method")  # none change a search
    compiled = not value.collision.enabled and all(
        name in SETTINGS_OPTIONS or name in collisions or options[name] is None for name in options
    )
    # asked for by name, the closed form refuses targets it cannot answer: solve() per target
    compiled = compiled and value.method != CLOSED_FORM
    closed_form = value.method != GLOBAL_SEARCH and family.closed_form
    return CheckedOptions(
        dict(options),
        value.settings,
        value.several,
        value.max_solutions,
        compiled,
        value.collision,
        closed_form,
    )
