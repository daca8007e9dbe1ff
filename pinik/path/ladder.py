"""Paths that never jump in silence: a ladder of solutions per point, and its best continuous path.

The tunnel (:mod:`pinik.path.tunnel`) is greedy: it keeps each next
configuration near the previous one, so a branch that is blocked further on
makes it jump. The ladder (Descartes' ladder graph, searched as CppFlow searches
its seed trajectories) looks at every branch at once:

1. **Rungs.** Each point of the path gets configurations that reach it free of
   collisions, from two sources. *Anchor* points (the first, the last, every
   ``anchor_every``-th, and wherever the rungs thin out) get every distinct
   solution: the closed form's where the arm decomposes (a seven-joint arm's
   curves sampled ``distinct`` apart), else the global search's (at most
   :data:`ANCHOR_SOLUTIONS`). Every other
   rung comes from the *continuation* of a neighbour's rung: one
   Levenberg-Marquardt search from it, which follows its branch, forward along
   the path and back from the anchors' new branches until they meet known ones.
2. **Rails.** Rungs of consecutive points are joined where no joint moves more
   than ``max_step`` and the straight joint motion between them is free
   (checked lazily, best predecessor first, at ``motion_step``).
3. **The path.** Dynamic programming picks the path with the fewest breaks
   (missed points and steps without a rail), then the smallest total joint
   motion (``objective="length"``) or the smallest largest step
   (``"largest_step"``). On a redundant chain every configuration is then slid
   along its solution set towards the previous one where that keeps the path
   free and continuous (:func:`pinik.ik.local.nearest_solution`), which shortens it.

Where no continuous free path exists at the points given, the path is the one
with the fewest breaks, and :class:`PathBreak` says where each break is and why:
a point out of reach, a point reached only in collision, a joint limit, a
collision (the pair), or branches that part (a step larger than ``max_step``).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from pinik import kernels
from pinik.collision.model import collision_model
from pinik.core.box import Box
from pinik.ik.local import ChainProblem, nearest_solution
from pinik.ik.options import CollisionOptions, SolveOptions
from pinik.ik.problems import make_problem, run
from pinik.ik.result import IKResult
from pinik.ik.settings import Settings
from pinik.ik.targets import Target
from pinik.ik.targetset import SetProblem, TargetSet
from pinik.model.robot import Robot

REACHED = "reached"
"""A point's status when the path reaches it."""
OUT_OF_REACH = "out_of_reach"
"""Break reason: no configuration reaches the point."""
ONLY_IN_COLLISION = "only_in_collision"
"""Break reason: the point is reached only by configurations in collision."""
JOINT_LIMIT = "joint_limit"
"""Break reason: the branch followed so far leaves the joint limits."""
COLLISION = "collision"
"""Break reason: the branch followed so far runs into an obstacle or the robot itself."""
STEP = "step"
"""Break reason: no configuration of the point lies within ``max_step`` of the previous one."""
TIME_LIMIT = "time_limit"
"""Break reason: the time limit ended the path before the point."""

OBJECTIVES = ("length", "largest_step")
"""What the ladder's path minimises after its breaks: total joint motion, or the largest step."""

WIDTH = 24
"""The most rungs a point keeps (the continued branches first, then the most different)."""
DRIFT = 0.5
"""How far a rung's continuations step along a redundant chain's curve, in ``max_step``."""
ANCHOR_EVERY = 20
"""Every this many points is an anchor, besides the first and the last."""
ANCHOR_SOLUTIONS = 2 * WIDTH
"""The most solutions an anchor's global search looks for (where no closed form gives them)."""
BRIDGES = 3
"""The most breaks the ladder tries to bridge (:meth:`Ladder.bridged`)."""
BRIDGE = 60
"""The most points one bridge goes back."""


@dataclass(frozen=True)
class PathBreak:
    """Where a path breaks and why.

    Attributes:
        index: the point (0-based): a missed point, or the point a step into
            which exceeds ``max_step``.
        reason: :data:`OUT_OF_REACH`, :data:`ONLY_IN_COLLISION`,
            :data:`JOINT_LIMIT`, :data:`COLLISION`, :data:`STEP` or
            :data:`TIME_LIMIT`.
        detail: in words: the colliding pair, the joint at its limit, the step.
    """

    index: int
    reason: str
    detail: str = ""

    def to_dict(self) -> dict:
        """The break as a JSON-ready dictionary."""
        return {"index": self.index, "reason": self.reason, "detail": self.detail}


@dataclass
class _Point:
    """The rungs of one point: configurations (search coordinates) that reach it free."""

    theta: np.ndarray  # (m, dof)
    perr: np.ndarray  # (m,)
    oerr: np.ndarray  # (m,)
    lost: str = ""  # why a continuation was lost here: COLLISION or JOINT_LIMIT
    lost_detail: str | np.ndarray = ""  # words, or the configuration in collision
    answer: IKResult | None = None  # the global answer, where the point was solved


@dataclass(frozen=True)
class LadderPath:
    """The ladder's path before it becomes a :class:`pinik.path.tunnel.PathResult`.

    Attributes:
        theta: (n, dof) the path's configurations (search coordinates).
        reached: (n,) which points it reaches (free of collisions when checked).
        position_errors: (n,) [m].
        orientation_errors: (n,) [rad].
        statuses: each point's status (the tunnel's words).
        breaks: where the path breaks and why.
        stop_reason: ``"done"`` or ``"time_limit"``.
        ladder: each point's rungs (k, dof) (search coordinates).
    """

    theta: np.ndarray
    reached: np.ndarray
    position_errors: np.ndarray
    orientation_errors: np.ndarray
    statuses: tuple[str, ...]
    breaks: tuple[PathBreak, ...]
    stop_reason: str
    ladder: tuple[np.ndarray, ...] = ()

    @property
    def rungs(self) -> np.ndarray:
        """(n,) how many rungs each point held."""
        return np.array([len(t) for t in self.ladder])


class Ladder:
    """The ladder of one path: its rungs, rails and best path (see the module's text).

    Args:
        robot: the chain.
        targets: the path's targets: targets of the tip, or target sets (several
            frames of a tree robot at once, e.g. two hands carrying a box).
        settings: the solves' tolerances and weights.
        collision: what the configurations keep clear of.
        motion_step: the motion between rungs is checked at configurations at
            most this far apart [rad or m] (with collision checking).
        max_step: the largest joint move between consecutive points [rad or m].
        objective: one of :data:`OBJECTIVES`.
        seed: seed of the anchors' searches.
        deadline: a ``time.perf_counter()`` time the ladder stops by, or None.
        start: configurations (k, nq) the path may start from (None: the first
            point's solutions).
    """

    def __init__(
        self,
        robot: Robot,
        targets: Sequence[Target | TargetSet],
        settings: Settings,
        collision: CollisionOptions,
        motion_step: float,
        max_step: float,
        objective: str = "length",
        seed: int | None = None,
        deadline: float | None = None,
        start: np.ndarray | None = None,
    ) -> None:
        self.robot, self.targets, self.settings = robot, list(targets), settings
        self.collision, self.motion_step, self.max_step = collision, motion_step, max_step
        self.objective, self.seed, self.deadline = objective, seed, deadline
        self.start = None if start is None else np.atleast_2d(np.asarray(start, dtype=float))
        self.model = (
            collision_model(
                robot, collision.world if collision.with_world else None, collision.with_self
            )
            if collision.enabled
            else None
        )
        self.merge = settings.distinct / 4
        self.periodic = np.asarray(robot.continuous, dtype=bool)
        self.problems: dict[int, ChainProblem] = {}
        self._chain: ChainProblem | None = None
        # continuations stay inside the limits: a joint whose range spans more than a turn
        # goes on past ±π (the whole box of a solve wraps it into one turn: a 2π jump)
        self.box = Box(
            np.where(self.periodic, -np.pi, robot.lower),
            np.where(self.periodic, np.pi, robot.upper),
            self.periodic,
            np.where(self.periodic, 0.0, (robot.lower + robot.upper) / 2),
        )
        self.delta = self.box.delta
        """b − a per joint, continuous joints the short way (broadcasts)."""
        self._motions: dict[tuple, bool] = {}

    # ------------------------------------------------------------ geometry of joint space
    def expired(self) -> bool:
        """Whether the deadline has passed."""
        return self.deadline is not None and time.perf_counter() > self.deadline

    # ------------------------------------------------------------ rungs
    def problem(self, i: int) -> ChainProblem:
        """The chain problem of point ``i`` (made once)."""
        kept = self.problems.get(i)
        if kept is None:
            target = self.targets[i]
            if isinstance(target, TargetSet):
                kept = SetProblem(self.robot, target, self.settings, self.box)
            elif self._chain is None:
                kept = self._chain = ChainProblem(self.robot, target, self.settings, self.box)
            else:  # the box checked once, for the first point
                kept = self._chain.aimed_at(target)
            self.problems[i] = kept
        return kept

    def free(self, theta: np.ndarray) -> bool:
        """``theta`` keeps the clearance (always, without collision checking)."""
        if self.model is None:
            return True
        return self.model.free(self.robot.q_from_theta(theta), self.collision.clearance)

    def continued(self, i: int, theta: np.ndarray) -> _Point:
        """The configurations of point ``i`` Levenberg-Marquardt reaches from ``theta`` (m, dof).

        The ends within the tolerances, not yet merged nor checked for
        collisions (:meth:`admitted` does both). Without any end, a joint at
        its limit is kept as the reason the branches were lost, if one is.
        """
        if len(theta) == 0:
            return self.empty()
        runs = self.problem(i).local(np.ascontiguousarray(theta), False)
        assert runs.info is not None
        kept = np.flatnonzero(runs.success)
        lost, detail = "", ""
        if not kept.size:
            lost, detail = self.limit_words(runs.x, runs.success)
        return _Point(runs.x[kept], runs.info[kept, 0], runs.info[kept, 1], lost, detail)

    def empty(self) -> _Point:
        """A point without rungs."""
        dof = self.robot.dof
        return _Point(np.empty((0, dof)), np.empty(0), np.empty(0))

    def spread(self, i: int, theta: np.ndarray) -> np.ndarray:
        """The rungs ``theta`` of point ``i`` and a step either way along their curves.

        On a redundant chain (its solutions form curves) the path may then drift
        along them, :data:`DRIFT` ``· max_step`` per point; else ``theta`` alone.
        """
        problem = self.problem(i)
        if not DRIFT or not problem.curves or len(theta) == 0:
            return theta
        return np.vstack([theta, problem.neighbours_of(theta, DRIFT * self.max_step)])

    def lost_words(self, point: _Point) -> str:
        """Why a branch was lost at ``point``, in words."""
        detail = point.lost_detail
        return detail if isinstance(detail, str) else self.contact_words(detail)

    def contact_words(self, theta: np.ndarray) -> str:
        """The closest colliding pair at ``theta``, in words."""
        if self.model is None:
            return ""
        contacts = self.model.contacts(self.robot.q_from_theta(theta), self.collision.clearance)
        if not contacts:
            return ""
        c = contacts[0]
        return f"{c.first} and {c.second} ({1e3 * c.distance:.1f} mm)"

    def limit_words(self, ends: np.ndarray, success: np.ndarray) -> tuple[str, str]:
        """A joint at its limit at the end of a failed continuation, as (reason, words)."""
        robot = self.robot
        lower, upper = robot.lower, robot.upper
        for x in ends[~success]:
            at = np.flatnonzero(~self.periodic & ((x <= lower + 1e-9) | (x >= upper - 1e-9)))
            if at.size:
                j = int(at[0])
                return JOINT_LIMIT, f"joint {robot.joint_names[j]} at its limit {x[j]:.3f}"
        return "", ""

    def anchor(self, i: int) -> _Point:
        """Every distinct solution of point ``i`` (the closed form's or the search's), unchecked."""
        robot = self.robot
        # where no closed form gives the set, the search stops at ANCHOR_SOLUTIONS (a chain
        # with more joints than the target constrains has a continuum of them)
        whole = robot.kinematic_family.closed_form
        options = SolveOptions(
            all_solutions=whole,
            max_solutions=None if whole else ANCHOR_SOLUTIONS,
            preset=self.settings,
            seed=None if self.seed is None else self.seed + i,
            time_limit=None
            if self.deadline is None
            else max(self.deadline - time.perf_counter(), 1e-3),
        )
        began = time.perf_counter()
        answer = run(make_problem(robot, self.targets[i], options, began=began), options, began)
        found = answer.solutions if answer.reached else ()
        theta = np.array([robot.theta_from_q(s.q) for s in found]).reshape(-1, robot.dof)
        perr = np.array([s.position_error for s in found])
        oerr = np.array([s.orientation_error for s in found])
        return _Point(theta, perr, oerr, answer=answer)

    def joined(self, a: _Point, b: _Point) -> _Point:
        """The rungs of ``a`` and those of ``b`` not within the merge radius of one of them."""
        if len(a.theta) == 0:
            return _Point(
                b.theta,
                b.perr,
                b.oerr,
                a.lost or b.lost,
                a.lost_detail if a.lost else b.lost_detail,
                a.answer or b.answer,
            )
        keep = []
        for k in range(len(b.theta)):
            gap = np.abs(self.delta(a.theta, b.theta[k])).max(axis=1)
            if gap.min() >= self.merge:
                keep.append(k)
        return _Point(
            np.vstack([a.theta, b.theta[keep]]),
            np.concatenate([a.perr, b.perr[keep]]),
            np.concatenate([a.oerr, b.oerr[keep]]),
            a.lost or b.lost,
            a.lost_detail if a.lost else b.lost_detail,
            a.answer or b.answer,
        )

    def admitted(self, point: _Point, first: int) -> _Point:
        """At most :data:`WIDTH` rungs of ``point``'s configurations, each free of collisions.

        They are taken in order, each checked as it comes: the first ``first``
        (up to half the width: the continued branches), then the one farthest
        from those taken, and so on; one within the merge radius of a rung
        already kept is left out (a neighbour in collision does not hide a free
        one). The first in collision gives the reason a branch was lost.
        """
        m = len(point.theta)
        if m == 0:
            return point
        theta = np.ascontiguousarray(point.theta)
        order, gap = kernels.farthest_first(theta, self.periodic, min(first, WIDTH // 2))
        to_kept = np.full(m, np.inf)  # each one's distance to the rungs kept so far
        kept: list[int] = []
        lost, detail = point.lost, point.lost_detail
        for k in order.tolist():
            if len(kept) == WIDTH:
                break
            if to_kept[k] < self.merge:
                continue  # as good as a free rung kept already
            if self.free(theta[k]):
                kept.append(k)
                to_kept = np.minimum(to_kept, gap[k])
            elif lost != COLLISION:
                lost, detail = COLLISION, theta[k].copy()  # in words if it comes to a break
        idx = np.array(kept, dtype=int)
        return _Point(
            point.theta[idx], point.perr[idx], point.oerr[idx], lost, detail, point.answer
        )

    def rungs(self) -> tuple[list[_Point], str]:
        """Every point's rungs: anchors and continuations, forward then back (see the module)."""
        n = len(self.targets)
        points: list[_Point] = []
        stop = "done"
        for i in range(n):
            if self.expired():
                stop = TIME_LIMIT
                points += [self.empty() for _ in range(n - i)]
                break
            if i == 0:
                if self.start is not None:
                    here = self.continued(0, self.robot.theta_from_q(self.start))
                    if len(here.theta) == 0:
                        here = self.anchor(0)
                else:
                    here = self.anchor(0)
                points.append(self.admitted(here, 0))
                continue
            before = points[-1]
            here = self.continued(i, self.spread(i - 1, before.theta))
            carried = len(here.theta)
            anchor = i == n - 1 or i % ANCHOR_EVERY == 0 or carried < max(1, len(before.theta) // 2)
            if anchor:
                here = self.joined(here, self.anchor(i))
            points.append(self.admitted(here, carried))
        if stop == "done":
            self.back(points)
            for _ in range(BRIDGES):
                if self.expired() or not self.bridged(points):
                    break
        return points, stop

    def back(self, points: list[_Point]) -> None:
        """Continue every rung without a rail to the point before backwards, while it is new."""
        for i in range(len(points) - 1, 0, -1):
            if self.expired():
                return
            here, before = points[i], points[i - 1]
            if len(here.theta) == 0:
                continue
            if len(before.theta):
                steps = np.abs(self.delta(before.theta[:, None, :], here.theta[None, :, :])).max(-1)
                orphans = np.flatnonzero(steps.min(axis=0) > self.max_step)
            else:
                orphans = np.arange(len(here.theta))
            if orphans.size == 0:
                continue
            found = self.continued(i - 1, here.theta[orphans])
            found = self.admitted(found, len(found.theta))
            if len(found.theta):
                joined = self.joined(before, found)
                if len(joined.theta) > len(before.theta):
                    points[i - 1] = replace(
                        before, theta=joined.theta, perr=joined.perr, oerr=joined.oerr
                    )

    def costs(self, points: list[_Point], backwards: bool = False) -> list[np.ndarray]:
        """Each rung's fewest breaks from the first point (or to the last), by step alone."""
        order = range(len(points) - 1, -1, -1) if backwards else range(len(points))
        out: dict[int, np.ndarray] = {}
        prev: int | None = None
        for i in order:
            m = len(points[i].theta)
            if prev is None:
                out[i] = np.zeros(m)
            else:
                before, costs = points[prev].theta, out[prev]
                if len(before) == 0 or m == 0:
                    least = float(costs.min()) if len(costs) else 0.0
                    out[i] = np.full(m, least + 1.0)
                else:
                    d = self.delta(before[:, None, :], points[i].theta[None, :, :])
                    step = np.abs(d).max(-1)
                    ways = np.where(step <= self.max_step, costs[:, None], np.inf).min(axis=0)
                    out[i] = np.minimum(ways, costs.min() + 1.0)
            prev = i
        return [out[i] for i in range(len(points))]

    def bridged(self, points: list[_Point]) -> bool:
        """Bridge the first break of the ladder backwards, along the curves; False if none.

        Where the rungs the end reaches without a break (a branch that goes
        through) first appear without one the start reaches, they are continued
        back, a step either way along their curves at each point
        (:meth:`spread`), for up to :data:`BRIDGE` points, until they meet a
        rung the start reaches.
        """
        ahead = self.costs(points)
        if len(ahead[-1]) == 0 or ahead[-1].min() == 0:
            return False
        behind = self.costs(points, backwards=True)
        for j in range(1, len(points)):
            through = np.flatnonzero(behind[j] == 0)
            if through.size == 0 or (ahead[j][through] == 0).any():
                continue
            if len(ahead[j - 1]) == 0 or ahead[j - 1].min() > 0:
                continue
            break
        else:
            return False
        frontier = points[j].theta[through][:WIDTH]
        grown = False
        for i in range(j - 1, max(j - 1 - BRIDGE, -1), -1):
            if self.expired():
                break
            found = self.admitted(self.continued(i, self.spread(i + 1, frontier)), WIDTH)
            if len(found.theta) == 0:
                break
            before = points[i]
            joined = self.joined(before, found)
            grown |= len(joined.theta) > len(before.theta)
            points[i] = replace(before, theta=joined.theta, perr=joined.perr, oerr=joined.oerr)
            reached = ahead[i] == 0
            if reached.any():
                step = np.abs(
                    self.delta(before.theta[reached][:, None, :], found.theta[None, :, :])
                ).max(-1)
                if (step <= self.max_step).any():
                    break
            frontier = found.theta
        return grown

    # ------------------------------------------------------------ rails and the path
    def motion_free(self, i: int, a: int, b: int, ta: np.ndarray, tb: np.ndarray) -> bool:
        """The straight motion from rung a of point i (``ta``) to rung b of i + 1 is free."""
        if self.model is None:
            return True
        key = (i, a, b)
        kept = self._motions.get(key)
        if kept is None:
            kept = self._motions[key] = self._motion(ta, tb)
        return kept

    def path(self) -> LadderPath:
        """The best path through the rungs (see the module), with its breaks."""
        robot, n = self.robot, len(self.targets)
        points, stop = self.rungs()
        # a point without rungs gets one placeholder: its closest answer, marked missed
        missing: dict[int, tuple[str, str, np.ndarray, float, float]] = {}
        for i, p in enumerate(points):
            if len(p.theta) == 0:
                why = self.missed(i, p)
                if why[0] == REACHED:  # a free solution the rungs lacked: it is one
                    points[i] = _Point(
                        why[2][None],
                        np.array([why[3]]),
                        np.array([why[4]]),
                        p.lost,
                        p.lost_detail,
                        p.answer,
                    )
                else:
                    missing[i] = why
        cost: list[np.ndarray] = []  # (m, 3): breaks, length, largest step
        parent: list[np.ndarray] = []
        broke: list[np.ndarray] = []
        theta = [p.theta if i not in missing else missing[i][2][None] for i, p in enumerate(points)]
        for i in range(n):
            c, par, br = self.rails(i, theta, cost[i - 1] if i else None, missing)
            cost.append(c)
            parent.append(par)
            broke.append(br)
        last = cost[-1]
        key = last[:, 1] if self.objective == "length" else last[:, 2]
        k = int(np.lexsort((last[:, 1], key, last[:, 0]))[0])
        picked = np.empty(n, dtype=int)
        for i in range(n - 1, -1, -1):
            picked[i] = k
            k = parent[i][k]
        path = np.array([theta[i][picked[i]] for i in range(n)])
        jumps = [i for i in range(1, n) if broke[i][picked[i]]]
        blocked = {i for i in jumps if broke[i][picked[i]] == 2}
        if robot.dof > 0 and not missing:
            path = self.slid(path, jumps)
        reached = np.array([i not in missing for i in range(n)])
        perr, oerr = np.empty(n), np.empty(n)
        statuses = []
        for i in range(n):
            if i in missing:
                statuses.append(missing[i][0])
                perr[i], oerr[i] = missing[i][3], missing[i][4]
            else:
                statuses.append(REACHED)
                perr[i], oerr[i] = self.targets[i].errors(robot, robot.q_from_theta(path[i]))
        breaks = [PathBreak(i, missing[i][0], missing[i][1]) for i in sorted(missing)]
        for i in jumps:
            breaks.append(self.step_break(i, points[i], path[i - 1], path[i], i in blocked))
        breaks.sort(key=lambda b: b.index)
        if any(why[0] == TIME_LIMIT for why in missing.values()):
            stop = TIME_LIMIT
        return LadderPath(
            path,
            reached,
            perr,
            oerr,
            tuple(statuses),
            tuple(breaks),
            stop,
            tuple(p.theta for p in points),
        )

    def rails(
        self,
        i: int,
        theta: list[np.ndarray],
        prev: np.ndarray | None,
        missing: dict,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """One step of the dynamic programme: each rung of point ``i``'s best way in.

        For each rung b, the rungs a of the point before are taken in the order
        of (breaks, the objective, the length) of the path through a to b; the
        first whose step is within ``max_step`` and whose motion is free is its
        rail. A motion shorter than ``motion_step`` has no configuration between
        its ends to check; longer ones are checked lazily, in that order.

        Returns:
            (m, 3) each rung's breaks, length and largest step so far; (m,) the
            rung before it (−1 at the first point); (m,) 0 where it has a rail,
            1 where no step is within ``max_step``, 2 where those that are collide.
        """
        m = len(theta[i])
        c = np.zeros((m, 3))
        par = np.full(m, -1)
        br = np.zeros(m, dtype=np.int8)
        if i in missing:
            c[:, 0] = 1
        if prev is None:
            return c, par, br
        d = self.delta(theta[i - 1][:, None, :], theta[i][None, :, :])
        step = np.abs(d).max(-1)  # (m_before, m)
        total = prev[:, 1, None] + np.linalg.norm(d, axis=-1)
        largest = np.maximum(prev[:, 2, None], step)
        key = total if self.objective == "length" else largest
        breaks = np.broadcast_to(prev[:, 0, None], total.shape)
        order = np.lexsort((total, key, breaks), axis=0)  # each column: best first
        cols = np.arange(m)
        if i in missing or (i - 1) in missing:  # no rail to or from a missed point
            chosen, jump = order[0], np.zeros(m, dtype=np.int8)
        else:
            within = step[order, cols] <= self.max_step  # in each column's order
            first = np.argmax(within, axis=0)
            chosen = np.where(within.any(axis=0), order[first, cols], -1)
            jump = np.where(chosen < 0, 1, 0).astype(np.int8)
            unsure = np.flatnonzero(chosen >= 0)
            if self.model is not None:
                # the first rail within max_step whose motion needs checking, and the rest
                unsure = unsure[step[chosen[unsure], unsure] > self.motion_step]
            else:
                unsure = unsure[:0]
            for b in unsure.tolist():
                chosen[b], jump[b] = -1, 1
                for a in order[within[:, b], b].tolist():
                    if step[a, b] <= self.motion_step or self.motion_free(
                        i - 1, a, b, theta[i - 1][a], theta[i][b]
                    ):
                        chosen[b], jump[b] = a, 0
                        break
                    jump[b] = 2
            # no rail: the break with the best path behind it
            fallback = np.lexsort((total, breaks), axis=0)[0]
            chosen = np.where(chosen < 0, fallback, chosen)
        c[:, 0] += prev[chosen, 0] + (jump > 0)
        c[:, 1] = total[chosen, cols]
        c[:, 2] = largest[chosen, cols]
        return c, chosen, jump

    def missed(self, i: int, point: _Point) -> tuple[str, str, np.ndarray, float, float]:
        """Why point ``i`` has no rung, its closest configuration and errors.

        The reason is :data:`REACHED` where a collision-checked search finds a
        free solution after all. That search settles it: the rungs come from the solution
        set and its continuations, which may miss a free solution it finds.
        """
        robot = self.robot
        answer = point.answer
        if (answer is None or answer.reached) and self.expired():
            q = robot.neutral() if answer is None else answer.best.q
            perr, oerr = self.targets[i].errors(robot, q)
            return TIME_LIMIT, "not searched", robot.theta_from_q(q), perr, oerr
        if answer is None or answer.reached:
            left = None if self.deadline is None else self.deadline - time.perf_counter()
            options = SolveOptions(
                preset=self.settings,
                collision=self.collision,
                seed=None if self.seed is None else self.seed + i,
                time_limit=None if left is None else max(left, 1e-3),
            )
            began = time.perf_counter()
            answer = run(make_problem(robot, self.targets[i], options, began=began), options, began)
        best = answer.best
        theta = robot.theta_from_q(best.q)
        if answer.reached:
            return REACHED, "", theta, best.position_error, best.orientation_error
        reason = ONLY_IN_COLLISION if answer.status == ONLY_IN_COLLISION else OUT_OF_REACH
        if reason == ONLY_IN_COLLISION:
            words = self.lost_words(point)
        else:
            words = f"closest {1e3 * best.position_error:.1f} mm"
            words += f", {math.degrees(best.orientation_error):.2f}°"
        return reason, words, theta, best.position_error, best.orientation_error

    def step_break(
        self, i: int, point: _Point, a: np.ndarray, b: np.ndarray, blocked: bool
    ) -> PathBreak:
        """The break of the step into point ``i`` from ``a`` to ``b``: why the branch was lost.

        ``blocked``: a step within ``max_step`` was there, its motion in collision.
        """
        d = np.abs(self.delta(a, b))
        j = int(np.argmax(d))
        words = f"joint {self.robot.joint_names[j]} moves {d[j]:.3f}"
        if blocked:
            return PathBreak(i, COLLISION, f"the motion within max_step collides; {words}")
        if point.lost:
            return PathBreak(i, point.lost, f"{self.lost_words(point)}; {words}")
        return PathBreak(i, STEP, words)

    def slid(self, path: np.ndarray, jumps: list[int]) -> np.ndarray:
        """On a redundant chain, each configuration slid towards the previous one where allowed."""
        if not self.problem(0).curves:
            return path
        out = path.copy()
        jumped = set(jumps)
        for i in range(1, len(out)):
            if self.expired():
                break
            if i in jumped:
                continue
            moved = nearest_solution(self.problem(i), out[i], out[i - 1])
            if moved is out[i] or np.array_equal(moved, out[i]):
                continue
            after_ok = (
                i + 1 >= len(out) or np.abs(self.delta(moved, out[i + 1])).max() <= self.max_step
            )
            if not after_ok or not self.free(moved):
                continue
            if self.model is not None:
                before = self._motion(out[i - 1], moved)
                after = i + 1 >= len(out) or self._motion(moved, out[i + 1])
                if not (before and after):
                    continue
            out[i] = moved
        return out

    def _motion(self, ta: np.ndarray, tb: np.ndarray) -> bool:
        """The straight motion from ``ta`` to ``tb`` keeps the clearance.

        Checked at configurations at most ``motion_step`` apart, its ends excluded
        (they are rungs, checked as such).
        """
        d = self.delta(ta, tb)
        steps = int(math.ceil(float(np.abs(d).max()) / self.motion_step))
        return all(self.free(ta + d * (k / steps)) for k in range(1, steps))


_STATUS_REASONS = {
    OUT_OF_REACH: (OUT_OF_REACH, "no configuration reaches it"),
    ONLY_IN_COLLISION: (ONLY_IN_COLLISION, "reached only in collision"),
    "motion_in_collision": (COLLISION, "the motion from the previous point collides"),
    TIME_LIMIT: (TIME_LIMIT, "not searched"),
}


def path_breaks(
    robot: Robot, statuses: Sequence[str], joint_steps: np.ndarray, max_step: float
) -> tuple[PathBreak, ...]:
    """The breaks of a path: its missed points (by their status) and its steps above ``max_step``.

    Args:
        robot: the chain (for the joints' names).
        statuses: each point's status (``"reached"`` or why it was missed).
        joint_steps: (n − 1, dof) the joint motion of each step.
        max_step: the largest joint move a step may make [rad or m].
    """
    out = []
    for i, status in enumerate(statuses):
        if status != REACHED:
            reason, words = _STATUS_REASONS.get(status, (status, ""))
            out.append(PathBreak(i, reason, words))
    if len(joint_steps):
        moves = np.abs(joint_steps)
        for i in np.flatnonzero(moves.max(axis=1) > max_step).tolist():
            j = int(np.argmax(moves[i]))
            words = f"joint {robot.joint_names[j]} moves {moves[i, j]:.3f}"
            out.append(PathBreak(i + 1, STEP, words))
    return tuple(sorted(out, key=lambda b: b.index))
