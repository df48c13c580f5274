r"""
Ranked push points inside the pushing region (paper §5, "half line", and beyond).

The paper prefers boundary pieces whose wrench rays meet the seating set S in
a *half line*, "so that the magnitude and time of the push does not have to be
precisely controlled".  This module turns that preference, and two more
robustness margins, into a score for individual push points.

For a boundary point r (from the centre of mass, fixture frame) with unit
inward normal :math:`\hat{n}`, pushing along the normal with magnitude t applies
:math:`t\,w`, :math:`w = (\hat{n}, r \times \hat{n})` (eq 30), and

* **magnitude interval** :math:`[t_{min}, t_{max}] = \{t \ge 0 : t\,w \in S\}`
  (:math:`t_{max} = \infty` for a half line);
* **magnitude tolerance** :math:`m = \log(t_{max} / t_{min})`, the number of
  factors of e the magnitude may vary by (:math:`\infty` for a half line).  A
  zero lower bound is floored at :math:`10^{-3} t_{max}` (a push magnitude is
  not controlled better than to 0.1 % of the largest admissible one), so a
  finite interval from 0 gives :math:`m = \log 1000 \approx 6.9`;
* **angular margin** :math:`\delta \le \pi/2`, the largest angle such that every
  push direction within :math:`\pm\delta` of the normal still has a non-empty
  interval (it tolerates misalignment and pusher friction up to
  :math:`\tan\delta`);
* **position tolerance** p, the length of the contiguous *in* region centred
  on the point: twice the arc-length distance to the nearer end of its run of
  *in* pieces (runs continue across segment ends, and the whole boundary when
  it is all *in*, where p is the perimeter P).

Score
-----
A weighted sum of saturating terms, between 0 and 1:

.. math::

    \text{score} = 0.4\,(1 - e^{-\delta / 0.1}) + 0.3\,(1 - e^{-m / 1})
                 + 0.3\,(1 - e^{-p / (0.05 P)}),

so a point in the middle of a long *in* run with a half-line interval
(:math:`m = \infty`) scores above one at the edge of a short run with a narrow
interval.  Each term saturates: beyond about 0.3 rad, a factor of 20 in
magnitude and 15 % of the perimeter, more margin adds little.

Recommended impulse
-------------------
The representative magnitude is the geometric mean :math:`\sqrt{t_{min} t_{max}}`
of a finite interval (with the floor above), the middle of the interval on a
log scale; for a half line it is :math:`2 t_{min}`, or, when :math:`t_{min} = 0`,
the magnitude that gives the impulse the norm of the apex of S (the scale of
the least-effort impulse; 1 when the apex is the origin).  The recommended
impulse is that magnitude times w.
"""

from dataclasses import dataclass, field, fields, MISSING
import functools
import itertools
import math
from typing import List, Optional, Tuple

import numpy as np
import numpy.typing as npt

from seating_planner.checks import as_friction
from seating_planner.errors import InvalidInputError
from seating_planner.geometry import bezier_eval, Boundary, pose_matrix
from seating_planner.pushing.push_region import (
    ArcLengthTable, PushRegionResult, target_cone, TargetCone)
from seating_planner.sets.polyhedra import ImpulseSet

__all__ = ['PushPoint', 'rank_push_points', 'score_push_point', 'ANGLE_REF',
           'MAGNITUDE_REF', 'POSITION_REF', 'WEIGHTS', 'GRID_POINTS', 'MAGNITUDE_FLOOR',
           'MAX_RANKED_RUNS']

#: Reference angular margin of the score [rad].
ANGLE_REF = 0.1
#: Reference magnitude tolerance of the score (log ratio).
MAGNITUDE_REF = 1.0
#: Reference position tolerance of the score, as a fraction of the perimeter.
POSITION_REF = 0.05
#: Weights of the angular, magnitude and position terms.
WEIGHTS = (0.4, 0.3, 0.3)
#: Candidates per run of *in* pieces (evenly spaced in arc length, ends and midpoint included).
GRID_POINTS = 33

#: At most this many runs of *in* pieces are ranked: the longest ones (a region refined to
#: tiny pieces, e.g. by a time budget at a resolution of 1e-300, can have thousands of runs,
#: and ranking time grows with them; found by the long fuzz run).
MAX_RANKED_RUNS = 256
#: A zero lower magnitude bound is floored at this fraction of the upper bound.
MAGNITUDE_FLOOR = 1e-3

#: Partitions of at most this many pieces (a few runs, so candidates of a few kilobytes)
#: are memoised 256 at a time, larger ones 16 (up to MAX_RANKED_RUNS runs of candidates
#: each).  A subdivision's breaks are dyadic, so a fixture's partitions recur: 800
#: jumping poses of benchmarks/bench_stages.py that never repeat gave 167 distinct ones.
MEMO_PIECES = 32

#: What numpy.nan_to_num puts for -inf.
_NEG_FINITE = -np.finfo(float).max


def _read_only_nan(n: int) -> np.ndarray:
    out = np.full(n, math.nan)
    out.setflags(write=False)
    return out


#: The unset ``force`` and ``simulated_impulse`` of a push point: one read-only NaN vector
#: shared by all points (cheaper than a new array per point; nothing can write into it).
_NAN2, _NAN3 = _read_only_nan(2), _read_only_nan(3)


@dataclass(frozen=True)
class PushPoint:
    r"""
    A recommended push.

    Attributes
    ----------
    position : numpy.ndarray
        ``(2,)`` the boundary point, fixture frame [m].
    direction : numpy.ndarray
        ``(2,)`` unit inward normal there, fixture frame: push along it.
    segment : int
        Boundary segment.
    tau : float
        Local parameter on it.
    min_impulse, max_impulse : float
        Magnitudes t for which :math:`t\,(\hat{d}, r \times \hat{d})` is in the
        target set [N s]; ``max_impulse`` is ``inf`` for a half line.
    impulse : numpy.ndarray
        ``(3,)`` recommended impulse ``(px, py, angular)`` [N s, N s, N m s].
    angular_margin : float
        [rad], at most pi/2.
    magnitude_tolerance : float
        :math:`\log(t_{max}/t_{min})`; ``inf`` for a half line.
    position_tolerance : float
        Length of the contiguous *in* region centred on the point [m].
    score : float
        See the module docstring (0 to 1, higher is better).
    certainty : str
        ``'unchecked'`` unless the planner checked the push against every
        solution of the LCP (``push_region.check_certainty``): then
        ``'certain'`` when the recommended impulse seats the part for every
        LCP solution, ``'ambiguous'`` or ``'fails'`` otherwise
        (:func:`seating_planner.sets.nonuniqueness.classify_impulse`).
    certain_min_impulse, certain_max_impulse : float
        The magnitudes between which the push seats the part for certain
        (:func:`seating_planner.sets.nonuniqueness.certain_intervals`; an unbounded
        interval is checked up to a finite cap); ``nan`` when unchecked or
        never certain.
    simulated : str
        ``'unchecked'`` unless the planner ran the push through the multi-step
        simulator (``push_region.simulate_substeps``): ``'seats'`` or ``'fails'``.
    simulated_impulse : numpy.ndarray
        ``(3,)`` the smallest tried impulse along the push that seats the part
        in the multi-step simulator; NaN when unchecked or when none does.
    execution : str
        ``'hold'`` or ``'strike'`` (scenario ``execution.mode``).
    force : numpy.ndarray
        ``(2,)`` held force, fixture frame [N] (hold; NaN for strike).  A held
        push from rest is scale-free: k times the force seats the same way in
        ``hold_time / sqrt(k)``.
    hold_time : float
        [s] in simulation the part was seated and at rest after this long
        (the longest over the seated rollouts); NaN unverified.
    success_rate, success_lower : float
        Fraction of the verification rollouts that seat, and its 95 % Wilson
        lower bound; NaN unverified.
    rollouts : int
        Rollouts run (0: unverified).
    outcome : str
        ``''`` unverified; ``'seated'`` when every rollout seated; otherwise the
        most frequent failure (:func:`seating_planner.execution.verification.describe_failure`).
    source : str
        ``'region'`` (one-step pushing region), ``'boundary'``, ``'vertex'``,
        ``'notch'`` (a reflex vertex; :mod:`seating_planner.pushing.candidates`), ``'flush'``
        or ``'straddle'`` (a plate on two points of the part;
        :mod:`seating_planner.pushing.plate_candidates`).

    """

    position: np.ndarray
    direction: np.ndarray
    segment: int
    tau: float
    min_impulse: float
    max_impulse: float
    impulse: np.ndarray
    angular_margin: float
    magnitude_tolerance: float
    position_tolerance: float
    score: float
    certainty: str = 'unchecked'
    certain_min_impulse: float = math.nan
    certain_max_impulse: float = math.nan
    simulated: str = 'unchecked'
    simulated_impulse: np.ndarray = field(default_factory=lambda: _NAN3)
    execution: str = 'hold'
    force: np.ndarray = field(default_factory=lambda: _NAN2)
    hold_time: float = math.nan
    success_rate: float = math.nan
    success_lower: float = math.nan
    rollouts: int = 0
    outcome: str = ''
    source: str = 'region'


#: The defaults of the PushPoint fields that have one (the fields a ranking leaves unset).
_POINT_DEFAULTS = {f.name: f.default if f.default is not MISSING else f.default_factory()
                   for f in fields(PushPoint)
                   if f.default is not MISSING or f.default_factory is not MISSING}


def _ranked_point(**values) -> PushPoint:
    """
    Return ``PushPoint(**values)``, built in one step.

    A frozen dataclass's ``__init__`` sets its 24 fields one at a time through
    ``object.__setattr__``, which was most of the cost of the ten points of a
    ranking; this fills the new instance's dictionary at once with ``values`` and
    the defaults of the other fields.  The same object: ``PushPoint`` has no
    ``__post_init__``, and the defaults are immutable (a test compares the two).
    """
    point = object.__new__(PushPoint)
    vars(point).update(_POINT_DEFAULTS, **values)
    return point


def score_push_point(angular_margin: npt.ArrayLike, magnitude_tolerance: npt.ArrayLike,
                     position_tolerance: npt.ArrayLike, perimeter: float) -> np.ndarray:
    r"""
    Return the score of push points (module docstring).

    .. math::

        0.4\,(1 - e^{-\delta / 0.1}) + 0.3\,(1 - e^{-m})
        + 0.3\,(1 - e^{-p / (0.05 P)})

    Parameters
    ----------
    angular_margin : array_like
        :math:`\delta` [rad].
    magnitude_tolerance : array_like
        m (``inf`` allowed).
    position_tolerance : array_like
        p [m].
    perimeter : float
        P [m].

    Returns
    -------
    numpy.ndarray
        Broadcast shape, values in [0, 1].

    """
    return (_margin_terms(angular_margin, magnitude_tolerance)
            + _position_term(position_tolerance, perimeter))


def _margin_terms(angular_margin: npt.ArrayLike, magnitude_tolerance: npt.ArrayLike
                  ) -> np.ndarray:
    """Return the angular and magnitude terms of :func:`score_push_point`, their sum."""
    # w (1 - e^{-x / x_0}) as -w expm1(x / -x_0): the same values (IEEE signs are exact).
    delta = np.maximum(np.asarray(angular_margin, dtype=float), 0.0)
    mag = np.maximum(np.asarray(magnitude_tolerance, dtype=float), 0.0)
    return (-WEIGHTS[0] * np.expm1(delta / -ANGLE_REF)
            + -WEIGHTS[1] * np.expm1(mag / -MAGNITUDE_REF))


def _position_term(position_tolerance: npt.ArrayLike, perimeter: float) -> np.ndarray:
    """Return the position term of :func:`score_push_point` (pose-free: memoised per partition)."""
    pos = np.maximum(np.asarray(position_tolerance, dtype=float), 0.0)
    return -WEIGHTS[2] * np.expm1(pos / -(POSITION_REF * float(perimeter)))


@dataclass
class _Run:
    """A contiguous run of *in* pieces, in boundary order."""

    segments: List[int]
    tau0: List[float]
    tau1: List[float]
    lengths: List[float]
    closed: bool = False

    @property
    def length(self) -> float:
        return float(sum(self.lengths))


def _runs(region: PushRegionResult, n_segments: int) -> List[_Run]:
    """Group the *in* pieces into runs, joining them across segment ends and around."""
    runs: List[_Run] = []
    prev_end = None
    for piece in region.pieces:
        if piece.status != 'in':
            prev_end = None
            continue
        joins = (prev_end is not None and piece.tau0 == 0.0
                 and prev_end == (piece.segment - 1, 1.0))
        if joins:
            run = runs[-1]
            run.segments.append(piece.segment)
            run.tau0.append(piece.tau0)
            run.tau1.append(piece.tau1)
            run.lengths.append(piece.arc_length)
        else:
            runs.append(_Run([piece.segment], [piece.tau0], [piece.tau1], [piece.arc_length]))
        prev_end = (piece.segment, piece.tau1)
    if len(runs) > 1:
        first, last = runs[0], runs[-1]
        if (first.segments[0] == 0 and first.tau0[0] == 0.0
                and last.segments[-1] == n_segments - 1 and last.tau1[-1] == 1.0):
            runs[0] = _Run(last.segments + first.segments, last.tau0 + first.tau0,
                           last.tau1 + first.tau1, last.lengths + first.lengths)
            runs.pop()
    elif len(runs) == 1:
        run = runs[0]
        whole = (len(region.pieces) == n_segments
                 and all(p.status == 'in' for p in region.pieces))
        run.closed = whole
    return runs


def _ray_test(r: np.ndarray, normal: np.ndarray, w: np.ndarray, target: ImpulseSet,
              cone: TargetCone) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    r"""
    Return the normal pushes' magnitude intervals and their angular margins.

    The angular margin of a point is the largest :math:`\delta \le \pi/2` with
    every direction within :math:`\pm\delta` of the normal passing.  The wrenches
    of the directions :math:`\hat{d}(\theta)` at a fixed point,

    .. math::

        w(\theta) = \cos\theta\,(1, 0, -r_y) + \sin\theta\,(0, 1, r_x),

    sweep a plane; a facet f of the cone of S admits them where
    :math:`f \cdot w(\theta) = \rho_f \cos(\theta - \varphi_f) \ge 0`, a half circle
    around :math:`\varphi_f`.  The margin is the smallest distance from the normal's
    angle to the end of one of these half circles, :math:`\min_f (\pi/2 -
    |\theta_n - \varphi_f|)` (:func:`_margin_bound`), confirmed by the ray test
    on both edges; where rounding makes that fail, the margin is found by
    bisection with the ray test instead.  The normal wrenches ``w`` and both
    edge wrenches of every point go through one
    :meth:`~seating_planner.sets.polyhedra.ImpulseSet.ray_intervals` call.

    Parameters
    ----------
    r, normal : numpy.ndarray
        ``(k, 2)`` points (from the centre of mass) and unit inward normals.
    w : numpy.ndarray
        ``(k, 3)`` their normal wrenches :math:`(\hat{n}, r \times \hat{n})`.
    target : ImpulseSet
        The target set S.
    cone : TargetCone
        ``push_region.target_cone(target)``.

    Returns
    -------
    t_min, t_max : numpy.ndarray
        ``(k,)`` ``target.ray_intervals(w)``.
    delta : numpy.ndarray
        ``(k,)`` angular margins [rad].

    """
    k = len(r)
    if cone.whole or cone.empty or len(cone.facets) == 0:
        t_min, t_max = target.ray_intervals(w)
        return t_min, t_max, np.full(k, 0.5 * np.pi if cone.whole else 0.0)
    delta = _margin_bound(r, normal, cone)
    rays = np.empty((k, 3, 3))          # the normal, then the edges at -delta and +delta
    rays[:, 0] = w
    _edge_rays(r, normal, delta, out=rays[:, 1:])
    # One (3k, 3) product instead of a (k, 3) and a (k, 2, 3) one: each entry is the same
    # three-term dot product (bit-equal with numpy's BLAS products for k >= 2; k is a
    # multiple of GRID_POINTS here).
    lo, hi = target.ray_intervals(rays.reshape(3 * k, 3))
    lo, hi = lo.reshape(k, 3), hi.reshape(k, 3)
    ok = (lo[:, 1] <= hi[:, 1]) & (lo[:, 2] <= hi[:, 2])
    if not ok.all():
        bad = np.flatnonzero(~ok)
        low = np.zeros(len(bad))
        high = delta[bad]
        for _ in range(40):
            mid = 0.5 * (low + high)
            good = _edges_pass(r[bad], normal[bad], mid, target)
            low = np.where(good, mid, low)
            high = np.where(good, high, mid)
        delta[bad] = low
    return lo[:, 0], hi[:, 0], delta


def _margin_bound(r: np.ndarray, normal: np.ndarray, cone: TargetCone) -> np.ndarray:
    r"""
    Return the facet bound of the angular margins, ``(k,)`` (see :func:`_ray_test`).

    :math:`\min_f (\pi/2 - |\theta_n - \varphi_f|)` over the facets with
    :math:`\rho_f > 10^{-12}`, reduced by a relative 1e-6 and an absolute 1e-8
    rad (so that the ray test's own 1e-9 tolerance cannot reject it) and clipped
    to :math:`[0, \pi/2]`.
    """
    k = len(r)
    theta_n = np.arctan2(normal[:, 1], normal[:, 0])
    # The two bases of every point, (1, 0, -r_y) and (0, 1, r_x), in one matrix product.
    base = np.zeros((2, k, 3))
    base[0, :, 0] = 1.0
    base[0, :, 2] = -r[:, 1]
    base[1, :, 1] = 1.0
    base[1, :, 2] = r[:, 0]
    a, b = base @ cone.facets.T                                          # (k, f) each
    rho = np.hypot(a, b)
    phi = np.arctan2(b, a)
    dist = np.abs(np.mod(theta_n[:, None] - phi + np.pi, 2.0 * np.pi) - np.pi)
    bound = np.where(rho > 1e-12, 0.5 * np.pi - dist, 0.5 * np.pi)
    # As numpy.clip(..., 0, pi / 2).
    return np.minimum(np.maximum(bound.min(axis=1) * (1.0 - 1e-6) - 1e-8, 0.0), 0.5 * np.pi)


def _edge_rays(r: np.ndarray, normal: np.ndarray, delta: np.ndarray,
               out: Optional[np.ndarray] = None) -> np.ndarray:
    r"""Wrench rays of the directions at :math:`\pm\delta` from the normals, ``(k, 2, 3)``."""
    c, s = np.cos(delta), np.sin(delta)
    nx, ny = normal[:, 0], normal[:, 1]
    cnx, cny, snx, sny = c * nx, c * ny, s * nx, s * ny
    if out is None:
        out = np.empty((len(delta), 2, 3))
    # (c nx + s ny, -s nx + c ny) and (c nx - s ny, s nx + c ny).
    np.add(cnx, sny, out=out[:, 0, 0])
    np.subtract(cny, snx, out=out[:, 0, 1])
    np.subtract(cnx, sny, out=out[:, 1, 0])
    np.add(snx, cny, out=out[:, 1, 1])
    # r x d, as geometry.cross2: r_x d_y - r_y d_x.
    out[:, :, 2] = r[:, None, 0] * out[:, :, 1] - r[:, None, 1] * out[:, :, 0]
    return out


def _edges_pass(r: np.ndarray, normal: np.ndarray, delta: np.ndarray,
                target: ImpulseSet) -> np.ndarray:
    t_min, t_max = target.ray_intervals(_edge_rays(r, normal, delta))
    return np.logical_and.reduce(t_min <= t_max, axis=1)


@functools.lru_cache(maxsize=8)
def _grid(points: int) -> np.ndarray:
    """Return the read-only ``numpy.linspace(0, 1, points)``."""
    u = np.linspace(0.0, 1.0, points)
    u.setflags(write=False)
    return u


def _candidates(runs: List[_Run], table: ArcLengthTable) -> Tuple[np.ndarray, ...]:
    r"""
    Return the candidate points of all runs, :data:`GRID_POINTS` per run in run order.

    In each run of length L the candidates are at the arc lengths
    :math:`\ell = u L`, u evenly spaced in [0, 1]; each lies on the piece of
    the run whose cumulative start is the last one at or below it.

    Returns
    -------
    run_id, seg : numpy.ndarray
        ``(m,)`` int run and segment of each candidate.
    t0, t1 : numpy.ndarray
        ``(m,)`` parameters of its piece.
    tau : numpy.ndarray
        ``(m,)`` its parameter (:meth:`ArcLengthTable.locate`).
    ell : numpy.ndarray
        ``(m,)`` its arc length from the start of the run.
    tangent, speed : numpy.ndarray
        ``(m, 2)`` the boundary tangent there and ``(m,)`` its norm
        (:meth:`ArcLengthTable.place`).

    """
    u = _grid(GRID_POINTS)
    pieces, local, start = [], [], []
    offset = 0
    for run in runs:
        count = len(run.lengths)
        cum = np.array([0.0, *itertools.accumulate(run.lengths)])   # as numpy.cumsum
        ell = u * cum[-1]
        which = np.clip(np.searchsorted(cum, ell, side='right') - 1, 0, count - 1)
        below = cum[which]
        pieces.append(which + offset)
        local.append(ell - below)
        start.append(below)
        offset += count
    if len(runs) == 1:
        piece, local_ell, start_ell = pieces[0], local[0], start[0]
    else:
        piece, local_ell, start_ell = (np.concatenate(x) for x in (pieces, local, start))
    seg = np.array([i for run in runs for i in run.segments])[piece]
    t0 = np.array([t for run in runs for t in run.tau0])[piece]
    t1 = np.array([t for run in runs for t in run.tau1])[piece]
    run_id = np.repeat(np.arange(len(runs)), GRID_POINTS)
    tau, base, length, tangent, speed = table.place(seg, t0, t1, local_ell)
    ell = start_ell + length - base
    return run_id, seg, t0, t1, tau, ell, tangent, speed


def _memoised_candidates(boundary: Boundary, pieces: tuple
                         ) -> Optional[Tuple[np.ndarray, ...]]:
    """
    Return :func:`_build_candidates`, memoised on the boundary and the partition.

    Region pieces are immutable and hashable, so a plan whose push region has
    the pieces of an earlier one (a warm-started region, or a pose whose
    subdivision ends in the same breaks) does not place its candidates again;
    the values are the same either way (the arc-length table is
    :meth:`ArcLengthTable.cached`).  Partitions of at most
    :data:`MEMO_PIECES` pieces go to :func:`_pose_free_candidates` (256 of them),
    larger ones to :func:`_large_pose_free_candidates` (16).
    """
    if len(pieces) <= MEMO_PIECES:
        return _pose_free_candidates(boundary, pieces)
    return _large_pose_free_candidates(boundary, pieces)


@functools.lru_cache(maxsize=256)
def _pose_free_candidates(boundary: Boundary, pieces: tuple
                          ) -> Optional[Tuple[np.ndarray, ...]]:
    """Return :func:`_build_candidates` of a partition of few pieces, memoised."""
    return _build_candidates(boundary, pieces)


@functools.lru_cache(maxsize=16)
def _large_pose_free_candidates(boundary: Boundary, pieces: tuple
                                ) -> Optional[Tuple[np.ndarray, ...]]:
    """Return :func:`_build_candidates` of a partition of many pieces, memoised."""
    return _build_candidates(boundary, pieces)


def _build_candidates(boundary: Boundary, pieces: tuple) -> Optional[Tuple[np.ndarray, ...]]:
    """
    Return the candidates of a partition and everything about them that ignores the pose.

    Returns
    -------
    tuple or None
        ``(run_id, seg, tau, ell, run_lengths, pos_tol, pos_term, frame, finite)``,
        read-only (``pos_term`` the position term of the score; ``frame`` ``(2 m, 2)``
        the points r and then the normals in the part frame; ``finite`` whether the
        normal is, which a rotation keeps), or None without runs.

    """
    runs = _runs(_Partition(pieces), boundary.n_segments)
    if not runs:
        return None
    if len(runs) > MAX_RANKED_RUNS:      # the longest runs, in boundary order
        longest = sorted(range(len(runs)), key=lambda i: -runs[i].length)[:MAX_RANKED_RUNS]
        runs = [runs[i] for i in sorted(longest)]
    table = ArcLengthTable.cached(boundary)
    run_id, seg, _, _, tau, ell, tangent, speed = _candidates(runs, table)
    run_lengths = np.array([run.length for run in runs])
    run_len = run_lengths[run_id]
    closed = np.array([run.closed for run in runs])[run_id]
    pos_tol = np.where(closed, table.perimeter,
                       2.0 * np.clip(np.minimum(ell, run_len - ell), 0.0, None))
    r_part = bezier_eval(boundary.bezier()[seg], tau)           # boundary.evaluate
    n_part = boundary.normals_from_tangents(tangent, speed)      # boundary.inward_normal
    finite = np.logical_and.reduce(np.isfinite(n_part), axis=1)
    pos_term = _position_term(pos_tol, table.perimeter)
    frame = np.concatenate([r_part, n_part])            # rotated by one product
    out = (run_id, seg, tau, ell, run_lengths, pos_tol, pos_term, frame, finite)
    for arr in out:
        arr.setflags(write=False)
    return out


class _Partition:
    """The ``pieces`` attribute of a region, for :func:`_runs`."""

    def __init__(self, pieces: tuple) -> None:
        self.pieces = pieces


def rank_push_points(boundary: Boundary, pose: npt.ArrayLike, target: ImpulseSet,
                     region: PushRegionResult, pusher_friction: float,
                     max_points: int, *, cone: Optional[TargetCone] = None
                     ) -> Tuple[PushPoint, ...]:
    r"""
    Return the best push points of the *in* part of a classified boundary, best first.

    Candidates: in each run of *in* pieces, 33 points evenly spaced in arc
    length (ends and midpoint included).  Every run contributes its
    best-scoring candidate (the best runs first when there are more runs than
    ``max_points``); the remaining places go to the next best candidates of
    any run that lie at least ``max(3 L / 32, L / (max_points + 1))`` (L the run
    length) from the points already taken in the same run, so long runs give
    several spread-out points.  Candidates whose normal push fails (which an
    *in* piece rules out) or whose angular margin is below
    :math:`\arctan\mu_{pusher}` are dropped.  Of more than
    :data:`MAX_RANKED_RUNS` runs only the longest are ranked.

    Parameters
    ----------
    boundary : Boundary
        Part boundary (part frame).
    pose : array_like
        ``(3,)`` current pose.
    target : ImpulseSet
        The set the region was computed for.
    region : PushRegionResult
        From :func:`seating_planner.pushing.push_region.compute_push_region`.
    pusher_friction : float
        Pusher friction the region was computed with.
    max_points : int
        At most this many points (>= 1).
    cone : TargetCone, optional
        ``push_region.target_cone(target)`` when the caller already has it
        (computed here otherwise).

    Returns
    -------
    tuple of PushPoint
        Sorted by decreasing score; empty when no piece is *in*.

    Raises
    ------
    InvalidInputError
        Bad ``max_points`` or friction.

    """
    if isinstance(max_points, bool) or not isinstance(max_points, (int, np.integer)) \
            or max_points < 1:
        raise InvalidInputError(f'must be an integer >= 1, got {max_points!r}',
                                field='push_region.max_push_points')
    mu = as_friction(pusher_friction, 'pusher.friction')
    if target.empty:
        return ()
    found = _memoised_candidates(boundary, region.pieces)
    if found is None:
        return ()
    run_id, seg, tau, ell, run_lengths, pos_tol, pos_term, frame, finite = found
    rot, trans = pose_matrix(pose)
    # As contact_frames: r_part @ rot.T and n_part @ rot.T (the same rows of one product).
    frame = frame @ rot.T
    k = len(run_id)
    r, normal = frame[:k], frame[k:]
    w = np.empty((k, 3))
    w[:, :2] = normal
    w[:, 2] = r[:, 0] * normal[:, 1] - r[:, 1] * normal[:, 0]      # as geometry.cross2
    if cone is None:
        cone = target_cone(target)
    t_min, t_max, delta = _ray_test(r, normal, w, target, cone)
    usable = finite & (t_min <= t_max) & (delta >= math.atan(mu) - 1e-9)
    floor = np.where(t_min > 0, t_min, MAGNITUDE_FLOOR * t_max)
    half_line = np.isinf(t_max)
    with np.errstate(divide='ignore', invalid='ignore', over='ignore'):
        mag_tol = np.where(half_line, np.inf, np.log(t_max / floor))
        # The recommended magnitudes: sqrt(floor t_max) for an interval, 2 t_min for a half
        # line from t_min > 0, the apex norm (or 1) over |w| for a half line from 0 (below).
        mag = np.where(half_line, 2.0 * t_min, np.sqrt(floor * t_max))
    # numpy.nan_to_num(mag_tol, nan=0.0, posinf=np.inf) on the usable points, 0 elsewhere.
    mag_tol = np.where(usable & ~np.isnan(mag_tol), np.maximum(mag_tol, _NEG_FINITE), 0.0)
    # score_push_point(delta, mag_tol, pos_tol, perimeter), its position term memoised.
    score = np.where(usable, _margin_terms(delta, mag_tol) + pos_term, -np.inf)
    chosen = _select(run_id, score, ell, run_lengths, int(max_points))
    if not chosen:
        return ()
    chosen = np.array(chosen)
    lo, hi, w, mag = t_min[chosen], t_max[chosen], w[chosen], mag[chosen]
    from_zero = (half_line[chosen] & ~(lo > 0)).nonzero()[0]
    if len(from_zero):
        apex = target.apex
        apex_norm = 0.0 if apex is None else float(np.linalg.norm(apex))
        for j in from_zero:
            mag[j] = (apex_norm if apex_norm > 0 else 1.0) / float(np.linalg.norm(w[j]))
    impulses = mag[:, None] * w
    positions = r[chosen] + trans
    directions = normal[chosen]
    for arr in (impulses, positions, directions):
        arr.setflags(write=False)
    return tuple(
        _ranked_point(position=position, direction=direction, segment=sg, tau=ta,
                      min_impulse=tn, max_impulse=tx, impulse=impulse, angular_margin=dl,
                      magnitude_tolerance=mt, position_tolerance=pt, score=sc)
        for position, direction, impulse, sg, ta, tn, tx, dl, mt, pt, sc in zip(
            positions, directions, impulses, seg[chosen].tolist(), tau[chosen].tolist(),
            lo.tolist(), hi.tolist(), delta[chosen].tolist(), mag_tol[chosen].tolist(),
            pos_tol[chosen].tolist(), score[chosen].tolist()))


def _select(run_id: np.ndarray, score: np.ndarray, ell: np.ndarray, run_lengths: np.ndarray,
            max_points: int) -> List[int]:
    """Return the chosen candidates by decreasing score (see :func:`rank_push_points`)."""
    order = np.lexsort((run_id, -score))            # by score, then run (deterministic)
    order = order[np.isfinite(score[order])].tolist()
    runs = run_id.tolist()
    ells = ell.tolist()
    scores = score.tolist()
    chosen: List[int] = []
    seen = set()
    n_runs = len(run_lengths)
    for i in order:                                  # the best candidate of each run
        if runs[i] not in seen:
            seen.add(runs[i])
            chosen.append(i)
            if len(chosen) == n_runs:
                break
    chosen = chosen[:max_points]
    room = max_points - len(chosen)
    if room > 0:
        separation = [max(3.0 * length / (GRID_POINTS - 1), length / (max_points + 1))
                      * (1.0 - 1e-9) for length in run_lengths.tolist()]
        taken = {runs[i]: [ells[i]] for i in chosen}
        picked = set(chosen)
        for i in order:
            run = runs[i]
            if i in picked or run not in taken:
                continue
            gap, here, others = separation[run], ells[i], taken[run]
            for e in others:
                if not abs(here - e) >= gap:
                    break
            else:
                chosen.append(i)
                others.append(here)
                room -= 1
                if not room:
                    break
    chosen.sort(key=lambda i: (-scores[i], runs[i], ells[i]))
    return chosen
