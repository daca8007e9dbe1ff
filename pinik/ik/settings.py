"""Solver settings and the named presets (``"precise"``, the default, and ``"paper"``)."""

from __future__ import annotations

from dataclasses import dataclass, fields, replace

from pinik.core.checks import check_count, check_number
from pinik.core.errors import InvalidArgumentError
from pinik.core.kinds import OrientationMetric
from pinik.search.minimize import SearchOptions

_SEARCH = SearchOptions()  # the one home of the global search's defaults


@dataclass(frozen=True)
class Settings:
    """Parameters of the objective, the local search and the global search.

    Attributes:
        tolerance: a target is reached when the position error is at most this [m].
        orientation_tolerance: ... and the orientation error (or tilt) at most this [rad].
        convergence: the local search stops once both errors are below this [m, rad];
            ``None``: at the tolerances. The paper preset reports at 20 mm but still
            converges tightly.
        alpha: weight α of the orientation term in the objective [m/rad] (paper: 0.3).
        gamma: scale γ of the repulsion from known solutions (paper: 1/3).
        distinct: u, joint distance below which two configurations are the same [rad].
        metric: orientation term of the objective: geodesic angle or Z-Y-X Euler angles.
        weight: weight of orientation rows in the local search's residual [m/rad].
        max_iterations: iterations of one local search.
        damping: initial Levenberg-Marquardt damping.
        stop_factor: with a value s, stop looking for further solutions when a round
            finds none with an objective below s·tolerance (paper: 2.5).
        max_rounds: rounds of the global search (paper: 200 iterations).
        max_local: local searches per solve before giving up.
        samples_per_round: points drawn per round; ``None``: 10·dof + 20.
        keep_fraction: fraction of the samples kept as candidate seeds.
        sigma: σ of the critical distance of the clustering.
    """

    tolerance: float = 1e-6
    orientation_tolerance: float = 1e-6
    convergence: float | None = None
    alpha: float = 0.3
    gamma: float = 1.0 / 3.0
    distinct: float = _SEARCH.distinct
    metric: OrientationMetric = OrientationMetric.GEODESIC
    weight: float = 1.0
    max_iterations: int = 20
    damping: float = 0.1
    stop_factor: float | None = None
    max_rounds: int = _SEARCH.max_rounds
    max_local: int = _SEARCH.max_local
    samples_per_round: int | None = _SEARCH.samples_per_round
    keep_fraction: float = _SEARCH.keep_fraction
    sigma: float = _SEARCH.sigma

    def __post_init__(self) -> None:
        positive = ("tolerance", "orientation_tolerance", "alpha", "distinct", "weight", "damping")
        for name in positive:
            object.__setattr__(self, name, check_number(getattr(self, name), name))
        object.__setattr__(self, "gamma", check_number(self.gamma, "gamma", strict=False))
        object.__setattr__(self, "sigma", check_number(self.sigma, "sigma"))
        for name in ("convergence", "stop_factor"):
            object.__setattr__(self, name, check_number(getattr(self, name), name, none=True))
        for name in ("max_iterations", "max_rounds", "max_local"):
            object.__setattr__(self, name, check_count(getattr(self, name), name))
        object.__setattr__(
            self,
            "samples_per_round",
            check_count(self.samples_per_round, "samples_per_round", none=True),
        )
        keep = check_number(self.keep_fraction, "keep_fraction")
        if keep > 1:
            raise InvalidArgumentError(f"keep_fraction must be in (0, 1], got {keep!r}")
        object.__setattr__(self, "keep_fraction", keep)
        if isinstance(self.metric, str):
            object.__setattr__(self, "metric", _metric(self.metric))
        elif not isinstance(self.metric, OrientationMetric):
            raise InvalidArgumentError(
                f"metric must be an OrientationMetric or its name, got {self.metric!r}"
            )

    @property
    def local_tolerances(self) -> tuple[float, float]:
        """Position and orientation thresholds at which a local search stops."""
        if self.convergence is None:
            return self.tolerance, self.orientation_tolerance
        return min(self.tolerance, self.convergence), min(
            self.orientation_tolerance, self.convergence
        )

    def with_(self, **changes) -> Settings:
        """A copy with some fields changed (unknown names raise an error)."""
        names = {f.name for f in fields(self)}
        unknown = sorted(set(changes) - names)
        if unknown:
            raise InvalidArgumentError(
                f"unknown setting(s) {unknown}; settings are: {sorted(names)}"
            )
        return replace(self, **changes)


def _metric(name: str) -> OrientationMetric:
    try:
        return OrientationMetric[name.upper()]
    except KeyError:
        choices = [m.name.lower() for m in OrientationMetric]
        raise InvalidArgumentError(
            f"unknown orientation metric {name!r}; use one of {choices}"
        ) from None


PRESETS: dict[str, Settings] = {
    "precise": Settings(),
    # the paper's experiments (§IV-A), mm converted to m: t = 20 mm, γ = 1/3,
    # α = 300 mm/rad, u = 0.2 rad, stop above 2.5·t or after 200 iterations
    "paper": Settings(
        tolerance=0.02,
        orientation_tolerance=0.02 / 0.3,
        convergence=1e-6,
        alpha=0.3,
        gamma=1.0 / 3.0,
        distinct=0.2,
        metric=OrientationMetric.EULER_ZYX,
        stop_factor=2.5,
        max_rounds=200,
    ),
}


def resolve_settings(preset: str | Settings | None = None, **overrides) -> Settings:
    """Settings from a preset name (or a Settings object) with keyword overrides."""
    if preset is None and not overrides:
        return PRESETS["precise"]  # the default, asked of every solve
    if preset is None:
        base = PRESETS["precise"]
    elif isinstance(preset, Settings):
        base = preset
    elif isinstance(preset, str) and preset in PRESETS:
        base = PRESETS[preset]
    else:
        raise InvalidArgumentError(f"unknown preset {preset!r}; presets are: {sorted(PRESETS)}")
    overrides = {k: v for k, v in overrides.items() if v is not None}
    if not overrides:
        return base
    # the key holds each value's type: True == 1 == 1.0 must not share an entry
    key = (id(base), *((name, type(value), value) for name, value in sorted(overrides.items())))
    try:
        kept = _MADE.get(key)
    except TypeError:  # an unhashable value: build without the cache
        return base.with_(**overrides)
    if kept is not None and kept[0] is base:
        return kept[1]
    made = base.with_(**overrides)
    if len(_MADE) > 256:
        _MADE.clear()
    _MADE[key] = (base, made)
    return made


_MADE: dict[tuple, tuple[Settings, Settings]] = {}
"""Settings made from a base and overrides, keyed by the base's identity (hashing a
Settings hashes all its fields): a run of solves with the same keywords shares one."""
