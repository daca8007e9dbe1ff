"""``grasp``: hand postures for fingertip goals by the virtual shut grasp (paper §III-C).

1. The virtual shut chain (:mod:`pinik.virtual`) is solved with the global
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
   and the wrist at once (:func:`whole_hand_search`, the slow general way) gets a
   short budget.

Goals that cannot all be reached give ``reached=False`` and the closest
collision-free posture found.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from .checks import check_count, check_number, check_seed, check_time_limit
from .collision import CollisionReport, HandCollisions
from .errors import InvalidArgumentError, InvalidTargetError
from .hand import Hand
from .objects import Shape
from .robot import find_frame
from .search import LocalRuns, Stream
from .settings import PRESETS
from .solve import IKResult, solve
from .targets import Target
from .virtual import VirtualChain, aim_direction, virtual_chain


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
        }


def _checker(hand: Hand) -> HandCollisions:
    cached = hand.__dict__.get("_collisions")
    if cached is None:
        cached = hand.__dict__["_collisions"] = HandCollisions(hand.model, hand.collision_model)
    return cached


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


class _Grasper:
    """The stages of one grasp, sharing the hand, goals, object and random stream."""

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
        self.checker = _checker(hand)
        self.shape = obj.geometry() if obj is not None else None
        self.data = hand.model.createData()
        self.distal = {int(hand.model.frames[f].parentJoint) for f in hand.tip_ids}

    def out_of_time(self) -> bool:
        return self.deadline is not None and time.perf_counter() > self.deadline

    def time_left(self, share: float = 1.0) -> float | None:
        """``share`` of the time left before the deadline [s] (None: no deadline)."""
        if self.deadline is None:
            return None
        return max(share * (self.deadline - time.perf_counter()), 1e-4)

    def collisions(self, q: np.ndarray, wrist: pin.SE3) -> CollisionReport:
        if self.shape is None:
            return self.checker.check(q)
        return self.checker.check(q, self.shape, wrist.actInv(self.obj.placement))

    def free(self, q: np.ndarray, wrist: pin.SE3) -> bool:
        if self.shape is None:
            return self.checker.free(q)
        return self.checker.free(q, self.shape, wrist.actInv(self.obj.placement))

    def errors(self, q: np.ndarray, wrist: pin.SE3) -> np.ndarray:
        return np.linalg.norm(self.hand.fingertips(q, wrist) - self.goals, axis=1)

    def fingers(self, q: np.ndarray, wrist: pin.SE3) -> np.ndarray:
        """Solve every real finger on its own; pick collision-free solutions finger by finger."""
        hand, model = self.hand, self.hand.model
        pin.framesForwardKinematics(model, self.data, q)
        q = q.copy()
        for k, tip in enumerate(hand.fingers, start=1):
            if self.out_of_time():  # the remaining fingers keep the posture they have
                break
            digit = hand.digits[tip]
            robot = hand.digit_robot(tip)
            base = wrist * self.data.oMf[find_frame(model, digit.base)]
            local = base.actInv(self.goals[k])
            res = solve(
                robot,
                Target.position(local),
                max_solutions=6,
                preset=FINGER_SETTINGS,
                seed=self.stream.next_seed(),
                time_limit=self.time_left(1.0 / (len(hand.fingers) - k + 2)),
            )
            options = list(res.solutions) or [res.best]
            idx = [model.joints[model.getJointId(n)].idx_q for n in robot.joint_names]
            best, best_key = None, None
            for sol in options:
                trial = q.copy()
                trial[idx] = robot.theta_from_q(sol.q)
                free = self.free(trial, wrist)
                key = (not free, sol.position_error)
                if best_key is None or key < best_key:
                    best, best_key = trial, key
                if free and sol.reached:
                    break
            q = best
        return q

    def _residual(self, q: np.ndarray, wrist: pin.SE3, clearance: bool = True):
        """Fingertip residuals and (with ``clearance``) those of pairs that are too close."""
        hand = self.hand
        tips = (hand.fingertips(q, wrist) - self.goals).reshape(-1)
        if not clearance:
            return tips, []
        placement = None if self.shape is None else wrist.actInv(self.obj.placement)
        close = self.checker.near(q, NEAR_MARGIN, self.shape, placement)
        geoms = self.checker._scene(self.shape, placement).geometry.geometryObjects
        rows = []
        for prox in close:
            j1 = int(geoms[prox.first].parentJoint)
            j2 = (
                int(geoms[prox.second].parentJoint) if prox.second < self.checker.hand_geoms else -1
            )
            wanted = -PAD_PRESS if (j2 == -1 and j1 in self.distal) else CLEARANCE
            if prox.distance < wanted:
                rows.append((prox, j1, j2, wanted))
        extra = np.array([COLLISION_WEIGHT * (wanted - p.distance) for p, _, _, wanted in rows])
        return np.concatenate([tips, extra]), rows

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
        stop = self.deadline
        if deadline is not None:
            stop = deadline if stop is None else min(stop, deadline)
        hand, model, data = self.hand, self.hand.model, self.data
        lower, upper = hand.lower, hand.upper
        tips = hand.tip_ids
        nq, nt = hand.nq, len(tips)
        r, rows = self._residual(q, wrist, clearance)
        cost = float(r @ r)
        lam = 1e-3
        for _ in range(iterations):
            if not rows and math.sqrt(cost / nt) < 0.05 * self.tolerance:
                break
            if stop is not None and time.perf_counter() > stop:
                break
            pin.computeJointJacobians(model, data, q)
            pin.updateFramePlacements(model, data)
            J = np.zeros((len(r), nq + 6))
            for k, fid in enumerate(tips):
                Jf = pin.getFrameJacobian(model, data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[
                    :3
                ]
                p_world = wrist.act(data.oMf[fid].translation)
                J[3 * k : 3 * k + 3, :nq] = wrist.rotation @ Jf
                J[3 * k : 3 * k + 3, nq : nq + 3] = np.eye(3)
                J[3 * k : 3 * k + 3, nq + 3 :] = -pin.skew(p_world)
            for i, (prox, j1, j2, _) in enumerate(rows):
                row = 3 * nt + i
                n = prox.normal
                g = -self._point_velocity(j1, prox.point1).T @ n
                if j2 >= 0:
                    g += self._point_velocity(j2, prox.point2).T @ n
                    J[row, :nq] = -COLLISION_WEIGHT * g
                else:  # the object is fixed in the world: the wrist moves the hand against it
                    n_w = wrist.rotation @ n
                    p_w = wrist.act(prox.point1)
                    J[row, :nq] = -COLLISION_WEIGHT * g
                    J[row, nq : nq + 3] = COLLISION_WEIGHT * n_w
                    J[row, nq + 3 :] = COLLISION_WEIGHT * np.cross(p_w, n_w)
            grad = J.T @ r
            free = np.ones(nq + 6, dtype=bool)
            at_low, at_high = q <= lower + 1e-12, q >= upper - 1e-12
            free[:nq] = ~((at_low & (grad[:nq] > 0)) | (at_high & (grad[:nq] < 0)))
            while True:
                Jf_ = J[:, free]
                A = Jf_.T @ Jf_
                A[np.diag_indices_from(A)] += lam * (np.diag(A) + 1e-9)
                step = np.zeros(nq + 6)
                step[free] = -np.linalg.solve(A, Jf_.T @ r)
                q_new = np.clip(q + step[:nq], lower, upper)
                W_new = pin.exp6(pin.Motion(step[nq : nq + 3], step[nq + 3 :])) * wrist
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

    def _point_velocity(self, joint: int, point: np.ndarray) -> np.ndarray:
        """Jacobian (3 × nq) of a point fixed to ``joint`` (model frame), after computeJointJacobians."""
        if joint == 0:
            return np.zeros((3, self.hand.nq))
        J = pin.getJointJacobian(
            self.hand.model, self.data, joint, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        )
        origin = self.data.oMi[joint].translation
        return J[:3] - pin.skew(point - origin) @ J[3:]

    def key(self, errors: np.ndarray, report: CollisionReport) -> tuple:
        """Ranking of postures: collision-free first, then reached, then the total error."""
        return (not report.free, bool(np.max(errors) > self.tolerance), float(np.sum(errors)))

    def attempt(self, q: np.ndarray, wrist: pin.SE3, rounds: int = 1):
        """Fingers solved globally at this wrist, then the polish; ``rounds`` times over."""
        for _ in range(rounds):
            q = self.fingers(q, wrist)
            q, wrist, report = self.safe_polish(q, wrist)
        return q, wrist, self.errors(q, wrist), report

    def safe_polish(self, q, wrist):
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
        twist = pin.log6(wrist.inverse() * W2)
        lo, hi = 0.0, 1.0
        best = (q, wrist, before)
        for _ in range(6):
            mid = 0.5 * (lo + hi)
            qm = q + mid * (q2 - q)
            Wm = wrist * pin.exp6(mid * twist)
            report = self.collisions(qm, Wm)
            if report.free:
                lo, best = mid, (qm, Wm, report)
            else:
                hi = mid
        return best


class WholeHandProblem:
    """A grasp as one box-and-function problem for :func:`pinik.search.minimize`.

    The coordinates are ``x = [hand q (nq), wrist position (3), wrist rotation vector (3)]``;
    the objective is the sum of the fingertips' distances to their goals and the
    local search is the polish from the start's posture and wrist. A local
    search succeeds when every tip is within the tolerance and, with
    ``collision_free``, the posture is collision-free.
    """

    def __init__(
        self, grasper: _Grasper, collision_free: bool = True, deadline: float | None = None
    ):
        self.grasper, self.collision_free, self.deadline = grasper, collision_free, deadline
        self.hand = grasper.hand
        self.polishes = 0

    def box(self, spread: float = 0.25):
        """Joint limits, the wrist within ``spread`` [m] of the goals' centre, any rotation."""
        from .search import Box

        centre = self.grasper.goals.mean(axis=0)
        lower = np.concatenate([self.hand.lower, centre - spread, np.full(3, -np.pi)])
        upper = np.concatenate([self.hand.upper, centre + spread, np.full(3, np.pi)])
        return Box(lower, upper, np.zeros(lower.shape[0], dtype=bool), 0.5 * (lower + upper))

    def split(self, x: np.ndarray) -> tuple[np.ndarray, pin.SE3]:
        nq = self.hand.nq
        return x[:nq].copy(), pin.SE3(pin.exp3(x[nq + 3 : nq + 6]), x[nq : nq + 3].copy())

    def join(self, q: np.ndarray, wrist: pin.SE3) -> np.ndarray:
        return np.concatenate([q, wrist.translation, pin.log3(wrist.rotation)])

    def objective(self, x: np.ndarray, known: np.ndarray) -> np.ndarray:
        return np.array([self.grasper.errors(*self.split(row)).sum() for row in x])

    def local(self, x0: np.ndarray, first_only: bool) -> LocalRuns:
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


def whole_hand_search(
    grasper: _Grasper, *, seed: int, time_limit: float, start=None, collision_free: bool = True
) -> tuple[np.ndarray, pin.SE3]:
    """One global search over all joints plus the wrist (MLSL, first solution, ``time_limit`` [s]).

    ``start`` (q, wrist) is tried first. Returns the solution, or the closest posture found.
    """
    from .search import SearchOptions, minimize

    deadline = time.perf_counter() + time_limit
    problem = WholeHandProblem(grasper, collision_free, deadline)
    hints = None if start is None else problem.join(*start)[None]
    options = SearchOptions(first_only=True, max_rounds=100000, time_limit=time_limit)
    res = minimize(problem, problem.box(), Stream(seed), options, hints=hints)
    best = res.solutions[0] if res.solutions else res.closest
    if best is None:
        return start if start is not None else (grasper.hand.neutral(), pin.SE3.Identity())
    return problem.split(best.x)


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
            joints and the wrist at once (:func:`whole_hand_search`).

    Returns:
        A :class:`GraspResult`; ``reached`` is False (with the closest posture)
        when the goals cannot all be reached.
    """
    began = time.perf_counter()
    if not isinstance(hand, Hand):
        raise InvalidArgumentError(
            f"hand must be a pinik.Hand (from pinik.load_hand), got {type(hand).__name__}"
        )
    thumb_goal = _goal_array(thumb_goal, "thumb_goal")
    finger_goals = _goal_array(finger_goals, "finger_goals", len(hand.fingers))
    tolerance = check_number(tolerance, "tolerance")
    time_limit = check_time_limit(time_limit)
    candidates = check_count(candidates, "candidates")
    restarts = check_count(restarts, "restarts", minimum=0)
    fallback_time = check_number(fallback_time, "fallback_time", strict=False)
    seed = check_seed(seed)
    if obj is not None and not isinstance(obj, Shape):
        raise InvalidArgumentError("obj must be a pinik Box, Cylinder or Sphere")
    # the stages work to a deadline a little before the limit: packaging the answer takes time too
    deadline = None if time_limit is None else began + STAGE_SHARE * time_limit
    stream = Stream(seed)
    goals = np.vstack([thumb_goal, finger_goals])
    chain = virtual_chain(hand)
    if len(hand.fingers) > 1:
        aim = aim_direction(finger_goals, chain.root_offsets)
    else:  # one finger: no spread to align; keep the stick where it is at the hand's neutral posture
        aim = chain.stick_in_palm
    target = Target.upright(finger_goals.mean(axis=0) - thumb_goal, axis=aim, body_axis=chain.stick)

    def chain_budget() -> float | None:  # a quarter of what is left for each virtual-chain search
        return None if deadline is None else max(0.25 * (deadline - time.perf_counter()), 1e-4)

    vres = solve(
        chain.robot,
        target,
        max_solutions=candidates,
        seed=stream.next_seed(),
        time_limit=chain_budget(),
    )
    if not vres.reached:  # the mean finger cannot reach the mean goal: take its nearest postures
        vres = solve(
            chain.robot,
            target,
            max_solutions=candidates,
            preset=APPROXIMATE_CHAIN,
            seed=stream.next_seed(),
            time_limit=chain_budget(),
        )
    options = list(vres.solutions) or [vres.best]
    grasper = _Grasper(hand, goals, obj, tolerance, stream, deadline)
    best = None
    for sol in options:
        theta = chain.robot.theta_from_q(sol.q)
        wrist = chain.wrist(theta, thumb_goal)
        q = chain.hand_configuration(hand, theta)
        q, wrist, errors, report = grasper.attempt(q, wrist)
        key = grasper.key(errors, report)
        if best is None or key < best[0]:
            best = (key, q, wrist, errors, report, theta)
        if key[:2] == (False, False) or grasper.out_of_time():
            break
    # where the mean finger is a poor model of the goals, restart from nearby wrists
    # (every other restart also moves the thumb and palm joints, which the fingers'
    # stage keeps from the virtual chain)
    restart = np.random.default_rng(stream.next_seed())
    span = hand.upper - hand.lower
    own = np.array(
        [hand.model.joints[j].idx_q for j in (*chain.hand_thumb, *chain.hand_palm)], dtype=int
    )
    for k in range(restarts):
        if best[0][:2] == (False, False) or grasper.out_of_time():
            break
        _, q0, w0, *_, theta = best
        nudge = pin.Motion(restart.normal(scale=0.01, size=3), restart.normal(scale=0.4, size=3))
        q0 = q0.copy()
        if k % 2 and own.size:
            q0[own] = np.clip(
                q0[own] + restart.normal(scale=0.25, size=own.size) * span[own],
                hand.lower[own],
                hand.upper[own],
            )
        q, wrist, errors, report = grasper.attempt(q0, pin.exp6(nudge) * w0, rounds=2)
        key = grasper.key(errors, report)
        if key < best[0]:
            best = (key, q, wrist, errors, report, theta)
    # still not there: search the whole hand with the wrist at once (the slow, general way),
    # as a few short searches with their own seeds: in this many dimensions the first
    # seeds of one search decide much, so several short ones are surer than one long one
    if best[0][:2] != (False, False) and not grasper.out_of_time():
        budget = fallback_time
        if deadline is not None:
            budget = min(fallback_time, deadline - time.perf_counter())
        stop = time.perf_counter() + budget
        for _ in range(FALLBACK_SEARCHES):
            left = stop - time.perf_counter()
            if left <= 0 or best[0][:2] == (False, False):
                break
            q, wrist = whole_hand_search(
                grasper,
                seed=stream.next_seed(),
                time_limit=min(left, budget / FALLBACK_SEARCHES),
                start=(best[1], best[2]),
            )
            errors, report = grasper.errors(q, wrist), grasper.collisions(q, wrist)
            key = grasper.key(errors, report)
            if key < best[0]:
                best = (key, q, wrist, errors, report, best[5])
    _, q, wrist, errors, report, theta = best
    virtual = VirtualGrasp(chain, theta, target, vres, thumb_goal, aim)
    return GraspResult(
        q=q,
        wrist=wrist,
        fingertip_errors=errors,
        reached=bool(np.max(errors) <= tolerance),
        collision_free=report.free,
        collisions=report.collisions,
        goals=goals,
        tips=hand.tips,
        virtual=virtual,
        elapsed=time.perf_counter() - began,
    )
