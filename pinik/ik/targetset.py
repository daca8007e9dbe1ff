"""Target sets: several frames of one robot at once (both hands, a hand and an elbow, a hand-over).

A robot loaded with several tips (``load_robot(source, tips=[...])``) is a tree:
two arms on a torso, an arm on a mobile base. A :class:`TargetSet` gives goals
to any of its frames at once: poses, positions or upright goals in the base
frame (``Target.pose(..., frame="left_gripper")``), and relative goals, one
frame's placement in another's (:meth:`pinik.Target.relative`). The set is one
problem for the global search: one chain per frame over the robot's whole joint
vector (:meth:`pinik.Robot.frame_chain`), the sum of the terms' objectives, and
Levenberg-Marquardt on the stacked residual (:mod:`pinik.kernels.sets`). Every
term must meet the tolerances; a result reports each term's errors
(:class:`TargetError`) and, when a set is out of reach, which terms fail.
"""

from __future__ import annotations

import functools
import math
import time
import weakref
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace

import numpy as np
import pinocchio as pin

from pinik import kernels
from pinik.core.box import Box
from pinik.core.errors import FrameNotFoundError, InvalidArgumentError, InvalidTargetError
from pinik.core.stream import Stream
from pinik.ik.collisionproblem import CollisionProblem
from pinik.ik.local import ChainProblem, kernel_options, search_arguments
from pinik.ik.options import SolveOptions
from pinik.ik.result import IKResult, Solution, assemble
from pinik.ik.settings import Settings
from pinik.ik.targets import Target, as_target, is_pose_pair, rotation_part
from pinik.model.robot import Robot
from pinik.search.minimize import LocalRuns, Minimum, SearchOptions, SearchResult


@dataclass(frozen=True)
class TargetError:
    """How far one target of a set is from being met.

    Attributes:
        name: the target's label: its frame, or ``"b in a"`` for a relative target.
        position_error: [m].
        orientation_error: [rad] (geodesic angle, or tilt of an upright target).
        reached: both are within the solve's tolerances.
    """

    name: str
    position_error: float
    orientation_error: float
    reached: bool

    def to_dict(self) -> dict:
        """The errors as a JSON-ready dictionary, its keys the names of the attributes."""
        return {
            "name": self.name,
            "position_error": self.position_error,
            "orientation_error": self.orientation_error,
            "reached": self.reached,
        }


@dataclass(frozen=True, eq=False)
class TargetSet:
    """Targets for several frames of one robot, each term with its frame.

    Build one with :meth:`of` (from a mapping ``{frame: Target}`` or a list of
    targets made with ``frame=``); :func:`pinik.solve` does it for you.

    Attributes:
        targets: the terms, each with its ``frame`` set.
        frames: the frames the set reads, in the order of the search's chains.
    """

    targets: tuple[Target, ...]
    frames: tuple[str, ...]

    @classmethod
    def of(cls, robot: Robot, targets) -> TargetSet:
        """The checked set of ``targets`` for ``robot``.

        Args:
            robot: the robot (a tree from ``load_robot(..., tips=[...])``, or a chain).
            targets: a mapping ``{frame: Target or pose}`` (a pose in any form
                :func:`pinik.ik.targets.as_target` takes), a list of targets with
                ``frame=`` (a target without one is for the robot's tip), or a
                :class:`TargetSet`.

        Raises:
            InvalidTargetError: an empty set, an entry that is no target, or a
                mapping key that contradicts its target's ``frame``.
            FrameNotFoundError: a frame the robot's model does not have.
            InvalidArgumentError: a frame that no joint of the robot moves.
        """
        if isinstance(targets, TargetSet):
            return targets
        if isinstance(targets, Mapping):
            items = [_keyed(frame, t) for frame, t in targets.items()]
        elif isinstance(targets, Sequence) and not isinstance(targets, (str, bytes)):
            items = [_listed(t, i) for i, t in enumerate(targets)]
        else:
            raise InvalidTargetError(
                "a target set is a mapping {frame: Target} or a list of Target(..., frame=...), "
                f"got {type(targets).__name__}"
            )
        if not items:
            raise InvalidTargetError("the target set is empty; give at least one target")
        items = [t if t.frame is not None else t.on(robot.tip) for t in items]
        frames: list[str] = []
        for t in items:
            for name in (t.relative_to, t.frame):
                if name is not None and name not in frames:
                    _check_frame(robot, name)
                    frames.append(name)
        return cls(tuple(items), tuple(frames))

    def __len__(self) -> int:
        return len(self.targets)

    @property
    def names(self) -> tuple[str, ...]:
        """Each term's label: its frame, or ``"b in a"`` for a relative target."""
        return tuple(_label(t) for t in self.targets)

    def placements(self, robot: Robot, q: np.ndarray) -> list[pin.SE3]:
        """Each term's frame placement at ``q``, measured as the term measures it (Pinocchio FK)."""
        model, data = robot.model, robot.data
        pin.forwardKinematics(model, data, robot.check_q(q))
        at = {f: pin.updateFramePlacement(model, data, robot.frame_id(f)) for f in self.frames}
        if robot.base is not None:
            inv = robot.base_placement.inverse()
            at = {f: inv * M for f, M in at.items()}
        return [
            at[str(t.frame)]
            if t.relative_to is None
            else at[t.relative_to].inverse() * at[str(t.frame)]
            for t in self.targets
        ]

    def term_errors(self, robot: Robot, q: np.ndarray) -> list[tuple[float, float]]:
        """Each term's position [m] and orientation [rad] error at ``q`` (Pinocchio's FK)."""
        return [t.placement_errors(M) for t, M in zip(self.targets, self.placements(robot, q))]

    def target_errors(
        self, robot: Robot, q: np.ndarray, settings: Settings
    ) -> tuple[TargetError, ...]:
        """Every term's errors at ``q`` (Pinocchio's FK, independent of the search's kernels)."""
        tol_p, tol_o = settings.tolerance, settings.orientation_tolerance
        return tuple(
            TargetError(name, pe, oe, pe <= tol_p and oe <= tol_o)
            for name, (pe, oe) in zip(self.names, self.term_errors(robot, q))
        )

    def errors(self, robot: Robot, q: np.ndarray) -> tuple[float, float]:
        """The largest position [m] and orientation [rad] error over the terms at ``q``."""
        errs = self.term_errors(robot, q)
        return max(e[0] for e in errs), max(e[1] for e in errs)

    def columns(self, robot: Robot) -> list[set[int]]:
        """The degrees of freedom each term moves (a relative term: both frames')."""
        cols = {f: set(robot.frame_chain(f).columns.tolist()) for f in self.frames}
        return [
            cols[str(t.frame)] | (cols[t.relative_to] if t.relative_to is not None else set())
            for t in self.targets
        ]

    def groups(self, robot: Robot) -> list[tuple[list[int], np.ndarray]]:
        """The set split into parts that share no joint: (term indices, their degrees of freedom).

        Two arms on a fixed torso are two parts; on a moving torso, or tied by a
        relative target, one.
        """
        key = tuple((t.frame, t.relative_to) for t in self.targets)
        kept = _GROUPS.get(robot)
        if kept is None:
            kept = _GROUPS[robot] = {}
        if key not in kept:
            kept[key] = self._groups(robot)
        return kept[key]

    def _groups(self, robot: Robot) -> list[tuple[list[int], np.ndarray]]:
        parts: list[tuple[list[int], set[int]]] = []
        for i, cols in enumerate(self.columns(robot)):
            joined = [p for p in parts if p[1] & cols]
            terms, dofs = [i], set(cols)
            for p in joined:
                terms += p[0]
                dofs |= p[1]
                parts.remove(p)
            parts.append((sorted(terms), dofs))
        parts.sort(key=lambda p: p[0][0])
        return [(terms, np.array(sorted(dofs), dtype=int)) for terms, dofs in parts]

    def part(self, terms: list[int]) -> TargetSet:
        """The set of some of the terms (their frames in this set's order)."""
        kept = tuple(self.targets[i] for i in terms)
        used = {name for t in kept for name in (t.frame, t.relative_to) if name is not None}
        return TargetSet(kept, tuple(f for f in self.frames if f in used))

    def kernel(self, robot: Robot, settings: Settings, box: np.ndarray | None = None):
        """The set as the compiled searches read it (:class:`pinik.kernels.SetKernel`)."""
        return self.kernel_on(settings, [robot.frame_chain(f) for f in self.frames], box)

    def kernel_on(self, settings: Settings, chains: list, box: np.ndarray | None):
        """:meth:`kernel` on given chains (one per frame, e.g. over a subset of the joints)."""
        index = {f: i for i, f in enumerate(self.frames)}
        pairs = [
            (index[str(t.frame)], -1 if t.relative_to is None else index[t.relative_to])
            for t in self.targets
        ]
        goals = [t.goal for t in self.targets]
        return kernels.set_kernel(chains, goals, pairs, kernel_options(settings), box)

    def __repr__(self) -> str:
        return f"TargetSet({', '.join(self.names)})"


_GROUPS: weakref.WeakKeyDictionary[Robot, dict[tuple, list]] = weakref.WeakKeyDictionary()
"""Each robot's target-set parts (:meth:`TargetSet.groups`), by the sets' frames; a robot's
entry goes with the robot."""


class SetProblem(ChainProblem):
    """A robot, a target set and settings as the global search's box and function.

    The same searches as :class:`~pinik.ik.local.ChainProblem` (the compiled
    first-solution and several-solutions searches, or :func:`pinik.search.minimize.minimize`)
    on the set's compiled kernels.
    """

    def __init__(
        self, robot: Robot, targets: TargetSet, settings: Settings, box: Box | None = None
    ) -> None:
        self.robot = robot
        self.target = targets  # type: ignore[assignment]  # the set, not one target
        self.targets = targets
        self.settings = settings
        self.box_array = self._search_box(box)

    @functools.cached_property
    def kernel(self) -> kernels.SetKernel:  # type: ignore[override]
        """The set's compiled kernels (the searches read either kind; made when first read)."""
        return self.targets.kernel(self.robot, self.settings, self.box_array)

    @property
    def set_kernel(self) -> kernels.SetKernel:
        """The set's compiled kernels (:attr:`kernel`)."""
        return self.kernel

    @property
    def curves(self) -> bool:
        """False: a set's searches do not walk along curves of solutions."""
        return False

    def neighbours(self, x: np.ndarray, step: float, away: np.ndarray | None) -> np.ndarray:
        """No walks for sets (see :attr:`curves`)."""
        return np.empty((0, x.shape[0]))

    def neighbours_of(self, X: np.ndarray, step: float) -> np.ndarray:
        """No walks for sets (see :attr:`curves`)."""
        return np.empty((0, X.shape[1]))

    def beyond_reach(self) -> float:
        """−∞: a set's terms are not held to the tip's reach bound (their frames differ)."""
        return -math.inf

    @property
    def rank(self) -> int:
        """Residual rows that constrain the robot (position 3, pose 6, upright 5 per term)."""
        return int(kernels.set_rank(self.set_kernel.goal))

    def residual_and_jacobian(self, x: np.ndarray, weight: float) -> tuple[np.ndarray, np.ndarray]:
        """The stacked residual at ``x`` (orientation rows times ``weight``) and its Jacobian."""
        x = np.asarray(x, dtype=float)
        rows = self.set_kernel.rows
        e, J = np.empty(rows), np.empty((rows, x.shape[0]))
        kernels.set_residual_and_jacobian(x, tuple(self.set_kernel), weight, e, J)
        return e, J

    def measure(self, x: np.ndarray) -> LocalRuns:
        """The set's largest errors at one configuration ``x`` (as a local search's end)."""
        x = np.asarray(x, dtype=float)
        rows = self.set_kernel.rows
        e, J = np.empty(rows), np.empty((rows, x.shape[0]))
        _, perr, oerr = kernels.set_residual_and_jacobian(
            x, tuple(self.set_kernel), self.settings.weight, e, J
        )
        ok = perr <= self.settings.tolerance and oerr <= self.settings.orientation_tolerance
        f = float(self.objective(x[None], np.empty((0, x.shape[0])))[0])
        return LocalRuns(x[None].copy(), np.array([f]), np.array([ok]), np.array([[perr, oerr]]))

    # ------------------------------------------------- the steps of a solve that sets change
    def plain_answer(self, stream: Stream, options: SolveOptions, began: float) -> IKResult:
        """The compiled first-solution search of the whole set, packaged (no term errors)."""
        found = self.first_solution(stream, options.search)
        return assemble(self.robot, self.targets, self.settings, found)  # type: ignore[arg-type]

    def quick_answer(self, stream: Stream, options: SolveOptions, began: float) -> IKResult | None:
        """A set whose parts share no joint, searched part by part (:meth:`first_by_parts`).

        None for a set of one part: the general pipeline searches it whole.
        """
        groups = self.targets.groups(self.robot)
        if len(groups) < 2:
            return None
        found, measured = self.first_by_parts(options.search, stream, groups)
        if not any(m.success for m in found.minima) and found.closest is not None:
            found, measured = self.polish_closest(found), None
        return self.packaged(found, options.max_solutions, began, measured)

    def package(self, found: SearchResult, options: SolveOptions, began: float) -> IKResult:
        """The search's result, every solution carrying its terms' errors.

        When nothing was reached (and time is left) the closest configuration is
        polished first (:meth:`polish_closest`).
        """
        deadline = options.search_deadline(began)
        late = deadline is not None and time.perf_counter() > deadline
        if not any(m.success for m in found.minima) and found.closest is not None and not late:
            found = self.polish_closest(found)
        return self.packaged(found, options.max_solutions, began)

    def measured(self, result: IKResult, began: float) -> IKResult:
        """``result`` with every solution's (and the best's) term errors measured with Pinocchio."""
        solutions = tuple(self.with_errors(s) for s in result.solutions)
        best = solutions[0] if result.reached else self.with_errors(result.best)
        stats = result.stats._replace(elapsed=time.perf_counter() - began)
        return replace(result, best=best, solutions=solutions, stats=stats)

    def with_errors(self, solution: Solution) -> Solution:
        """``solution`` with its terms' errors (Pinocchio's FK); reached only if every term is."""
        errors = self.targets.target_errors(self.robot, solution.q, self.settings)
        reached = solution.reached and all(e.reached for e in errors)
        return replace(solution, target_errors=errors, reached=reached)

    def packaged(
        self,
        found: SearchResult,
        max_solutions: int | None,
        began: float,
        measured: list | None = None,
    ) -> IKResult:
        """The search's result as an IKResult whose solutions carry every term's errors.

        The errors are measured with Pinocchio, or, with ``measured`` (each term's
        errors at the one solution, as its part's compiled chain measured them at the
        end of its local search), taken from there.
        """
        tset, settings = self.targets, self.settings
        result = assemble(self.robot, tset, settings, found, max_solutions)  # type: ignore[arg-type]
        if measured is None or len(result.solutions) != 1:
            return self.measured(result, began)
        tol_p, tol_o = settings.tolerance, settings.orientation_tolerance
        errors = tuple(
            TargetError(name, pe, oe, pe <= tol_p and oe <= tol_o)
            for name, (pe, oe) in zip(tset.names, measured)
        )
        solution = replace(result.best, target_errors=errors)
        stats = result.stats._replace(elapsed=time.perf_counter() - began)
        return replace(result, best=solution, solutions=(solution,), stats=stats)

    def first_by_parts(
        self, options: SearchOptions, stream: Stream, groups: list
    ) -> tuple[SearchResult, list | None]:
        """The first solution of a set whose parts share no joint: each part on its own joints.

        Two arms on a fixed torso are two searches of 7 joints rather than one of 14:
        each part's search and local searches run over its own degrees of freedom
        only (the same compiled search, on the part's chains). The joints no term
        moves keep their neutral values. The answer is reached when every part is.
        Also returns each term's (position, orientation) errors when every part is
        one term (the chain's measure at the end of its local search), else None.
        """
        robot = self.robot
        parts = _Parts(robot.theta_from_q(robot.neutral()), len(self.targets.targets))
        began = time.perf_counter()
        for terms, cols in groups:
            box, template = part_kernel(robot, self.targets.part(terms), cols, self.settings)
            goals = [self.targets.targets[i].goal for i in terms]
            single = isinstance(template, kernels.Kernel)  # one term on one frame: a chain's
            k = template._replace(goal=np.array(goals[0] if single else goals, dtype=float))
            search = search_arguments(box, options)
            got = kernels.first_solution(k, search, stream.state, np.empty((0, box.dim)))
            parts.add(terms, cols, got, search.samples_per_round)
        return parts.result(time.perf_counter() - began)

    def polish_closest(self, found: SearchResult) -> SearchResult:
        """The search's result with its closest end point refined by a longer local search.

        When one term is out of reach its residual dominates the stacked residual
        and the local searches end before the other terms are met; a longer search
        from the closest end point meets them, so that the closest configuration
        misses only what cannot be met.
        """
        longer = self.settings.with_(
            max_iterations=POLISH_ITERATIONS * self.settings.max_iterations
        )
        box = None if self.box_array is None else self.box
        problem = SetProblem(self.robot, self.targets, longer, box)
        closest = found.closest
        assert closest is not None
        runs = problem.local(np.asarray(closest.x, dtype=float)[None], True)
        if not runs.f[0] < closest.f:
            return found
        info = None if runs.info is None else runs.info[0]
        better = Minimum(runs.x[0], float(runs.f[0]), bool(runs.success[0]), info=info)
        minima = [better] if better.success else list(found.minima)
        return SearchResult(
            minima,
            found.rounds,
            found.samples,
            found.local_searches + 1,
            found.successes + int(better.success),
            found.stop_reason,
            found.elapsed,
            better,
        )


class SetCollisionProblem(CollisionProblem, SetProblem):
    """A target set whose solutions must be free of collisions.

    :class:`~pinik.ik.collisionproblem.CollisionProblem`'s checks and repairs on the set's
    problem: every end point that meets the set is checked against the world and
    the robot itself (both arms of a dual-arm robot against each other), and one
    in collision slides along the set's solutions to a free one when the robot
    has joints to spare.
    """


POLISH_ITERATIONS = 20
"""An unreachable set's closest configuration gets this many times the local search's iterations."""


class _Parts:
    """The answers of a set's parts as :meth:`SetProblem.first_by_parts` gathers them."""

    def __init__(self, x: np.ndarray, terms: int) -> None:
        self.x = x
        self.f, self.ok, self.pe, self.oe = 0.0, True, 0.0, 0.0
        self.rounds = self.samples = self.local = self.successes = 0
        self.measured: list | None = [None] * terms

    def add(self, terms: list[int], cols: np.ndarray, got, samples_per_round: int) -> None:
        """One part's compiled first-solution search ``got``, over the joints ``cols``."""
        self.rounds += got.rounds
        self.samples += got.rounds * samples_per_round
        self.local += got.local_searches
        self.successes += got.successes
        if got.x is None:  # no local search ran: this part stays where it was
            self.ok = False
            return
        self.x[cols] = got.x
        self.f += got.f
        self.ok = self.ok and got.found and got.success
        self.pe, self.oe = max(self.pe, got.position_error), max(self.oe, got.orientation_error)
        if self.measured is not None and len(terms) == 1:
            self.measured[terms[0]] = (got.position_error, got.orientation_error)
        else:
            self.measured = None

    def result(self, elapsed: float) -> tuple[SearchResult, list | None]:
        """The whole set's search result, and each term's errors (see ``first_by_parts``)."""
        ok, local = self.ok, self.local
        best = Minimum(self.x, self.f, ok, info=np.array([self.pe, self.oe]))
        stop = "first_solution" if ok else ("max_local" if local else "max_rounds")
        found = SearchResult(
            [best] if ok else [],
            self.rounds,
            self.samples,
            local,
            self.successes,
            stop,
            elapsed,
            best,
        )
        return found, (self.measured if ok else None)


_PARTS: dict[tuple, tuple[Robot, Box, object]] = {}


def part_kernel(robot: Robot, part: TargetSet, cols: np.ndarray, settings: Settings):
    """The search box of a part's joints and its kernel (with the goals of the first call).

    A part of one target on one frame gets a chain's kernel (:class:`pinik.kernels.Kernel`),
    the same search as a single solve; a larger part, a set's.

    Kept per robot, frames, joints, target kinds and settings: a run of solves of
    the same kind of set builds its chains once; only the goals change.
    """
    kinds = tuple((t.kind, t.frame, t.relative_to) for t in part.targets)
    key = (id(robot), kinds, tuple(cols.tolist()), settings)
    kept = _PARTS.get(key)
    if kept is not None and kept[0] is robot:
        return kept[1], kept[2]
    full = robot.box
    box = Box(full.lower[cols], full.upper[cols], full.periodic[cols], full.center[cols])
    chains = [robot.frame_chain(name).on_columns(cols, box) for name in part.frames]
    if len(part.targets) == 1 and part.targets[0].relative_to is None:
        # one frame, one target: the chain's own kernels, as a single solve runs them
        template = kernels.kernel(chains[0], part.targets[0].goal, kernel_options(settings))
    else:
        template = part.kernel_on(settings, chains, chains[0].box)
    if len(_PARTS) > 64:
        _PARTS.clear()
    _PARTS[key] = (robot, box, template)
    return box, template


def is_target_set(robot: Robot, target) -> bool:
    """``target`` asks for a set: a mapping, a list, a TargetSet, or a target on another frame."""
    if isinstance(target, (TargetSet, Mapping)):
        return True
    if isinstance(target, (list, tuple)):
        return not is_pose_pair(target)  # (position, rotation) is one pose, not a set
    if isinstance(target, Target):
        return target.relative_to is not None or target.frame not in (None, robot.tip)
    return False


def _keyed(frame, target) -> Target:
    if not isinstance(frame, str):
        raise InvalidTargetError(f"a target set's keys are frame names, got {frame!r:.80}")
    if isinstance(target, Target) and target.frame is not None and target.frame != frame:
        raise InvalidTargetError(
            f"the target under key {frame!r} is for frame {target.frame!r}; use one name"
        )
    try:
        return as_target(target, frame=frame)
    except InvalidTargetError as exc:
        raise type(exc)(f"the target for {frame!r}: {exc}") from None


def _listed(target, i: int) -> Target:
    try:
        return as_target(target)
    except InvalidTargetError as exc:
        raise type(exc)(f"entry {i} of the target set: {exc}") from None


def _check_frame(robot: Robot, name: str) -> None:
    try:
        robot.frame_chain(name)
    except FrameNotFoundError:
        raise
    except ValueError:
        raise InvalidArgumentError(
            f"no joint of {robot.name} moves frame {name!r}; load the robot with that frame "
            f"among its tips (tips=[...]) so its joints are kept"
        ) from None


def _label(t: Target) -> str:
    assert t.frame is not None
    return t.frame if t.relative_to is None else f"{t.frame} in {t.relative_to}"


def read_target_set(path) -> list[Target]:
    """The targets of a JSON file (``pinik solve --targets FILE``).

    The file holds a list of entries, ``{"targets": [...]}``, or a mapping
    ``{frame: entry}``. An entry has ``"frame"`` (in a list), ``"position"``
    [m], and optionally an orientation (``"rotation"`` 3x3, ``"rpy"`` [rad] or
    ``"quaternion"`` x, y, z, w: a pose target), ``"upright": true`` or
    ``"axis"`` (an upright target; ``"body_axis"`` default z), and
    ``"relative_to"`` (a relative target: the placement of ``frame`` in that
    frame's, position or pose).

    Raises:
        InvalidArgumentError: the file cannot be read or is not JSON.
        InvalidTargetError: an entry is malformed (the message names it).
    """
    import json
    from pathlib import Path

    try:
        data = json.loads(Path(path).read_text())
    except OSError as exc:
        raise InvalidArgumentError(f"cannot read targets file {path}: {exc.strerror}") from None
    except ValueError as exc:
        raise InvalidArgumentError(f"targets file {path} is not JSON: {exc}") from None
    if isinstance(data, dict) and "targets" in data:
        data = data["targets"]
    if isinstance(data, dict):
        entries = [
            dict(entry, frame=frame) if isinstance(entry, dict) else entry
            for frame, entry in data.items()
        ]
    elif isinstance(data, list):
        entries = data
    else:
        raise InvalidTargetError(f"{path}: expected a list of targets or a mapping of frames")
    return [_entry_target(entry, i, path) for i, entry in enumerate(entries)]


_ENTRY_KEYS = {
    "frame",
    "relative_to",
    "position",
    "rotation",
    "rpy",
    "quaternion",
    "upright",
    "axis",
    "body_axis",
}


def _entry_target(entry, i: int, path) -> Target:
    where = f"{path}: target {i}"
    if not isinstance(entry, dict):
        raise InvalidTargetError(f"{where} must be an object with frame and position")
    unknown = sorted(set(entry) - _ENTRY_KEYS)
    if unknown:
        known = sorted(_ENTRY_KEYS)
        raise InvalidTargetError(f"{where} has unknown keys {unknown}; known: {known}")
    frame = entry.get("frame")
    if not isinstance(frame, str):
        raise InvalidTargetError(f'{where} needs a "frame" (a frame name)')
    if "position" not in entry:
        raise InvalidTargetError(f'{where} needs a "position" [m]')
    given = [k for k in ("rotation", "rpy", "quaternion") if k in entry]
    if len(given) > 1:
        raise InvalidTargetError(f"{where} gives {given}; give one orientation")
    try:
        rotation = entry_rotation(entry)
        relative = entry.get("relative_to")
        if relative is not None:
            pose = entry["position"] if rotation is None else (entry["position"], rotation)
            return Target.relative(relative, frame, pose)
        if rotation is not None:
            return Target.pose(entry["position"], rotation, frame=frame)
        if entry.get("upright") or "axis" in entry:
            return Target.upright(
                entry["position"],
                entry.get("axis", (0.0, 0.0, 1.0)),
                entry.get("body_axis", (0.0, 0.0, 1.0)),
                frame=frame,
            )
        return Target.position(entry["position"], frame=frame)
    except InvalidTargetError as exc:
        raise InvalidTargetError(f"{where}: {exc}") from None
    except (TypeError, ValueError) as exc:
        raise InvalidTargetError(f"{where}: {exc}") from None


def entry_rotation(entry: Mapping) -> np.ndarray | None:
    """The orientation of a file entry as a 3x3 matrix, or None when it gives none.

    ``"rotation"`` is a 3x3 matrix (checked by the target), ``"rpy"`` roll, pitch,
    yaw [rad], ``"quaternion"`` x, y, z, w (normalised). The target-set files and
    the pose files of ``pinik track --poses`` read orientations with it.

    Raises:
        InvalidTargetError: the quaternion is zero or not four numbers.
        ValueError, TypeError: the numbers cannot be read (wrong count, not numbers).
    """
    if "rotation" in entry:
        return np.asarray(entry["rotation"], dtype=float)
    if "rpy" in entry:
        return pin.rpy.rpyToMatrix(np.asarray(entry["rpy"], dtype=float))
    if "quaternion" in entry:
        if len(entry["quaternion"]) != 4:
            raise InvalidTargetError("a quaternion has four numbers: x, y, z, w")
        return rotation_part(entry["quaternion"])
    return None
