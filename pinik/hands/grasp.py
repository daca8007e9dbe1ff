"""``grasp``: hand postures for fingertip goals by the virtual shut grasp (paper §III-C).

1. The virtual shut chain (:mod:`pinik.hands.virtual`) is solved with the global
   search of :func:`pinik.solve`: the virtual fingertip on the mean of the finger
   goals, the orientation stick parallel to the aim stick. This gives the thumb
   joints, the palm joints and the wrist placement. Several distinct solutions
   are kept as candidates.
2. For each candidate, every real finger is solved on its own (its own joints,
   in the frame it hangs from), again globally, with several solutions each; the
   combination is chosen finger by finger to avoid collisions with the palm, the
   other digits and the object.
3. A short joint-space polish moves all digits and the wrist together
   (Levenberg-Marquardt on all fingertip residuals with Pinocchio's Jacobians),
   so the tips land on their goals even where the mean finger was only an
   approximation of the real ones. A polish that would create a collision is cut
   back to the largest collision-free part of its step.
4. Where the mean finger is a poor model of the goals and no candidate reaches
   them all, the fingers and the polish are restarted from wrist placements
   near the best one found; if that fails too, a global search over all joints
   and the wrist at once (:func:`search_whole_hand`, the slow general way) gets a
   short budget.

Goals that cannot all be reached give ``reached=False`` and the closest
collision-free posture found.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from pinik.collision.hand import CollisionReport, Proximity
from pinik.collision.shapes import Shape
from pinik.core.box import Box
from pinik.core.checks import check_count, check_number, check_seed, check_time_limit
from pinik.core.errors import InvalidArgumentError, InvalidTargetError, PinikError
from pinik.core.stream import Stream
from pinik.hands.hand import Hand
from pinik.hands.virtual import VirtualChain, aim_direction, virtual_chain
from pinik.ik.result import IKResult, Solution
from pinik.ik.settings import PRESETS
from pinik.ik.solve import solve
from pinik.ik.targets import Target
from pinik.model.frames import find_frame
from pinik.model.robot import Robot
from pinik.search.minimize import LocalRuns, SearchOptions, SearchResult, minimize


@dataclass(frozen=True)
class VirtualGrasp:
    """The virtual shut chain's part of a grasp (for display and analysis)."""

    chain: VirtualChain
    theta: np.ndarray
    target: Target
    result: IKResult
    thumb_goal: np.ndarray
    aim: np.ndarray


@dataclass(frozen=True)
class GraspStats:
    """What the stages of a grasp did.

    Attributes:
        candidates: virtual-chain solutions the fingers were solved from.
        restarts: restarts from wrist placements near the best posture.
        fallback_searches: whole-hand searches of the fallback.
        polishes: joint-space polishes run (the whole-hand searches' included).
        cut_backs: polishes that collided and were cut back to the collision-free
            part of their step.
        rejected: wrist placements (virtual-chain candidates and restarts) the
            caller's ``wrist_ok`` turned down before the fingers were solved there.
    """

    candidates: int = 0
    restarts: int = 0
    fallback_searches: int = 0
    polishes: int = 0
    cut_backs: int = 0
    rejected: int = 0


@dataclass(frozen=True)
class GraspResult:
    """A hand posture for a grasp.

    Attributes:
        q: the hand configuration (in ``hand.model``).
        wrist: placement of the hand's root in the world; fingertip = ``wrist * FK(q)``.
        fingertip_errors: distance of each tip from its goal [m], thumb first.
        reached: every tip within the tolerance.
        collision_free: no finger–finger, finger–palm or hand–object overlap.
        collisions: the overlapping pairs, if any.
        goals: the goals, thumb first (tips × 3).
        tips: the tip frame names, thumb first.
        virtual: the solved virtual shut chain.
        elapsed: wall-clock time [s].
        stats: what the stages did (candidates tried, restarts, polishes, cut-backs).
        wrists_rejected: ``wrist_ok`` turned down every wrist placement of the
            virtual shut chain: the fingers were not solved (``q`` and ``wrist``
            are the first candidate's, ``reached`` is False).
        fingers_q: the posture of the kept answer after the real fingers were
            solved and before the polish (in ``hand.model``; None where the answer
            came from the whole-hand search, or the fingers were not solved).
        fingers_wrist: the wrist placement that goes with ``fingers_q``.
    """

    q: np.ndarray
    wrist: pin.SE3
    fingertip_errors: np.ndarray
    reached: bool
    collision_free: bool
    collisions: tuple = ()
    goals: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    tips: tuple[str, ...] = ()
    virtual: VirtualGrasp | None = field(default=None, repr=False)
    elapsed: float = 0.0
    stats: GraspStats = field(default_factory=GraspStats)
    wrists_rejected: bool = False
    fingers_q: np.ndarray | None = field(default=None, repr=False)
    fingers_wrist: pin.SE3 | None = field(default=None, repr=False)

    @property
    def max_error(self) -> float:
        """The largest fingertip error [m]."""
        return float(np.max(self.fingertip_errors))

    def to_dict(self) -> dict:
        """The grasp as a JSON-ready dictionary."""
        return {
            "q": self.q.tolist(),
            "wrist": {
                "position": self.wrist.translation.tolist(),
                "rotation": self.wrist.rotation.tolist(),
            },
            "fingertip_errors": dict(zip(self.tips, map(float, self.fingertip_errors))),
            "reached": self.reached,
            "collision_free": self.collision_free,
            "collisions": [list(c) for c in self.collisions],
            "elapsed": self.elapsed,
            "wrists_rejected": self.wrists_rejected,
        }


def _goal_array(value, name: str, rows: int | None = None) -> np.ndarray:
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidTargetError(f"{name} must be numbers, got {value!r}") from None
    shape = (3,) if rows is None else (rows, 3)
    if arr.shape != shape:
        raise InvalidTargetError(f"{name} must have shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InvalidTargetError(f"{name} contains NaN or infinite entries")
    return arr


FINGER_SETTINGS = PRESETS["precise"].with_(max_rounds=20)
"""A finger has few joints: a short global search finds its solutions, or shows there are none."""
APPROXIMATE_CHAIN = PRESETS["precise"].with_(
    tolerance=1e-2, orientation_tolerance=0.1, convergence=1e-6
)
"""Where the virtual chain cannot reach its target exactly, postures within 1 cm and 0.1 rad of it
are the candidates (the mean finger is only an approximation of the real ones)."""
NEAR_MARGIN = 3e-3
"""Pairs closer than this are looked at by the polish [m]."""
CLEARANCE = 0.0
"""Clearance the polish keeps between digits, palm and object [m] (0: they may touch)."""
PAD_PRESS = 5e-4
"""How far a fingertip may press into the object [m] (it is meant to touch it)."""
COLLISION_WEIGHT = 10.0
"""Weight of a missing clearance against a fingertip residual."""
FALLBACK_SEARCHES = 4
"""Whole-hand searches the fallback's budget is split into."""
STAGE_SHARE = 0.9
"""Share of a ``time_limit`` the stages of a grasp work in; the rest is for packaging the answer."""


class Grasper:
    """The stages of one grasp, sharing the hand, goals, object and random stream.

    Args:
        hand: the hand.
        goals: thumb goal first, then the finger goals (tips × 3) [m], world frame.
        obj: the object held, or None.
        tolerance: a tip is on its goal within this distance [m].
        stream: the random stream the stages draw their seeds from.
        deadline: ``time.perf_counter()`` time the stages stop at (None: no deadline).

    Attributes:
        polishes: polishes run so far.
        cut_backs: polishes cut back to the collision-free part of their step so far.
    """

    def __init__(
        self,
        hand: Hand,
        goals: np.ndarray,
        obj: Shape | None,
        tolerance: float,
        stream: Stream,
        deadline: float | None,
    ) -> None:
        self.hand, self.goals, self.obj = hand, goals, obj
        self.tolerance, self.stream, self.deadline = tolerance, stream, deadline
        self.checker = hand.collisions
        self.shape = obj.geometry() if obj is not None else None
        self.data = hand.model.createData()
        self.distal = {int(hand.model.frames[f].parentJoint) for f in hand.tip_ids}
        self.polishes = 0
        self.cut_backs = 0

    def out_of_time(self) -> bool:
        """The grasp's deadline has passed."""
        return self.deadline is not None and time.perf_counter() > self.deadline

    def time_left(self, share: float = 1.0) -> float | None:
        """``share`` of the time left before the deadline [s] (None: no deadline)."""
        if self.deadline is None:
            return None
        return max(share * (self.deadline - time.perf_counter()), 1e-4)

    def _object_in_hand(self, wrist: pin.SE3) -> pin.SE3 | None:
        """The object's placement in the hand's root frame (None without an object)."""
        return None if self.obj is None else wrist.actInv(self.obj.placement)

    def collisions(self, q: np.ndarray, wrist: pin.SE3) -> CollisionReport:
        """Full collision report of a posture (the object included)."""
        if self.shape is None:
            return self.checker.check(q)
        return self.checker.check(q, self.shape, self._object_in_hand(wrist))

    def free(self, q: np.ndarray, wrist: pin.SE3) -> bool:
        """The posture is collision-free (the object included)."""
        if self.shape is None:
            return self.checker.free(q)
        return self.checker.free(q, self.shape, self._object_in_hand(wrist))

    def errors(self, q: np.ndarray, wrist: pin.SE3) -> np.ndarray:
        """Distance of every tip from its goal [m], thumb first."""
        return np.linalg.norm(self.hand.fingertips(q, wrist) - self.goals, axis=1)

    def fingers(self, q: np.ndarray, wrist: pin.SE3) -> np.ndarray:
        """Solve every real finger on its own; pick collision-free solutions finger by finger."""
        hand, model = self.hand, self.hand.model
        pin.framesForwardKinematics(model, self.data, q)
        q = q.copy()
        for k, tip in enumerate(hand.fingers, start=1):
            if self.out_of_time():  # the remaining fingers keep the posture they have
                break
            robot = hand.digit_robot(tip)
            base = wrist * self.data.oMf[find_frame(model, hand.digits[tip].base)]
            res = solve(
                robot,
                Target.position(base.actInv(self.goals[k])),
                max_solutions=6,
                preset=FINGER_SETTINGS,
                seed=self.stream.next_seed(),
                time_limit=self.time_left(1.0 / (len(hand.fingers) - k + 2)),
            )
            q = self._pick_finger(q, wrist, robot, list(res.solutions) or [res.best])
        return q

    def _pick_finger(
        self, q: np.ndarray, wrist: pin.SE3, robot: Robot, options: list[Solution]
    ) -> np.ndarray:
        """``q`` with the finger's joints from the best option: collision-free first, nearest."""
        model = self.hand.model
        idx = [model.joints[model.getJointId(n)].idx_q for n in robot.joint_names]
        best, best_key = q, None
        for sol in options:
            trial = q.copy()
            trial[idx] = robot.theta_from_q(sol.q)
            free = self.free(trial, wrist)
            key = (not free, sol.position_error)
            if best_key is None or key < best_key:
                best, best_key = trial, key
            if free and sol.reached:
                break
        return best

    def _residual(
        self, q: np.ndarray, wrist: pin.SE3, clearance: bool = True
    ) -> tuple[np.ndarray, list[tuple[Proximity, float]]]:
        """Fingertip residuals and (with ``clearance``) those of pairs that are too close.

        Returns the residual and, for each pair closer than it should be, the pair and
        the signed distance it should keep [m].
        """
        tips = (self.hand.fingertips(q, wrist) - self.goals).reshape(-1)
        if not clearance:
            return tips, []
        close = self.checker.near(q, NEAR_MARGIN, self.shape, self._object_in_hand(wrist))
        rows = []
        for prox in close:
            pad = prox.on_object and prox.joint1 in self.distal
            wanted = -PAD_PRESS if pad else CLEARANCE
            if prox.distance < wanted:
                rows.append((prox, wanted))
        extra = np.array([COLLISION_WEIGHT * (wanted - p.distance) for p, wanted in rows])
        return np.concatenate([tips, extra]), rows

    def _jacobian(
        self, q: np.ndarray, wrist: pin.SE3, rows: list[tuple[Proximity, float]]
    ) -> np.ndarray:
        """Jacobian of :meth:`_residual` over ``[q, wrist twist]`` (twist in the world frame)."""
        hand, model, data = self.hand, self.hand.model, self.data
        nq, nt = hand.nq, len(hand.tip_ids)
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        J = np.zeros((3 * nt + len(rows), nq + 6))
        for k, fid in enumerate(hand.tip_ids):
            Jf = pin.getFrameJacobian(model, data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:3]
            p_world = wrist.act(data.oMf[fid].translation)
            J[3 * k : 3 * k + 3, :nq] = wrist.rotation @ Jf
            J[3 * k : 3 * k + 3, nq : nq + 3] = np.eye(3)
            J[3 * k : 3 * k + 3, nq + 3 :] = -pin.skew(p_world)
        for i, (prox, _) in enumerate(rows):
            J[3 * nt + i] = self._clearance_row(prox, wrist)
        return J

    def _clearance_row(self, prox: Proximity, wrist: pin.SE3) -> np.ndarray:
        """Jacobian row of one pair's missing-clearance residual."""
        nq = self.hand.nq
        row = np.zeros(nq + 6)
        n = prox.normal
        g = -self._point_velocity(prox.joint1, prox.point1).T @ n
        if not prox.on_object:
            g += self._point_velocity(prox.joint2, prox.point2).T @ n
            row[:nq] = -COLLISION_WEIGHT * g
        else:  # the object is fixed in the world: the wrist moves the hand against it
            n_w = wrist.rotation @ n
            p_w = wrist.act(prox.point1)
            row[:nq] = -COLLISION_WEIGHT * g
            row[nq : nq + 3] = COLLISION_WEIGHT * n_w
            row[nq + 3 :] = COLLISION_WEIGHT * np.cross(p_w, n_w)
        return row

    def _point_velocity(self, joint: int, point: np.ndarray) -> np.ndarray:
        """Jacobian (3 × nq) of a point fixed to ``joint`` (model frame).

        Reads the joint Jacobians of the last ``computeJointJacobians``.
        """
        if joint == 0:
            return np.zeros((3, self.hand.nq))
        J = pin.getJointJacobian(
            self.hand.model, self.data, joint, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        )
        origin = self.data.oMi[joint].translation
        return J[:3] - pin.skew(point - origin) @ J[3:]

    def polish(
        self,
        q: np.ndarray,
        wrist: pin.SE3,
        iterations: int = 40,
        clearance: bool = True,
        deadline: float | None = None,
    ) -> tuple[np.ndarray, pin.SE3]:
        """Levenberg-Marquardt on the fingertip residuals over all joints and the wrist.

        Pairs closer than a small clearance add residuals (the missing clearance,
        with the signed distance's gradient from the witness points), so the
        polish pushes digits out of each other and out of the object while it
        moves the tips onto their goals. It stops at the grasp's deadline, or at
        ``deadline`` (a ``time.perf_counter()`` time) if that is earlier.
        """
        self.polishes += 1
        stop = self.deadline
        if deadline is not None:
            stop = deadline if stop is None else min(stop, deadline)
        nt = len(self.hand.tip_ids)
        r, rows = self._residual(q, wrist, clearance)
        cost = float(r @ r)
        lam = 1e-3
        for _ in range(iterations):
            if not rows and math.sqrt(cost / nt) < 0.05 * self.tolerance:
                break
            if stop is not None and time.perf_counter() > stop:
                break
            J = self._jacobian(q, wrist, rows)
            free = self._free_coordinates(q, J.T @ r)
            while True:  # raise the damping until a step lowers the cost
                q_new, W_new = self._step(q, wrist, J[:, free], r, free, lam)
                r_new, rows_new = self._residual(q_new, W_new, clearance)
                cost_new = float(r_new @ r_new)
                if cost_new < cost:
                    q, wrist, r, rows, cost = q_new, W_new, r_new, rows_new, cost_new
                    lam = max(lam * 0.3, 1e-9)
                    break
                lam *= 10.0
                if lam > 1e6:
                    return q, wrist
        return q, wrist

    def _free_coordinates(self, q: np.ndarray, grad: np.ndarray) -> np.ndarray:
        """Coordinates a step may move: all but joints at a limit the gradient pushes into."""
        nq = self.hand.nq
        free = np.ones(nq + 6, dtype=bool)
        at_low, at_high = q <= self.hand.lower + 1e-12, q >= self.hand.upper - 1e-12
        free[:nq] = ~((at_low & (grad[:nq] > 0)) | (at_high & (grad[:nq] < 0)))
        return free

    def _step(
        self,
        q: np.ndarray,
        wrist: pin.SE3,
        J: np.ndarray,
        r: np.ndarray,
        free: np.ndarray,
        lam: float,
    ) -> tuple[np.ndarray, pin.SE3]:
        """One damped Gauss-Newton step over the ``free`` coordinates (``J``: their columns)."""
        nq = self.hand.nq
        A = J.T @ J
        A[np.diag_indices_from(A)] += lam * (np.diag(A) + 1e-9)
        step = np.zeros(nq + 6)
        step[free] = -np.linalg.solve(A, J.T @ r)
        q_new = np.clip(q + step[:nq], self.hand.lower, self.hand.upper)
        return q_new, pin.exp6(pin.Motion(step[nq : nq + 3], step[nq + 3 :])) * wrist

    def key(self, errors: np.ndarray, report: CollisionReport) -> tuple:
        """Ranking of postures: collision-free first, then reached, then the total error."""
        return (not report.free, bool(np.max(errors) > self.tolerance), float(np.sum(errors)))

    def attempt(self, q: np.ndarray, wrist: pin.SE3, rounds: int = 1) -> _Posture:
        """Fingers solved globally at this wrist, then the polish; ``rounds`` times over."""
        for _ in range(rounds):
            q = self.fingers(q, wrist)
            fingers = (q.copy(), wrist)
            q, wrist, report = self.safe_polish(q, wrist)
        return self.posture(q, wrist, report, fingers)

    def posture(
        self,
        q: np.ndarray,
        wrist: pin.SE3,
        report: CollisionReport | None = None,
        fingers: tuple[np.ndarray, pin.SE3] | None = None,
    ) -> _Posture:
        """A posture with its errors, collision report and ranking key.

        ``fingers`` is the posture and wrist before the polish, kept for display.
        """
        errors = self.errors(q, wrist)
        report = self.collisions(q, wrist) if report is None else report
        return _Posture(self.key(errors, report), q, wrist, errors, report, fingers)

    def safe_polish(
        self, q: np.ndarray, wrist: pin.SE3
    ) -> tuple[np.ndarray, pin.SE3, CollisionReport]:
        """Polish, cut back along the step if it collides where the start did not.

        The fast fit without clearance residuals comes first; only if it collides
        is the fit repeated with them.
        """
        before = self.collisions(q, wrist)
        q2, W2 = self.polish(q, wrist, clearance=False)
        after = self.collisions(q2, W2)
        if not after.free:  # the fast fit collides: fit again, keeping clear of contacts
            q2, W2 = self.polish(q, wrist)
            after = self.collisions(q2, W2)
        if after.free or not before.free:
            return q2, W2, after
        return self.cut_back(q, wrist, before, q2, W2)

    def cut_back(
        self,
        q: np.ndarray,
        wrist: pin.SE3,
        report: CollisionReport,
        q2: np.ndarray,
        W2: pin.SE3,
        halvings: int = 6,
    ) -> tuple[np.ndarray, pin.SE3, CollisionReport]:
        """The largest collision-free part of the step from ``(q, wrist)`` to ``(q2, W2)``.

        ``(q, wrist)`` is collision-free (``report`` is its report); the part is found
        by bisection along the joint step and the wrist's twist.
        """
        self.cut_backs += 1
        twist = pin.log6(wrist.inverse() * W2)
        lo, hi = 0.0, 1.0
        best = (q, wrist, report)
        for _ in range(halvings):
            mid = 0.5 * (lo + hi)
            qm = q + mid * (q2 - q)
            Wm = wrist * pin.exp6(mid * twist)
            trial = self.collisions(qm, Wm)
            if trial.free:
                lo, best = mid, (qm, Wm, trial)
            else:
                hi = mid
        return best


@dataclass(frozen=True)
class _Posture:
    """A hand posture at a wrist placement, ranked by :meth:`Grasper.key`."""

    key: tuple
    q: np.ndarray
    wrist: pin.SE3
    errors: np.ndarray
    report: CollisionReport
    fingers: tuple[np.ndarray, pin.SE3] | None = None
    """The posture and wrist after the fingers were solved, before the polish."""

    @property
    def done(self) -> bool:
        """Collision-free with every tip on its goal."""
        return self.key[:2] == (False, False)


class WholeHandProblem:
    """A grasp as one box-and-function problem for :func:`pinik.search.minimize.minimize`.

    The coordinates are ``x = [hand q (nq), wrist position (3), wrist rotation vector (3)]``;
    the objective is the sum of the fingertips' distances to their goals and the
    local search is the polish from the start's posture and wrist. A local
    search succeeds when every tip is within the tolerance and, with
    ``collision_free``, the posture is collision-free.
    """

    def __init__(
        self, grasper: Grasper, collision_free: bool = True, deadline: float | None = None
    ):
        self.grasper, self.collision_free, self.deadline = grasper, collision_free, deadline
        self.hand = grasper.hand
        self.polishes = 0

    def box(self, spread: float = 0.25) -> Box:
        """Joint limits, the wrist within ``spread`` [m] of the goals' centre, any rotation."""
        centre = self.grasper.goals.mean(axis=0)
        lower = np.concatenate([self.hand.lower, centre - spread, np.full(3, -np.pi)])
        upper = np.concatenate([self.hand.upper, centre + spread, np.full(3, np.pi)])
        return Box(lower, upper, np.zeros(lower.shape[0], dtype=bool), 0.5 * (lower + upper))

    def split(self, x: np.ndarray) -> tuple[np.ndarray, pin.SE3]:
        """Hand configuration and wrist placement of a point of the box."""
        nq = self.hand.nq
        return x[:nq].copy(), pin.SE3(pin.exp3(x[nq + 3 : nq + 6]), x[nq : nq + 3].copy())

    def join(self, q: np.ndarray, wrist: pin.SE3) -> np.ndarray:
        """The point of the box of a hand configuration and wrist placement."""
        return np.concatenate([q, wrist.translation, pin.log3(wrist.rotation)])

    def objective(self, x: np.ndarray, known: np.ndarray) -> np.ndarray:
        """Sum of the tip distances of each row of ``x`` [m]."""
        return np.array([self.grasper.errors(*self.split(row)).sum() for row in x])

    def local(self, x0: np.ndarray, first_only: bool) -> LocalRuns:
        """The polish from each row of ``x0`` (until the deadline)."""
        xs, fs, ok = [], [], []
        for row in x0:
            if self.deadline is not None and time.perf_counter() > self.deadline:
                xs.append(row.copy())  # out of time: report the start itself
                fs.append(self.grasper.errors(*self.split(row)).sum())
                ok.append(False)
                continue
            q, wrist = self.grasper.polish(*self.split(row), deadline=self.deadline)
            self.polishes += 1
            e = self.grasper.errors(q, wrist)
            success = bool(e.max() <= self.grasper.tolerance)
            if success and self.collision_free:
                success = self.grasper.free(q, wrist)
            xs.append(self.join(q, wrist))
            fs.append(float(e.sum()))
            ok.append(success)
            if success and first_only:
                break
        return LocalRuns(np.array(xs), np.array(fs), np.array(ok))


@dataclass(frozen=True)
class WholeHandSearch:
    """The outcome of :func:`search_whole_hand`.

    Attributes:
        q: the hand configuration found (or the start, or the neutral posture, if none).
        wrist: its wrist placement.
        search: the global search's own result (rounds, local searches, stop reason).
        polishes: local searches (polishes) run.
    """

    q: np.ndarray
    wrist: pin.SE3
    search: SearchResult
    polishes: int


def search_whole_hand(
    grasper: Grasper,
    *,
    seed: int,
    time_limit: float,
    start: tuple[np.ndarray, pin.SE3] | None = None,
    collision_free: bool = True,
    spread: float = 0.25,
) -> WholeHandSearch:
    """One global search over all joints plus the wrist (MLSL, first solution, ``time_limit`` [s]).

    Args:
        grasper: the grasp's goals, object and tolerance.
        seed: seed of the search.
        time_limit: budget [s].
        start: ``(q, wrist)`` tried first.
        collision_free: a solution must also be collision-free.
        spread: the wrist is searched within this distance of the goals' centre [m].

    Returns:
        The solution, or the closest posture found.
    """
    deadline = time.perf_counter() + time_limit
    problem = WholeHandProblem(grasper, collision_free, deadline)
    hints = None if start is None else problem.join(*start)[None]
    options = SearchOptions(
        first_only=True, sigma=1.0, max_rounds=100000, max_local=4000, time_limit=time_limit
    )
    res = minimize(problem, problem.box(spread), Stream(seed), options, hints=hints)
    best = res.solutions[0] if res.solutions else res.closest
    if best is not None:
        q, wrist = problem.split(best.x)
    elif start is not None:
        q, wrist = start
    else:
        q, wrist = grasper.hand.neutral(), pin.SE3.Identity()
    return WholeHandSearch(q, wrist, res, problem.polishes)


def whole_hand_search(
    grasper: Grasper,
    *,
    seed: int,
    time_limit: float,
    start: tuple[np.ndarray, pin.SE3] | None = None,
    collision_free: bool = True,
) -> tuple[np.ndarray, pin.SE3]:
    """:func:`search_whole_hand`'s posture and wrist only."""
    found = search_whole_hand(
        grasper, seed=seed, time_limit=time_limit, start=start, collision_free=collision_free
    )
    return found.q, found.wrist


def _chain_target(
    chain: VirtualChain, thumb_goal: np.ndarray, finger_goals: np.ndarray
) -> tuple[Target, np.ndarray]:
    """The virtual chain's target and the aim stick's direction (paper §III-C)."""
    if len(finger_goals) > 1:
        aim = aim_direction(finger_goals, chain.root_offsets)
    else:  # one finger: no spread to align; the stick stays where the neutral hand has it
        aim = chain.stick_in_palm
    target = Target.upright(finger_goals.mean(axis=0) - thumb_goal, axis=aim, body_axis=chain.stick)
    return target, aim


def _solve_chain(
    chain: VirtualChain, target: Target, candidates: int, stream: Stream, deadline: float | None
) -> IKResult:
    """Stage 1: distinct solutions of the virtual chain (near ones if none reaches the target)."""

    def budget() -> float | None:  # a quarter of what is left for each virtual-chain search
        return None if deadline is None else max(0.25 * (deadline - time.perf_counter()), 1e-4)

    vres = solve(
        chain.robot, target, max_solutions=candidates, seed=stream.next_seed(), time_limit=budget()
    )
    if not vres.reached:  # the mean finger cannot reach the mean goal: take its nearest postures
        vres = solve(
            chain.robot,
            target,
            max_solutions=candidates,
            preset=APPROXIMATE_CHAIN,
            seed=stream.next_seed(),
            time_limit=budget(),
        )
    return vres


def _checked_goals(hand: Hand, thumb_goal, finger_goals) -> tuple[np.ndarray, np.ndarray]:
    """The thumb's goal (3,) and the fingers' (f, 3) as arrays, for a pinik Hand.

    Raises:
        InvalidArgumentError: ``hand`` is no :class:`~pinik.Hand`.
        InvalidTargetError: a goal of the wrong shape or with NaN entries.
    """
    if not isinstance(hand, Hand):
        raise InvalidArgumentError(
            f"hand must be a pinik.Hand (from pinik.load_hand), got {type(hand).__name__}"
        )
    thumb = _goal_array(thumb_goal, "thumb_goal")
    return thumb, _goal_array(finger_goals, "finger_goals", len(hand.fingers))


def virtual_wrists(
    hand: Hand, thumb_goal, finger_goals, *, seed: int | None = None, candidates: int = 12
) -> list[pin.SE3]:
    """The wrist placements :func:`grasp` starts its fingers from, best first (stage 1 only).

    The virtual shut chain is solved as :func:`grasp` solves it with the same
    ``seed`` and ``candidates``, so the first placement is where that grasp puts
    the fingers first. Cheap (one small global search): a caller can judge a
    grasp's likely wrist (e.g. whether an arm reaches it) before paying for the
    fingers. The fingers and the polish then move the wrist, by some
    centimetres where the mean finger is a rough model of the real ones.

    Args:
        hand: from :func:`pinik.load_hand`.
        thumb_goal: goal of the thumb tip [m], world frame.
        finger_goals: goals of the fingertips in the order of ``hand.fingers`` [m].
        seed: seed of the search (as for :func:`grasp`).
        candidates: solutions of the virtual shut chain (as for :func:`grasp`).

    Returns:
        Placements of the hand's root in the world, one per chain solution.
    """
    thumb_goal, finger_goals = _checked_goals(hand, thumb_goal, finger_goals)
    candidates = check_count(candidates, "candidates")
    chain = virtual_chain(hand)
    target, _ = _chain_target(chain, thumb_goal, finger_goals)
    vres = _solve_chain(chain, target, candidates, Stream(check_seed(seed)), None)
    options = list(vres.solutions) or [vres.best]
    return [chain.wrist(chain.robot.theta_from_q(s.q), thumb_goal) for s in options]


WristCheck = Callable[[pin.SE3], bool]
"""A caller's test of a wrist placement (the hand root in the world): True to use it."""


def _candidates_stage(
    grasper: Grasper,
    chain: VirtualChain,
    vres: IKResult,
    thumb_goal: np.ndarray,
    wrist_ok: WristCheck | None = None,
) -> tuple[_Posture | None, np.ndarray, int, int]:
    """Stage 2: the fingers and the polish from each chain solution, until one grasp succeeds.

    Candidates whose wrist placement ``wrist_ok`` rejects are skipped before
    their fingers are solved. Returns the best posture (None when every
    candidate was rejected), the chain solution it came from, the candidates
    tried and the candidates rejected.
    """
    options = list(vres.solutions) or [vres.best]
    best: _Posture | None = None
    best_theta = chain.robot.theta_from_q(options[0].q)
    tried = rejected = 0
    for sol in options:
        theta = chain.robot.theta_from_q(sol.q)
        wrist = chain.wrist(theta, thumb_goal)
        if wrist_ok is not None and not wrist_ok(wrist):
            rejected += 1
            continue
        q = chain.hand_configuration(grasper.hand, theta)
        found = grasper.attempt(q, wrist)
        tried += 1
        if best is None or found.key < best.key:
            best, best_theta = found, theta
        if found.done or grasper.out_of_time():
            break
    if best is None and wrist_ok is None:  # there is always at least one option
        raise PinikError("the virtual shut chain gave no posture to start from")
    return best, best_theta, tried, rejected


def _restart_stage(
    grasper: Grasper,
    chain: VirtualChain,
    best: _Posture,
    restarts: int,
    wrist_ok: WristCheck | None = None,
) -> tuple[_Posture, int, int]:
    """Stage 3: where the mean finger is a poor model of the goals, restart from nearby wrists.

    Every other restart also moves the thumb and palm joints, which the fingers'
    stage keeps from the virtual chain. A restart whose wrist ``wrist_ok``
    rejects is skipped. Returns the best posture, the restarts run and those rejected.
    """
    hand = grasper.hand
    rng = np.random.default_rng(grasper.stream.next_seed())
    span = hand.upper - hand.lower
    own = np.array(
        [hand.model.joints[j].idx_q for j in (*chain.hand_thumb, *chain.hand_palm)], dtype=int
    )
    run = rejected = 0
    for k in range(restarts):
        if best.done or grasper.out_of_time():
            break
        nudge = pin.Motion(rng.normal(scale=0.01, size=3), rng.normal(scale=0.4, size=3))
        q0 = best.q.copy()
        if k % 2 and own.size:
            moved = q0[own] + rng.normal(scale=0.25, size=own.size) * span[own]
            q0[own] = np.clip(moved, hand.lower[own], hand.upper[own])
        wrist = pin.exp6(nudge) * best.wrist
        if wrist_ok is not None and not wrist_ok(wrist):
            rejected += 1
            continue
        found = grasper.attempt(q0, wrist, rounds=2)
        run += 1
        if found.key < best.key:
            best = found
    return best, run, rejected


def _fallback_stage(grasper: Grasper, best: _Posture, fallback_time: float) -> tuple[_Posture, int]:
    """Stage 4: still not there: search the whole hand with the wrist at once (the slow way).

    As a few short searches with their own seeds: in this many dimensions the first
    seeds of one search decide much, so several short ones are surer than one long
    one. Returns the best posture and the searches run.
    """
    if best.done or grasper.out_of_time():
        return best, 0
    budget = fallback_time
    if grasper.deadline is not None:
        budget = min(fallback_time, grasper.deadline - time.perf_counter())
    stop = time.perf_counter() + budget
    run = 0
    for _ in range(FALLBACK_SEARCHES):
        left = stop - time.perf_counter()
        if left <= 0 or best.done:
            break
        found = search_whole_hand(
            grasper,
            seed=grasper.stream.next_seed(),
            time_limit=min(left, budget / FALLBACK_SEARCHES),
            start=(best.q, best.wrist),
        )
        run += 1
        posture = grasper.posture(found.q, found.wrist)
        if posture.key < best.key:
            best = posture
    return best, run


def grasp(
    hand: Hand,
    thumb_goal,
    finger_goals,
    *,
    obj: Shape | None = None,
    seed: int | None = None,
    time_limit: float | None = None,
    tolerance: float = 1e-4,
    candidates: int = 12,
    restarts: int = 12,
    fallback_time: float = 1.0,
    wrist_ok: WristCheck | None = None,
) -> GraspResult:
    """Solve a grasp: thumb and finger tips on their goals, a wrist placement, no self-collision.

    Args:
        hand: from :func:`pinik.load_hand`.
        thumb_goal: goal of the thumb tip [m], world frame.
        finger_goals: goals of the fingertips in the order of ``hand.fingers`` [m].
        obj: the grasped object, to keep the hand out of it (see :func:`pinik.grasp_goals`).
        seed: seed of the searches; the same seed gives the same grasp.
        time_limit: wall-clock budget [s].
        tolerance: a tip is on its goal within this distance [m].
        candidates: solutions of the virtual shut chain to try.
        restarts: if no candidate reaches every goal, how many times to restart
            the fingers and the polish from a wrist placement near the best one.
        fallback_time: if that fails too, budget [s] of a global search over all
            joints and the wrist at once (:func:`search_whole_hand`).
        wrist_ok: a test of a wrist placement (the hand root in the world, a
            ``pin.SE3``), e.g. "an arm reaches it free of the table": the fingers
            are solved only from virtual-chain candidates and restarts whose
            wrist passes it (the fingers' polish and the fallback then move the
            wrist a little, so the caller checks the final ``wrist`` again).
            When it rejects every candidate, the grasp returns at once with
            ``wrists_rejected=True`` and ``reached=False``. Default: every wrist.

    Returns:
        A :class:`GraspResult`; ``reached`` is False (with the closest posture)
        when the goals cannot all be reached.
    """
    began = time.perf_counter()
    thumb_goal, finger_goals = _checked_goals(hand, thumb_goal, finger_goals)
    tolerance, time_limit, candidates, restarts, fallback_time = _checked_options(
        tolerance, time_limit, candidates, restarts, fallback_time, wrist_ok
    )
    stream = Stream(check_seed(seed))
    if obj is not None and not isinstance(obj, Shape):
        raise InvalidArgumentError("obj must be a pinik Box, Cylinder or Sphere")
    # the stages work to a deadline a little before the limit: packaging the answer takes time too
    deadline = None if time_limit is None else began + STAGE_SHARE * time_limit
    goals = np.vstack([thumb_goal, finger_goals])
    chain = virtual_chain(hand)
    target, aim = _chain_target(chain, thumb_goal, finger_goals)
    vres = _solve_chain(chain, target, candidates, stream, deadline)
    grasper = Grasper(hand, goals, obj, tolerance, stream, deadline)
    best, theta, tried, rejected = _candidates_stage(grasper, chain, vres, thumb_goal, wrist_ok)
    virtual = VirtualGrasp(chain, theta, target, vres, thumb_goal, aim)
    if best is None:  # every candidate's wrist was rejected: the fingers were not solved
        return _rejected_result(grasper, virtual, rejected, began)
    best, restarted, turned_down = _restart_stage(grasper, chain, best, restarts, wrist_ok)
    best, searches = _fallback_stage(grasper, best, fallback_time)
    stats = GraspStats(
        tried, restarted, searches, grasper.polishes, grasper.cut_backs, rejected + turned_down
    )
    return _result(grasper, best, virtual, stats, began)


def _result(
    grasper: Grasper, best: _Posture, virtual: VirtualGrasp, stats: GraspStats, began: float
) -> GraspResult:
    """The answer from the best posture of the stages (reached: every tip within tolerance)."""
    return GraspResult(
        q=best.q,
        wrist=best.wrist,
        fingertip_errors=best.errors,
        reached=bool(np.max(best.errors) <= grasper.tolerance),
        collision_free=best.report.free,
        collisions=best.report.collisions,
        goals=grasper.goals,
        tips=grasper.hand.tips,
        virtual=virtual,
        elapsed=time.perf_counter() - began,
        stats=stats,
        fingers_q=None if best.fingers is None else best.fingers[0],
        fingers_wrist=None if best.fingers is None else best.fingers[1],
    )


def _checked_options(
    tolerance, time_limit, candidates, restarts, fallback_time, wrist_ok
) -> tuple[float, float | None, int, int, float]:
    """:func:`grasp`'s numbers checked (tolerance, time limit, candidates, restarts, fallback time).

    Raises:
        InvalidArgumentError: a number out of range, or a ``wrist_ok`` that is not a function.
    """
    tolerance = check_number(tolerance, "tolerance")
    time_limit = check_time_limit(time_limit)
    candidates = check_count(candidates, "candidates")
    restarts = check_count(restarts, "restarts", minimum=0)
    fallback_time = check_number(fallback_time, "fallback_time", strict=False)
    if wrist_ok is not None and not callable(wrist_ok):
        raise InvalidArgumentError(
            f"wrist_ok must be a function of a pin.SE3 returning a bool, got {wrist_ok!r}"
        )
    return tolerance, time_limit, candidates, restarts, fallback_time


def _rejected_result(
    grasper: Grasper, virtual: VirtualGrasp, rejected: int, began: float
) -> GraspResult:
    """The answer when ``wrist_ok`` rejected every candidate's wrist: the virtual chain's posture.

    The fingers were not solved: ``reached`` is False and ``wrists_rejected`` True.
    """
    hand, chain, theta = grasper.hand, virtual.chain, virtual.theta
    q = chain.hand_configuration(hand, theta)
    posture = grasper.posture(q, chain.wrist(theta, virtual.thumb_goal))
    return GraspResult(
        q=posture.q,
        wrist=posture.wrist,
        fingertip_errors=posture.errors,
        reached=False,
        collision_free=posture.report.free,
        collisions=posture.report.collisions,
        goals=grasper.goals,
        tips=hand.tips,
        virtual=virtual,
        elapsed=time.perf_counter() - began,
        stats=GraspStats(rejected=rejected),
        wrists_rejected=True,
    )
