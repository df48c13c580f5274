r"""
Time-resolved verification of pushes under pose and friction uncertainty (MuJoCo).

Each candidate push is simulated from N perturbed start poses and fixel
frictions in the planar model of :mod:`seating_planner.execution.mujoco_model`, held
(a constant force) or struck (an impulse, then coasting), until the part is
at rest, has left the fixture, or the time runs out; a rollout succeeds when
the part ends seated and at rest (gaps against the modelled outline).  Pushes
get a success rate and its 95 % Wilson lower bound, and are ranked by the
bound.  See ``doc/verification.md``.
:mod:`mujoco` is imported only when a verification runs.
"""

from collections import Counter
import copy
from dataclasses import dataclass, field
import math
import time
from typing import Any, Callable, List, Optional, Sequence, Tuple, Union

import numpy as np

from seating_planner.dynamics.model import Fixel, Part
from seating_planner.errors import InvalidInputError
from seating_planner.execution.mujoco_model import build_mujoco_model, outline_gaps
from seating_planner.execution.tip import Line, plan_line, TipExecution
from seating_planner.geometry import cross2, to_part

#: Time scale of a held push [s]: the force is ``m * size / HOLD_TIME_SCALE**2``, which
#: moves a free part by half its size in one time scale (a held push from rest is
#: scale-free: force k F traces the same path as F with time scaled by 1 / sqrt(k)).
HOLD_TIME_SCALE = 0.5
#: Simulated time limit of a rollout [s].
MAX_TIME = 5.0
#: Steps simulated between two checks of the rollouts (0.25 s at 1 ms).
CHUNK_STEPS = 250
#: A part is at rest when every point within the part size moves slower than this,
#: times size / HOLD_TIME_SCALE (soft contacts creep by about 1e-5 of that).
REST_RTOL = 2e-4
#: Steps at the end of a chunk over which the part must stay at rest.
REST_STEPS = 50
#: A part has left the fixture when it is farther from the goal pose (the origin of the
#: fixture frame) than LEAVE_FACTOR times its start distance plus LEAVE_RTOL times its
#: size, or turned from the goal by more than LEAVE_FACTOR times its start angle plus
#: LEAVE_ANGLE [rad]: a held push that seats brings the part towards the goal.
LEAVE_FACTOR = 2.0
LEAVE_RTOL = 0.05
LEAVE_ANGLE = 0.05
#: Rollouts per candidate in the screening stage (the best ``verify.candidates`` then
#: get the full number).
SCREEN_ROLLOUTS = 8
#: Screening races: a candidate's first RACE_ROLLOUTS screening draws come first, and
#: only a candidate that seats in at least RACE_MIN_SEATED of them gets the rest of its
#: screening draws (one that seats in at most 1 of 4 could reach 5 / 8 at best; a push
#: that seats in 0.9 of all draws is dropped so with probability 0.004).
RACE_ROLLOUTS = 4
RACE_MIN_SEATED = 2
#: At most this many candidates are screened (in the order given, which covers the
#: boundary early): with a tip, the top push of 48 seats within 0.03 of that of 192 in
#: the independent oracle on the shipped scenarios (benchmarks/study_search_quality.py).
MAX_SCREENED = 48
#: Refinement: rounds of local search after screening, and how many of the best
#: screened pushes get neighbours in each round.
REFINE_ROUNDS = 3
REFINE_TOP = 3
#: Confirmation: this many of the best fully verified pushes get N more rollouts on
#: fresh draws (2 N in all), so that the top push is chosen, and its rate claimed,
#: on more than the N rollouts it may have been lucky on.
CONFIRM_TOP = 4
#: Top-up: rounds in which pushes ranked among the ``keep`` best with only their screening
#: rollouts get the rest of their N.
TOP_UP_ROUNDS = 3
#: Directions within this [rad] count as the same in the neighbourhood tie-break.
POOL_ANGLE = 0.05
#: Redraws allowed per perturbed start before giving up.
MAX_REDRAWS = 1000
#: Two-sided 95 % normal quantile of the Wilson bound.
WILSON_Z = 1.959963984540054


@dataclass(frozen=True)
class VerifyProgress:
    """
    Progress of a verification, passed to the ``progress`` callback after every batch.

    Attributes
    ----------
    candidates_checked : int
        Candidates with all their rollouts of the current stage done.
    candidates_total : int
        Candidates in the verification (screened ones included).
    rollouts_done, rollouts_total : int
        Rollouts finished, and planned for all stages (an upper bound).
    best : PushPoint or None
        Best push so far by ``success_lower`` (None before the first finishes).

    """

    candidates_checked: int
    candidates_total: int
    rollouts_done: int
    rollouts_total: int
    best: Optional[object] = None


@dataclass(frozen=True)
class PushSpec:
    """
    One push to verify: part-frame point and direction, and the size of the push.

    Attributes
    ----------
    point : numpy.ndarray
        ``(2,)`` part frame [m].
    direction : numpy.ndarray
        ``(2,)`` unit, part frame.
    magnitude : float
        Held force [N] (hold) or impulse [N s] (strike).

    """

    point: np.ndarray
    direction: np.ndarray
    magnitude: float


@dataclass
class RolloutOutcome:
    """
    The end of one rollout.

    Attributes
    ----------
    kind : str
        ``'seated'``, ``'jammed'``, ``'left'`` or ``'moving'``.
    time : float
        Simulated time when it ended [s] (seated: at rest from then on).
    gaps : numpy.ndarray
        ``(k,)`` final gaps [m] (NaN: the fixel's ray misses the part).
    pose : numpy.ndarray
        ``(3,)`` final pose.
    draw : int
        Index of the perturbed start it ran from (:func:`draw_perturbations`; -1: a
        start given by the caller).
    tip : numpy.ndarray or None
        ``(2,)`` final position of the tip (its centre, or the plate's front face),
        fixture frame; None for an applied force.

    """

    kind: str
    time: float
    gaps: np.ndarray
    pose: np.ndarray
    draw: int = -1
    tip: Optional[np.ndarray] = None


@dataclass(frozen=True)
class Perturbations:
    """
    The perturbed starts: poses ``(n, 3)``, fixel friction ``(n, k)``, pusher friction ``(n,)``.

    Row j is the same for every candidate (common random numbers: candidates
    are compared on the same draws).
    """

    poses: np.ndarray
    friction: np.ndarray
    pusher_friction: np.ndarray


@dataclass
class PushStats:
    """Rollout outcomes of one push so far, in draw order (draws 0, 1, ..., n - 1)."""

    outcomes: List[RolloutOutcome] = field(default_factory=list)

    @property
    def n(self) -> int:
        """Rollouts finished."""
        return len(self.outcomes)

    @property
    def seated(self) -> int:
        """Rollouts that seated."""
        return sum(o.kind == 'seated' for o in self.outcomes)


def wilson_lower(successes: int, n: int, z: float = WILSON_Z) -> float:
    r"""
    Return the Wilson score lower bound of a binomial proportion.

    .. math::

        \frac{\hat p + \frac{z^2}{2n} - z\sqrt{\frac{\hat p (1 - \hat p)}{n}
        + \frac{z^2}{4 n^2}}}{1 + z^2 / n}, \qquad \hat p = s / n

    (NaN for n = 0).
    """
    if n <= 0:
        return math.nan
    p = successes / n
    z2 = z * z
    centre = p + z2 / (2 * n)
    spread = z * math.sqrt(p * (1.0 - p) / n + z2 / (4 * n * n))
    return max(0.0, (centre - spread) / (1.0 + z2 / n))


def hold_force(part: Part) -> float:
    """Return the held force magnitude [N]: ``m * size / HOLD_TIME_SCALE**2``."""
    return float(part.mass) * float(part.boundary.scale) / HOLD_TIME_SCALE ** 2


def draw_perturbations(part: Part, fixels: Sequence[Fixel], n: int,
                       pose_uncertainty: Sequence[float], friction_uncertainty: float,
                       seed: int, pusher_friction: float = 0.0,
                       pusher_uncertainty: float = 0.0) -> Perturbations:
    r"""
    Draw n perturbed starts: pose :math:`q_0 + U(\pm u)`, friction :math:`\mu_i (1 + U(\pm f))`.

    The pusher's friction is perturbed the same way by ``pusher_uncertainty``.
    The uniform draws are a scrambled Sobol sequence in the ``3 + k``
    dimensions (``3 + k + 1`` with a pusher uncertainty; randomised
    quasi-Monte Carlo: each draw is uniform, and a seat rate estimated from
    them varies less between seeds than from independent draws, so that
    choosing the best of many pushes on the same draws overfits them less).
    A pose that puts a fixel inside the part is skipped for the next point of
    the sequence (at most :data:`MAX_REDRAWS` points per start).
    Deterministic for a seed.

    Raises
    ------
    InvalidInputError
        No admissible pose found (``verify.pose_uncertainty``).

    """
    from scipy.stats import qmc
    u = np.asarray(pose_uncertainty, dtype=float)
    base = np.asarray(part.pose, dtype=float)
    positions = np.array([f.position for f in fixels], dtype=float)
    mu = np.array([f.friction for f in fixels], dtype=float)
    extra = 1 if pusher_uncertainty > 0.0 else 0
    dims = 3 + len(fixels) + extra
    sampler = qmc.Sobol(d=dims, scramble=True, seed=np.random.default_rng(seed))
    block = 1 << max(1, int(math.ceil(math.log2(max(n, 2)))))
    accepted: List[np.ndarray] = []
    tried = 0
    while len(accepted) < n:
        if tried >= MAX_REDRAWS * max(n, 1):
            raise InvalidInputError(
                f'no start pose within the uncertainty keeps every fixel outside the part '
                f'after {tried} draws', field='verify.pose_uncertainty')
        for x in 2.0 * sampler.random(block) - 1.0:
            pose = base + x[:3] * u
            if not any(part.boundary.contains(p) for p in to_part(pose, positions)):
                accepted.append(x)
                if len(accepted) == n:
                    break
        tried += block
    draws = np.array(accepted).reshape(n, dims)
    poses = base + draws[:, :3] * u
    scale = 1.0 + draws[:, 3:3 + len(fixels)] * float(friction_uncertainty)
    pusher = np.full(n, float(pusher_friction))
    if extra:
        pusher = np.maximum(pusher * (1.0 + draws[:, -1] * float(pusher_uncertainty)), 0.0)
    return Perturbations(poses=poses, friction=np.maximum(mu * scale, 0.0),
                         pusher_friction=pusher)


def _rotation(theta: float) -> np.ndarray:
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s], [s, c]])


def push_wrench(spec: PushSpec, pose: Sequence[float]) -> np.ndarray:
    r"""
    Return the push at ``pose``, fixture frame: :math:`(f R \hat d,\; R p \times f R \hat d)`.

    The point and direction move with the part (the robot pushes the planned
    point of the part along the planned direction relative to it).
    """
    rot = _rotation(float(pose[2]))
    r = rot @ spec.point
    force = spec.magnitude * (rot @ spec.direction)
    return np.array([force[0], force[1], float(cross2(r, force))])


class RolloutEngine:
    """
    Runs batches of rollouts of pushes on one part model (imports :mod:`mujoco`).

    Parameters
    ----------
    part : Part
        A body with a boundary.
    fixels : sequence of Fixel
    mode : str
        ``'hold'`` or ``'strike'``.
    seat_tolerance : float
        Gaps up to this [m] count as seated.
    nthread : int
        Threads of :mod:`mujoco.rollout`.
    tip : TipExecution or None
        The robot's tip (:mod:`seating_planner.execution.tip`): each push moves it along its line,
        planned at the part's start pose and fixed in the fixture frame, from clear of the
        part; None: the push is a force fixed to a point of the part (:func:`push_wrench`).

    """

    def __init__(self, part: Part, fixels: Sequence[Fixel], mode: str, seat_tolerance: float,
                 nthread: int = 2, tip: Optional[TipExecution] = None) -> None:
        """Compile the model and start the thread pool."""
        import mujoco
        from mujoco import rollout
        self._mujoco = mujoco
        self.part = part
        self.fixels = tuple(fixels)
        self.mode = mode
        self.tol = float(seat_tolerance)
        self.size = float(part.boundary.scale)
        self.tip = tip
        self.built = build_mujoco_model(
            part.boundary, part.mass, part.inertia, self.fixels,
            tip=None if tip is None else (tip.shape, tip.size),
            lateral_stiffness=None if tip is None else tip.lateral_stiffness)
        self.model = self.built.model
        self.nq, self.nv = int(self.model.nq), int(self.model.nv)
        self.nthread = max(1, int(nthread))
        self._datas = [mujoco.MjData(self.model) for _ in range(self.nthread)]
        self._pool = rollout.Rollout(nthread=self.nthread)
        self._models: dict = {}
        self._slots: list = []
        self._lines: dict = {}
        self._spec = int(mujoco.mjtState.mjSTATE_FULLPHYSICS)
        self.nstate = int(mujoco.mj_stateSize(self.model, self._spec))
        self.v_rest = REST_RTOL * self.size / HOLD_TIME_SCALE
        positions = np.array([f.position for f in self.fixels], dtype=float)
        normals = np.array([f.normal for f in self.fixels], dtype=float)
        outline = self.built.outline
        self.gaps = lambda pose: outline_gaps(outline, pose, positions, normals)

    def close(self) -> None:
        """Stop the thread pool."""
        self._pool.close()

    def __enter__(self) -> 'RolloutEngine':
        """Return self."""
        return self

    def __exit__(self, *exc) -> None:
        """Stop the thread pool."""
        self.close()

    def line(self, spec: PushSpec) -> Line:
        """Return the tip's line of ``spec``: planned at the part's start pose, fixture frame."""
        key = (spec.point.tobytes(), spec.direction.tobytes())
        line = self._lines.get(key)
        if line is None:
            pose = np.asarray(self.part.pose, dtype=float)
            rot = _rotation(float(pose[2]))
            outline = self.built.outline @ rot.T + pose[:2]
            line = plan_line(self.tip, self.size, rot @ spec.point + pose[:2],
                             rot @ spec.direction, outline, self.fixels)
            self._lines[key] = line
        return line

    def model_for(self, key: int, friction: np.ndarray, spec: Optional[PushSpec] = None,
                  pusher_friction: float = 0.0, slot: Optional[int] = None):
        """
        Return a copy of the model with the fixels' friction set (kept per draw ``key``).

        With a tip, the copy also carries the push: the tip's line, its damping (the
        approach speed limit) and the pusher's friction.  Each rollout of a batch has
        its own copy: ``slot`` names it (copies are kept and set again for the next
        batch; every field a push sets is set each time), None a new one.
        """
        if self.tip is None:
            model = self._models.get(key)
            if model is None:
                model = self._copy(friction)
                self._models[key] = model
            return model
        if slot is None:
            model = self._copy(friction)
        else:
            while len(self._slots) <= slot:
                self._slots.append(copy.copy(self.model))
            model = self._slots[slot]
            self._set_friction(model, friction)
        body = self.built.tip
        line = self.line(spec)
        angle = math.atan2(float(line.direction[1]), float(line.direction[0]))
        model.body_pos[body.body] = (line.start[0], line.start[1], 0.0)
        model.body_quat[body.body] = (math.cos(0.5 * angle), 0.0, 0.0, math.sin(0.5 * angle))
        model.dof_damping[body.dof] = spec.magnitude / self.tip.approach_speed
        model.geom_friction[body.geom, 0] = pusher_friction
        return model

    def _copy(self, friction: np.ndarray):
        model = copy.copy(self.model)
        self._set_friction(model, friction)
        return model

    def _set_friction(self, model, friction: np.ndarray) -> None:
        for geom, mu in zip(self.built.fixel_geoms, friction):
            model.geom_friction[geom, 0] = mu

    def initial(self, spec: PushSpec, pose: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        """Return the initial state and the applied generalized force of a rollout."""
        state = np.zeros(self.nstate)
        state[1:4] = pose
        velocity = np.asarray(self.part.velocity, dtype=float)
        vel = 1 + self.nq
        control = np.zeros(self.nv)
        if self.tip is not None:
            state[vel:vel + 3] = velocity
            control[self.built.tip.dof] = spec.magnitude
            return state, control
        wrench = push_wrench(spec, pose)
        if self.mode == 'strike':
            mass = np.array([self.part.mass, self.part.mass, self.part.inertia])
            state[vel:vel + 3] = velocity + wrench / mass
            return state, control
        state[vel:vel + 3] = velocity
        control[:3] = wrench
        return state, control

    def run(self, jobs: Sequence[tuple],
            should_continue: Callable[[int], bool] = lambda done: True,
            record: bool = False) -> Tuple[List[Optional[RolloutOutcome]], list]:
        """
        Run rollouts to their end, a chunk of steps at a time.

        Parameters
        ----------
        jobs : sequence of (PushSpec, key, pose, friction[, pusher_friction])
            ``key`` names the friction draw (its model copy is reused without a tip).
        should_continue : callable
            Called after every chunk with the number of rollouts finished so far;
            False stops the batch (unfinished rollouts give None).
        record : bool
            Also return every rollout's states' ``qpos``, one per step.

        Returns
        -------
        (list of RolloutOutcome or None, list of numpy.ndarray)

        """
        mujoco = self._mujoco
        n = len(jobs)
        states = np.zeros((n, self.nstate))
        controls = np.zeros((n, 1, self.nv))
        models, lines = [], []
        for i, job in enumerate(jobs):
            spec, key, pose, friction = job[:4]
            pusher = float(job[4]) if len(job) > 4 else 0.0
            states[i], controls[i, 0] = self.initial(spec, pose)
            models.append(self.model_for(key, friction, spec, pusher, slot=i))
            lines.append(self.line(spec) if self.tip is not None else None)
        start = states[:, 1:4].copy()
        contact = np.array([np.inf if line is None else line.contact for line in lines])
        outcomes: List[Optional[RolloutOutcome]] = [None] * n
        qpos = slice(1, 1 + self.nq)
        paths = [[states[i, qpos].copy()] for i in range(n)] if record else []
        active = np.arange(n)
        steps = 0
        max_steps = int(round(MAX_TIME / self.model.opt.timestep))
        dt = float(self.model.opt.timestep)
        done = 0
        while len(active) and steps < max_steps:
            nstep = min(CHUNK_STEPS, max_steps - steps)
            out, _ = self._pool.rollout(
                [models[i] for i in active], self._datas, states[active], controls[active],
                control_spec=int(mujoco.mjtState.mjSTATE_QFRC_APPLIED), nstep=nstep)
            steps += nstep
            last = steps >= max_steps
            ending = self._may_end(out, start[active], contact[active]) | last
            still = []
            for row, i in enumerate(active):
                traj = out[row]
                if record:
                    paths[i].append(traj[:, qpos].copy())
                states[i] = traj[-1]
                result = self._classify(traj, start[i], steps * dt, last, dt, lines[i]) \
                    if ending[row] else None
                if result is None:
                    still.append(i)
                else:
                    outcomes[i] = result
                    done += 1
            active = np.array(still, dtype=int)
            if len(active) and not should_continue(done):
                break
        if record:
            paths = [np.vstack(p) for p in paths]
        return outcomes, paths

    def tip_position(self, line: Line, qpos: np.ndarray) -> np.ndarray:
        """Return the tip's position(s), fixture frame, from ``qpos`` rows ``(..., nq)``."""
        body = self.built.tip
        qpos = np.asarray(qpos, dtype=float)
        along = qpos[..., 3]
        out = line.start + along[..., None] * line.direction
        if body.lateral_dof is not None:
            across = np.array([-line.direction[1], line.direction[0]])
            out = out + qpos[..., 4][..., None] * across
        return out

    def _may_end(self, out: np.ndarray, start: np.ndarray, contact: np.ndarray) -> np.ndarray:
        """
        Return which rollouts of a chunk ``out (n, steps, state)`` may have ended.

        The tests of :meth:`_classify` (left, or at rest over the last REST_STEPS),
        for the whole batch at once and with a margin of 1e-9, so that only these
        rows need :meth:`_classify`.
        """
        slack = 1.0 - 1e-9
        pose = out[:, -1, 1:4]
        far_limit, turn_limit = self._leave_limits(start)
        far = np.hypot(pose[:, 0], pose[:, 1]) > slack * far_limit
        turned = np.abs(pose[:, 2]) > slack * turn_limit
        tail = out[:, -REST_STEPS:]
        speed = self._speed(tail)
        if self.tip is not None:
            held = out[:, -1, 4] <= contact + 2.0 * self.size
            speed = np.where(held[:, None], np.maximum(speed, self._tip_speed(tail)), speed)
        resting = np.all(speed * slack < self.v_rest, axis=1)
        return far | turned | resting

    def _speed(self, traj: np.ndarray) -> np.ndarray:
        """Return the part's speed bound ``|v| + |omega| size`` of states ``(..., state)``."""
        vel = traj[..., 1 + self.nq:1 + self.nq + 3]
        return np.hypot(vel[..., 0], vel[..., 1]) + np.abs(vel[..., 2]) * self.size

    def _tip_speed(self, traj: np.ndarray) -> np.ndarray:
        """Return the tip's speed along its line of states ``(..., state)``."""
        return np.abs(traj[..., 1 + self.nq + self.built.tip.dof])

    def _leave_limits(self, start: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        """Return the distance from the goal [m] and the turn [rad] past which a part left."""
        return (LEAVE_FACTOR * np.hypot(start[..., 0], start[..., 1]) + LEAVE_RTOL * self.size,
                LEAVE_FACTOR * np.abs(start[..., 2]) + LEAVE_ANGLE)

    def _classify(self, traj: np.ndarray, start: np.ndarray, t_end: float, last: bool,
                  dt: float, line: Optional[Line] = None) -> Optional[RolloutOutcome]:
        pose = traj[-1, 1:4]
        tip = None if line is None else self.tip_position(line, traj[-1, 1:1 + self.nq])
        far_limit, turn_limit = self._leave_limits(start)
        if np.hypot(pose[0], pose[1]) > far_limit or abs(pose[2]) > turn_limit:
            return RolloutOutcome('left', t_end, np.full(len(self.fixels), np.nan), pose.copy(),
                                  tip=tip)
        speed = self._speed(traj)
        if line is not None:
            # the part is at rest once the tip is too, or has gone past it (slipped off)
            passed = traj[-1, 4] > line.contact + 2.0 * self.size
            if not passed:
                speed = np.maximum(speed, self._tip_speed(traj))
        resting = bool(np.all(speed[-REST_STEPS:] < self.v_rest))
        if not resting and not last:
            return None
        gaps = self.gaps(pose)
        if not resting:
            return RolloutOutcome('moving', t_end, gaps, pose.copy(), tip=tip)
        fast = np.nonzero(speed >= self.v_rest)[0]
        t_rest = t_end - dt * (len(speed) - (fast[-1] + 1 if len(fast) else 0))
        if np.all(np.isfinite(gaps)) and np.all(gaps <= self.tol):
            return RolloutOutcome('seated', t_rest, gaps, pose.copy(), tip=tip)
        if not np.any(np.isfinite(gaps) & (gaps <= self.tol)):
            return RolloutOutcome('left', t_rest, gaps, pose.copy(), tip=tip)
        return RolloutOutcome('jammed', t_rest, gaps, pose.copy(), tip=tip)


def describe_failure(outcomes: Sequence[RolloutOutcome], tol: float) -> str:
    """
    Return the most frequent failure of a push, in words (``'seated'`` if none failed).

    A jam names the contacts (1-based, fixel order) that hold the part and the
    median width of each open gap, e.g. ``'jammed: contacts 1, 2 hold, gap 3
    open 4.2 mm (5 of 32 rollouts)'``.
    """
    failures = [o for o in outcomes if o.kind != 'seated']
    if not failures:
        return 'seated' if outcomes else ''
    keys = []
    for o in failures:
        if o.kind == 'jammed':
            closed = tuple(int(i) for i in np.nonzero(np.isfinite(o.gaps) & (o.gaps <= tol))[0])
            keys.append(('jammed', closed))
        else:
            keys.append((o.kind, ()))
    (kind, closed), count = Counter(keys).most_common(1)[0]
    tail = f' ({count} of {len(outcomes)} rollouts)'
    if kind == 'left':
        return 'left the fixture' + tail
    if kind == 'moving':
        return f'still moving after {MAX_TIME:g} s' + tail
    group = [o for o, key in zip(failures, keys) if key == (kind, closed)]
    gaps = np.array([o.gaps for o in group])
    k = gaps.shape[1]
    open_ = [i for i in range(k) if i not in closed]
    widths = [np.nanmedian(gaps[:, i]) * 1e3 for i in open_]
    holds = ', '.join(str(i + 1) for i in closed)
    word = 'contact' if len(closed) == 1 else 'contacts'
    gap_word = 'gap' if len(open_) == 1 else 'gaps'
    opened = ', '.join(str(i + 1) for i in open_)
    sizes = ', '.join('n/a' if not math.isfinite(w) else f'{w:.3g}' for w in widths)
    return f'jammed: {word} {holds} hold, {gap_word} {opened} open {sizes} mm' + tail


@dataclass
class PushTrial:
    """
    One push of a verification: what it is, and the rollouts it has had.

    The trial owns its statistics: whatever list it sits in, ``stats`` are the
    rollouts of ``spec`` and of nothing else.

    Attributes
    ----------
    spec : PushSpec
        The push simulated.
    label : object
        The caller's name for the push (:func:`.verified_plan.verify_plan`: its
        candidate and the push point it reports), carried along untouched.
    stats : PushStats
        Rollouts of ``spec`` on draws 0 .. n - 1 (a stage stopped before all of a
        push's rollouts finished adds none of them).
    pooled : float
        Seat rate pooled with the neighbours' (:func:`pooled_rates`; NaN until the run ends).

    """

    spec: PushSpec
    label: Any = None
    stats: PushStats = field(default_factory=PushStats)
    pooled: float = math.nan


@dataclass
class VerificationRun:
    """
    What :func:`verify_pushes` returns: the pushes with their rollouts, and how the run ended.

    ``trials`` holds every push given (in the order given, screened or not),
    then the refinements in the order they were made.
    """

    trials: List[PushTrial]
    cancelled: bool = False
    budget_reached: bool = False
    rollouts_done: int = 0


def verify_pushes(part: Part, fixels: Sequence[Fixel],
                  pushes: Sequence[Union[PushSpec, PushTrial]],
                  rollouts: int, pose_uncertainty: Sequence[float],
                  friction_uncertainty: float, mode: str, seat_tolerance: float,
                  keep: int, seed: int = 0,
                  progress: Optional[Callable[[int, int, int, int, List[PushTrial]], None]] = None,
                  should_stop: Optional[Callable[[], bool]] = None,
                  deadline: Optional[float] = None,
                  neighbours: Optional[Callable[[PushTrial, int],
                                                Sequence[Union[PushSpec, PushTrial]]]] = None,
                  pool_radius: float = 0.0, threads: int = 2,
                  tip: Optional[TipExecution] = None, pusher_friction: float = 0.0,
                  pusher_uncertainty: float = 0.0,
                  max_screened: Optional[int] = None) -> VerificationRun:
    """
    Roll out every push ``rollouts`` times under uncertainty (screening first).

    With more than ``keep`` pushes, each is first screened with
    :data:`SCREEN_ROLLOUTS` rollouts (at most ``max_screened`` pushes, in
    the order given; the others stay in the run without rollouts), as a race:
    only a push that seats in :data:`RACE_MIN_SEATED` of its first
    :data:`RACE_ROLLOUTS` gets the rest of them.  Then, for
    :data:`REFINE_ROUNDS` rounds, the :data:`REFINE_TOP` best screened pushes
    get their ``neighbours`` screened too (a local search: seat rates change
    within millimetres along a boundary).  Then the ``keep`` best by Wilson
    lower bound get the remaining rollouts, and the :data:`CONFIRM_TOP` best
    of those N more on fresh draws (against the winner's curse of picking the
    best of many noisy rates).  Last, for up to :data:`TOP_UP_ROUNDS` rounds,
    a screened push that now ranks among the ``keep`` best gets the rest of
    its N rollouts.  Rollout j of every push starts from the same
    perturbed draw j, so a push with n rollouts ran on draws 0 .. n - 1 of
    ``draw_perturbations(part, fixels, n, pose_uncertainty,
    friction_uncertainty, seed)``, whatever else the run held.  Ties of the
    bound are broken by the pooled seat rate of the push and its neighbours
    (points within ``pool_radius``, directions within :data:`POOL_ANGLE`): on
    the same draws, a push in the middle of a robust stretch of boundary is
    preferred to one at its edge.

    Parameters
    ----------
    part, fixels
        The scenario's part (at its start pose) and fixels.
    pushes : sequence of PushSpec or PushTrial
        Candidate pushes, in order of preference (a bare PushSpec is labelled with
        its index).
    rollouts : int
        N > 0.
    pose_uncertainty, friction_uncertainty
        +- uniform bounds.
    mode : str
        ``'hold'`` or ``'strike'``.
    seat_tolerance : float
        [m].
    keep : int
        Pushes that get all N rollouts.
    seed : int
        Seed of the perturbation draws.
    progress : callable, optional
        ``progress(checked, total, done, planned, trials)`` after every batch.
    should_stop : callable, optional
        Polled between batches; True stops at once (``cancelled``).
    deadline : float, optional
        A ``time.perf_counter()`` value; the run stops there (``budget_reached``).
    neighbours : callable, optional
        ``neighbours(trial, round)`` returns pushes near ``trial`` (appended to the
        run's trials).
    pool_radius : float
        [m] neighbourhood of the tie-break (0: none).
    threads : int
        Threads of :mod:`mujoco.rollout` (the results do not depend on it).
    tip : TipExecution or None
        The robot's tip (:class:`RolloutEngine`); None: a force fixed to the part.
    pusher_friction, pusher_uncertainty : float
        The tip's friction and its +- relative uniform error (drawn with the others).
    max_screened : int, optional
        Screening cap (default :data:`MAX_SCREENED`).

    Returns
    -------
    VerificationRun

    """
    trials = [_as_trial(p, i) for i, p in enumerate(pushes)]
    run = VerificationRun(trials=trials)
    screening = len(trials) > keep
    cap = MAX_SCREENED if max_screened is None else int(max_screened)
    count = min(len(trials), cap) if screening else len(trials)
    if not count:
        return run
    confirm = min(CONFIRM_TOP, keep, count) if count > 1 else 0
    draws = draw_perturbations(part, fixels, rollouts * (2 if confirm else 1),
                               pose_uncertainty, friction_uncertainty, seed,
                               pusher_friction, pusher_uncertainty)
    screen = min(rollouts, SCREEN_ROLLOUTS) if screening else rollouts
    refine = REFINE_ROUNDS if screening and neighbours is not None else 0
    planned = (count + refine * REFINE_TOP * 4) * screen + \
        (min(keep, count) * (rollouts - screen) if screening else 0) + confirm * rollouts
    finished = [0]

    def halt() -> bool:
        if should_stop is not None and should_stop():
            run.cancelled = True
        elif deadline is not None and time.perf_counter() > deadline:
            run.budget_reached = True
        return run.cancelled or run.budget_reached

    with RolloutEngine(part, fixels, mode, seat_tolerance, nthread=threads,
                       tip=tip) as engine:
        def stage(batch: Sequence[PushTrial], first: int, last: int) -> None:
            jobs = [(trial.spec, j, draws.poses[j], draws.friction[j],
                     draws.pusher_friction[j])
                    for trial in batch for j in range(first, last)]
            if not jobs or halt():
                return

            def tick(done: int) -> bool:
                if progress is not None:
                    progress(sum(t.stats.n >= last for t in trials), len(trials),
                             finished[0] + done, planned, trials)
                return not halt()

            outcomes, _ = engine.run(jobs, tick)
            width = last - first
            for k, trial in enumerate(batch):
                mine = outcomes[k * width:(k + 1) * width]
                finished[0] += sum(o is not None for o in mine)
                if all(o is not None for o in mine):   # a stage counts whole or not at all
                    for j, outcome in zip(range(first, last), mine):
                        outcome.draw = j
                        trial.stats.outcomes.append(outcome)
            if progress is not None:
                progress(sum(t.stats.n >= last for t in trials), len(trials), finished[0],
                         planned, trials)

        def best(limit: int, least: int = 1) -> List[PushTrial]:
            pooled = pooled_rates([t.spec for t in trials], [t.stats for t in trials],
                                  pool_radius)
            order = sorted((i for i in range(len(trials)) if trials[i].stats.n >= least),
                           key=lambda i: (-_lower(trials[i].stats), -pooled[i], i))
            return [trials[i] for i in order[:limit]]

        def in_order(batch: Sequence[PushTrial]) -> List[PushTrial]:
            rank = {id(t): i for i, t in enumerate(trials)}
            return sorted(batch, key=lambda t: rank[id(t)])

        def screen_stage(batch: Sequence[PushTrial]) -> None:
            first = min(RACE_ROLLOUTS, screen) if screening else screen
            stage(batch, 0, first)
            if first < screen:
                stage([t for t in batch if t.stats.n == first and
                       t.stats.seated >= RACE_MIN_SEATED], first, screen)

        screen_stage(trials[:count])
        for round_ in range(refine):
            if run.cancelled or run.budget_reached:
                break
            first = len(trials)
            for trial in best(REFINE_TOP):
                if trial.stats.seated == 0:
                    continue
                trials.extend(_as_trial(p, len(trials) + i)
                              for i, p in enumerate(neighbours(trial, round_)))
            screen_stage(trials[first:])
        if screening and rollouts > screen and not (run.cancelled or run.budget_reached):
            stage(in_order(best(keep, least=screen)), screen, rollouts)
        if confirm and not (run.cancelled or run.budget_reached):
            stage(in_order(best(confirm, least=rollouts)), rollouts, 2 * rollouts)
        for _ in range(TOP_UP_ROUNDS):
            # a screened push that now ranks among the best gets its N rollouts too: no
            # reported claim rests on the few draws it was picked on
            short = [t for t in best(keep) if t.stats.n < rollouts]
            if not short or run.cancelled or run.budget_reached:
                break
            for n in sorted({t.stats.n for t in short}):   # each from its own last draw
                stage(in_order([t for t in short if t.stats.n == n]), n, rollouts)
    run.rollouts_done = finished[0]
    for trial, rate in zip(trials, pooled_rates([t.spec for t in trials],
                                                [t.stats for t in trials], pool_radius)):
        trial.pooled = rate
    return run


def _as_trial(push: Union[PushSpec, PushTrial], index: int) -> PushTrial:
    """Return ``push`` as a trial of its own (a PushSpec is labelled ``index``)."""
    if isinstance(push, PushTrial):
        return push
    return PushTrial(spec=push, label=index)


def pooled_rates(specs: Sequence[PushSpec], stats: Sequence[PushStats],
                 radius: float) -> List[float]:
    r"""
    Return each push's seat rate pooled with its neighbours' (NaN without rollouts).

    Push j is a neighbour of push i when :math:`|p_j - p_i| \le` ``radius`` and
    their directions differ by at most :data:`POOL_ANGLE`; the pooled rate is
    :math:`\sum_j s_j / \sum_j n_j` over i and its neighbours.
    """
    n = len(stats)
    if n == 0:
        return []
    points = np.array([s.point for s in specs[:n]])
    dirs = np.array([s.direction for s in specs[:n]])
    seated = np.array([s.seated for s in stats], dtype=float)
    total = np.array([s.n for s in stats], dtype=float)
    out = []
    for i in range(n):
        near = (np.linalg.norm(points - points[i], axis=1) <= radius) & \
            (dirs @ dirs[i] >= math.cos(POOL_ANGLE))
        near[i] = True
        count = total[near].sum()
        out.append(float(seated[near].sum() / count) if count else math.nan)
    return out


def _lower(stats: PushStats) -> float:
    value = wilson_lower(stats.seated, stats.n)
    return -1.0 if math.isnan(value) else value


def summarize(stats: PushStats, tol: float) -> dict:
    """Return success_rate, success_lower, rollouts, outcome and hold_time of a push."""
    n = stats.n
    seated = [o.time for o in stats.outcomes if o.kind == 'seated']
    return {
        'success_rate': stats.seated / n if n else math.nan,
        'success_lower': wilson_lower(stats.seated, n),
        'rollouts': n,
        'outcome': describe_failure(stats.outcomes, tol),
        'hold_time': max(seated) if seated else math.nan,
    }


def simulate_push(part: Part, fixels: Sequence[Fixel], spec: PushSpec, mode: str,
                  seat_tolerance: float,
                  pose: Optional[Sequence[float]] = None,
                  friction: Optional[Sequence[float]] = None,
                  tip: Optional[TipExecution] = None,
                  pusher_friction: float = 0.0, with_tip: bool = False) -> tuple:
    """
    Simulate one push from the part's pose (or ``pose``) and return its end and its poses.

    Parameters
    ----------
    part, fixels, spec, mode, seat_tolerance
        As for :class:`RolloutEngine`.
    pose, friction : optional
        The start pose and the fixels' friction (default: the part's and the fixels').
    tip : TipExecution or None
        The robot's tip; its line is planned at the part's pose, not at ``pose``.
    pusher_friction : float
        The tip's friction.
    with_tip : bool
        Also return the tip's positions.

    Returns
    -------
    (RolloutOutcome, numpy.ndarray[, numpy.ndarray])
        The outcome and the ``(steps + 1, 3)`` poses, one per 1 ms step; with
        ``with_tip``, the tip's ``(steps + 1, 2)`` positions (empty without a tip).

    """
    start = np.asarray(part.pose if pose is None else pose, dtype=float)
    mu = np.array([f.friction for f in fixels] if friction is None else friction, dtype=float)
    with RolloutEngine(part, fixels, mode, seat_tolerance, nthread=1, tip=tip) as engine:
        outcomes, paths = engine.run([(spec, 0, start, mu, pusher_friction)], record=True)
        path = paths[0]
        tips = engine.tip_position(engine.line(spec), path) if tip is not None \
            else np.zeros((0, 2))
    if with_tip:
        return outcomes[0], path[:, :3], tips
    return outcomes[0], path[:, :3]
