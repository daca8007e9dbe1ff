"""The options of a design analysis as values: :class:`DesignOptions` and :class:`PlacementOptions`.

:func:`pinik.evaluate_design` (and :func:`pinik.compare_designs`) take a
:class:`DesignOptions`, :func:`pinik.place_base` (and
:func:`pinik.analysis.placement.placement_scores`) a :class:`PlacementOptions`,
as ``options=``. Their keywords (``seed=``, ``workers=``, ``candidates=``, ...)
are a shorthand that builds the same value; a call takes one or the other, not
both. A value is checked when it is built, so a bad option is refused before
any search, and one value can be kept and reused for many calls.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any, TypeVar

from pinik.core.checks import check_count, check_flag, check_number, check_options_alone, check_seed
from pinik.ik.settings import Settings
from pinik.parallel.pool import Pool
from pinik.search.minimize import SearchOptions

__all__ = ["DesignOptions", "PlacementOptions", "from_keywords"]


@dataclass(frozen=True)
class DesignOptions:
    """How :func:`pinik.evaluate_design` searches, and where the searches run.

    Attributes:
        seed: seed of the searches (same seed, same report).
        pool: a :class:`pinik.Pool` to run the target searches and paths on.
        client: a ``dask.distributed.Client`` for the target searches (one
            :func:`pinik.solve_many` batch); paths and collision checks run on
            ``pool`` or ``workers`` here (see :func:`pinik.evaluate_design`).
        workers: processes here (see :func:`pinik.solve_many`); with a client,
            for the paths only.
        progress: show progress bars on standard error.
        tolerance: position tolerance [m] (None: the preset's).
        orientation_tolerance: orientation tolerance [rad] (None: the preset's).
        preset: settings preset or :class:`pinik.Settings` (None: ``"precise"``).

    Raises:
        InvalidArgumentError: ``seed`` is not a non-negative whole number, or
            ``progress`` is not True or False.
    """

    seed: int = 0
    pool: Pool | None = None
    client: Any = None
    workers: int | None = None
    progress: bool = False
    tolerance: float | None = None
    orientation_tolerance: float | None = None
    preset: str | Settings | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "seed", check_seed(self.seed, generator=False, none=False))
        object.__setattr__(self, "progress", check_flag(self.progress, "progress"))

    @property
    def settings(self) -> dict[str, Any]:
        """The solver-settings keywords of :func:`pinik.solve`, ``solve_many`` and ``track``."""
        return {
            "tolerance": self.tolerance,
            "orientation_tolerance": self.orientation_tolerance,
            "preset": self.preset,
        }

    @property
    def runner(self) -> dict[str, Any]:
        """Where a :func:`pinik.solve_many` batch runs: on the client if there is one."""
        if self.client is not None:
            return {"client": self.client}
        return {"pool": self.pool, "workers": self.workers}


@dataclass(frozen=True)
class PlacementOptions:
    """How :func:`pinik.place_base` searches a region, and where its batches run.

    The budget of the search is ``rounds`` × ``samples`` placements sampled plus
    at most ``local_searches`` × ``local_evaluations`` for its local searches;
    the best ``candidates`` are then evaluated in full (:attr:`design`).

    Attributes:
        seed: seed of the search and of the evaluations (same seed, same answer).
        pool: a :class:`pinik.Pool` for the scoring batches and the evaluations.
        client: a ``dask.distributed.Client``: the scoring batches and the
            evaluations' target searches run there; the evaluations' paths
            and collision checks do not (see :func:`pinik.evaluate_design`).
        workers: processes here for the scoring batches and the evaluations
            (with a client: for the evaluations' paths only).
        candidates: placements to evaluate in full and return.
        rounds: rounds of the global search.
        samples: placements sampled per round.
        local_searches: Nelder-Mead runs at most.
        local_evaluations: score evaluations per Nelder-Mead run at most.
        slack_weight: w of the score [m] (see
            :func:`pinik.analysis.placement.placement_scores`).
        search_local: local IK searches per target in the score at most.
        progress: show progress bars of the evaluations on standard error.
        preset: settings preset or :class:`pinik.Settings`.
        tolerance: position tolerance [m].
        orientation_tolerance: orientation tolerance [rad].

    Raises:
        InvalidArgumentError: a seed, count or weight out of its range, or
            ``progress`` not True or False.
    """

    seed: int = 0
    pool: Pool | None = None
    client: Any = None
    workers: int | None = None
    candidates: int = 5
    rounds: int = 4
    samples: int = 48
    local_searches: int = 12
    local_evaluations: int = 60
    slack_weight: float = 1e-3
    search_local: int = 16
    progress: bool = False
    preset: str | Settings | None = None
    tolerance: float | None = None
    orientation_tolerance: float | None = None

    def __post_init__(self) -> None:
        checked = {
            "seed": check_seed(self.seed, generator=False, none=False),
            "candidates": check_count(self.candidates, "candidates"),
            "samples": check_count(self.samples, "samples"),
            "rounds": check_count(self.rounds, "rounds"),
            "local_searches": check_count(self.local_searches, "local_searches"),
            "slack_weight": check_number(
                self.slack_weight, "slack_weight", minimum=0.0, strict=False
            ),
            "search_local": check_count(self.search_local, "search_local"),
            "local_evaluations": check_count(self.local_evaluations, "local_evaluations"),
            "progress": check_flag(self.progress, "progress"),
        }
        for name, value in checked.items():
            object.__setattr__(self, name, value)

    @property
    def design(self) -> DesignOptions:
        """The options of the full evaluation of each candidate (:func:`pinik.evaluate_design`)."""
        return DesignOptions(
            seed=self.seed,
            pool=self.pool,
            client=self.client,
            workers=self.workers,
            progress=self.progress,
            tolerance=self.tolerance,
            orientation_tolerance=self.orientation_tolerance,
            preset=self.preset,
        )

    @property
    def search(self) -> SearchOptions:
        """The options of :func:`~pinik.search.minimize.minimize` over the region.

        ``samples`` per round, ``rounds`` and ``local_searches``; minima closer
        than 0.01 are one, and the budget alone stops the search (no Bayesian rule).
        """
        return SearchOptions(
            samples_per_round=self.samples,
            max_rounds=self.rounds,
            max_local=self.local_searches,
            distinct=0.01,
            bayes=False,
        )


Options = TypeVar("Options", DesignOptions, PlacementOptions)


def from_keywords(
    kind: type[Options], options: Options | None, keywords: dict[str, Any]
) -> Options:
    """``options``, or the value of ``kind`` that a call's keywords build.

    Args:
        kind: :class:`DesignOptions` or :class:`PlacementOptions`.
        options: what the call got as ``options=`` (None: build it from ``keywords``).
        keywords: the call's keywords that are fields of ``kind``, by name.

    Raises:
        InvalidArgumentError: ``options`` is not a ``kind``, or it comes with a
            keyword that is not at its default (the call would have two values).
    """
    if options is None:
        return kind(**keywords)
    defaults = {f.name: f.default for f in fields(kind)}
    return check_options_alone(options, kind, keywords, defaults, "its keywords")
