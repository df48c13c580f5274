r"""
Candidate held pushes over the whole boundary: points, vertices and ranked seeds.

A held push (a constant force at a boundary point along a fixed direction,
see ../shared/notes/held-pushes.md) is scale-free from rest, so a
candidate is a point and a direction only.  :func:`generate_candidates`
samples the boundary by arc length (inward normal and the pusher's friction
cone), the polygon vertices (their normal cone, widened by friction) and the
planner's ranked one-step pushes (:mod:`seating_planner.pushing.ranking`).
"""

from dataclasses import dataclass
import math
from typing import List, Optional, Sequence, Tuple

import numpy as np
import numpy.typing as npt
from scipy.spatial import cKDTree

from seating_planner.errors import InvalidInputError
from seating_planner.geometry import Boundary, cross2, pose_matrix, to_part
from seating_planner.pushing.push_region import ArcLengthTable

#: Candidate sources, in the order they are listed.
SOURCES = ('region', 'vertex', 'notch', 'flush', 'straddle', 'boundary')

#: Default boundary samples: ``spacing = perimeter / DEFAULT_SAMPLES``.
DEFAULT_SAMPLES = 64

#: Two candidates coincide when their points differ by less than this times the
#: part size and their directions by less than this (radians).
DEDUP_TOLERANCE = 1e-9

#: Vertices whose edges turn by less than this [rad] are not vertices (collinear edges).
MIN_TURN = 1e-9

#: Most boundary samples accepted (a spacing far below the part size is a mistake).
MAX_SAMPLES = 100_000


@dataclass(frozen=True)
class Candidate:
    r"""
    One candidate held push, part frame.

    Attributes
    ----------
    position : numpy.ndarray
        ``(2,)`` the pushed boundary point, part frame [m] (read-only); for a
        plate resting on two points, the centre of its face when seated (a point
        of the push line off the boundary).
    direction : numpy.ndarray
        ``(2,)`` unit direction of the pusher's force on the part (into the
        part), part frame (read-only).  At a pose :math:`(x, y, \theta)` the
        held wrench is :math:`(F, r \times F)` with :math:`F = f R(\theta) \hat d`
        and :math:`r = R(\theta)\, p` (:func:`seating_planner.execution.jamming.held_wrench`).
    segment : int
        Boundary segment of the point.
    tau : float
        Local parameter on that segment (0 at a polygon vertex: the start of
        segment ``i`` is vertex ``i``).
    source : str
        ``'region'`` (a ranked one-step push), ``'vertex'`` (a convex polygon
        vertex), ``'notch'`` (a reflex vertex: a tip there touches both edges),
        ``'flush'`` or ``'straddle'`` (a flat plate resting on two points of the
        part at the goal pose: :mod:`seating_planner.pushing.plate_candidates`) or
        ``'boundary'`` (an arc-length sample).

    """

    position: np.ndarray
    direction: np.ndarray
    segment: int
    tau: float
    source: str

    def __post_init__(self) -> None:
        """Check the fields and store read-only float arrays."""
        pos = np.array(self.position, dtype=float)
        d = np.array(self.direction, dtype=float)
        if pos.shape != (2,) or not np.all(np.isfinite(pos)):
            raise InvalidInputError('must be two finite numbers', field='candidate.position')
        length = float(np.linalg.norm(d)) if d.shape == (2,) else math.nan
        if not (abs(length - 1.0) <= 1e-9):
            raise InvalidInputError('must be a unit 2-vector', field='candidate.direction')
        if self.source not in SOURCES:
            raise InvalidInputError(f'must be one of {", ".join(SOURCES)}, got '
                                    f'{self.source!r}', field='candidate.source')
        pos.setflags(write=False)
        d.setflags(write=False)
        object.__setattr__(self, 'position', pos)
        object.__setattr__(self, 'direction', d)
        object.__setattr__(self, 'segment', int(self.segment))
        object.__setattr__(self, 'tau', float(self.tau))


def _unit_angles(angles: np.ndarray) -> np.ndarray:
    """Return the unit vectors of ``angles``, ``(k, 2)``."""
    return np.stack([np.cos(angles), np.sin(angles)], axis=-1)


def _spread(n_directions: int, lo: float, hi: float) -> np.ndarray:
    """Return ``n_directions`` angles evenly over ``[lo, hi]`` (the midpoint for one)."""
    if n_directions == 1 or hi <= lo:
        return np.array([0.5 * (lo + hi)])
    return np.linspace(lo, hi, n_directions)


def _cone_offsets(half_angle: float, n_directions: int) -> np.ndarray:
    """Angles across the friction cone ``[-a, a]``, always with 0 (the normal) first."""
    if half_angle == 0.0 or n_directions == 1:
        return np.zeros(1)
    spread = np.linspace(-half_angle, half_angle, n_directions)
    rest = spread[np.abs(spread) > 1e-15]
    return np.concatenate([[0.0], rest])


def _check(boundary, pusher_friction, spacing, n_directions) -> Tuple[float, float, int]:
    if not isinstance(boundary, Boundary):
        raise InvalidInputError('expected a seating_planner.geometry.Boundary',
                                field='boundary')
    try:
        mu = float(pusher_friction)
    except (TypeError, ValueError):
        raise InvalidInputError('must be a number', field='pusher_friction') from None
    if not (math.isfinite(mu) and mu >= 0.0):
        raise InvalidInputError(f'must be finite and >= 0, got {pusher_friction!r}',
                                field='pusher_friction')
    perimeter = boundary.perimeter
    if spacing is None:
        step = perimeter / DEFAULT_SAMPLES
    else:
        try:
            step = float(spacing)
        except (TypeError, ValueError):
            raise InvalidInputError('must be a number', field='spacing') from None
        if not (math.isfinite(step) and step > 0.0):
            raise InvalidInputError(f'must be finite and > 0, got {spacing!r}',
                                    field='spacing')
        if perimeter / step > MAX_SAMPLES:
            raise InvalidInputError(
                f'gives {perimeter / step:.3g} samples on a perimeter of {perimeter:.6g} m '
                f'(at most {MAX_SAMPLES})', field='spacing')
    if (isinstance(n_directions, bool) or not isinstance(n_directions, (int, np.integer))
            or n_directions < 1):
        raise InvalidInputError(f'must be an integer >= 1, got {n_directions!r}',
                                field='n_directions')
    return mu, step, int(n_directions)


def boundary_samples(boundary: Boundary, spacing: float) -> Tuple[np.ndarray, np.ndarray]:
    r"""
    Return points evenly spaced by arc length along the boundary.

    With :math:`L` the perimeter and :math:`m = \max(1, \mathrm{round}(L / \Delta))`,
    the samples sit at the arc lengths :math:`s_k = (k + 1/2) L / m`,
    :math:`k = 0 .. m - 1`, from segment 0, :math:`\tau = 0` (half a step off the
    start, so that a polygon's vertex 0 is not sampled twice).

    Parameters
    ----------
    boundary : Boundary
        The part (part frame).
    spacing : float
        :math:`\Delta` [m], > 0.

    Returns
    -------
    segments : numpy.ndarray
        ``(m,)`` int.
    taus : numpy.ndarray
        ``(m,)``.

    """
    table = ArcLengthTable.cached(boundary)
    perimeter = table.perimeter
    m = max(1, int(round(perimeter / spacing)))
    s = (np.arange(m) + 0.5) * perimeter / m
    seg = np.clip(np.searchsorted(table.starts, s, side='right') - 1, 0,
                  boundary.n_segments - 1)
    ell = s - table.starts[seg]
    tau = table.locate(seg, np.zeros(m), np.ones(m), ell)
    return seg.astype(int), tau


def vertex_directions(boundary: Boundary, pusher_friction: float,
                      n_directions: int) -> List[Tuple[int, np.ndarray]]:
    r"""
    Return the push directions at each vertex of a polygon.

    At vertex ``i`` (the start of segment ``i``) the edges ``i - 1`` and ``i``
    have inward normals :math:`\hat n_-` and :math:`\hat n_+`; with
    :math:`\phi = \mathrm{atan2}(\hat n_- \times \hat n_+, \hat n_- \cdot \hat n_+)`
    the signed turn between them, the forces a point pusher can apply there
    span the angles

    .. math::

        [\min(0, \phi) - \arctan\mu,\; \max(0, \phi) + \arctan\mu]

    from :math:`\hat n_-`.  At a convex vertex (:math:`\phi > 0`) the pusher
    touches the vertex alone, whose normal cone is
    :math:`\mathrm{cone}(\hat n_-, \hat n_+)`; at a reflex vertex
    (:math:`\phi < 0`) a point pusher sitting in the notch touches both edges,
    and its force is again a nonnegative combination of the two normals (the
    same cone, traversed clockwise).  Either way the pusher's friction
    widens it by :math:`\arctan\mu` on each side.  ``n_directions`` angles are
    spread evenly over that interval (its bisector for one).  Vertices whose
    edges are collinear (:math:`|\phi|` below :data:`MIN_TURN`) are skipped.

    Returns
    -------
    list of (int, numpy.ndarray)
        ``(vertex, directions (k, 2))`` for each vertex, part frame.

    """
    n = boundary.n_segments
    normals = boundary.inward_normal(np.arange(n), np.full(n, 0.5))
    a = math.atan(pusher_friction)
    out = []
    for i in range(n):
        before, after = normals[(i - 1) % n], normals[i]
        turn = math.atan2(float(cross2(before, after)), float(np.dot(before, after)))
        if abs(turn) < MIN_TURN:
            continue
        base = math.atan2(before[1], before[0])
        angles = base + _spread(n_directions, min(0.0, turn) - a, max(0.0, turn) + a)
        out.append((i, _unit_angles(angles)))
    return out


def reflex_vertices(boundary: Boundary) -> List[int]:
    """Return the polygon's reflex (concave) vertices: where a tip sits in a notch."""
    n = boundary.n_segments
    normals = boundary.inward_normal(np.arange(n), np.full(n, 0.5))
    out = []
    for i in range(n):
        before, after = normals[(i - 1) % n], normals[i]
        turn = math.atan2(float(cross2(before, after)), float(np.dot(before, after)))
        if turn <= -MIN_TURN:
            out.append(i)
    return out


def generate_candidates(boundary: Boundary, pose: npt.ArrayLike, pusher_friction: float,
                        seeds: Sequence = (), spacing: Optional[float] = None,
                        n_directions: int = 5) -> Tuple[Candidate, ...]:
    r"""
    Return candidate held pushes over the whole boundary, part frame.

    Three sources, listed in this order (duplicates dropped, first kept):

    * ``'region'``: each seed (a ranked :class:`seating_planner.pushing.ranking.PushPoint`,
      fixture frame, for the part at ``pose``) mapped into the part frame,
      :math:`p = R^T (p_f - (x, y))`, :math:`\hat d = R^T \hat d_f`, in the seeds' order;
    * ``'vertex'``: for a polygon, each vertex with the directions of
      :func:`vertex_directions`, by vertex index;
    * ``'boundary'``: points every ``spacing`` of arc length
      (:func:`boundary_samples`), each with its inward normal :math:`\hat n`
      first, then :math:`R(\alpha) \hat n` for ``n_directions`` angles
      :math:`\alpha` evenly over :math:`[-\arctan\mu, \arctan\mu]` (the
      pusher's friction cone; only the normal when :math:`\mu = 0`).

    Two candidates coincide when their points are within
    :data:`DEDUP_TOLERANCE` times the part size and their directions within
    :data:`DEDUP_TOLERANCE` rad.

    Parameters
    ----------
    boundary : Boundary
        The part (part frame).
    pose : array_like
        ``(3,)`` pose of the part the seeds were planned for (only used for them).
    pusher_friction : float
        Coulomb friction :math:`\mu \ge 0` between pusher and part.
    seeds : sequence of PushPoint
        Objects with ``position``, ``direction`` (fixture frame), ``segment``
        and ``tau``.
    spacing : float, optional
        Arc length between boundary samples [m]; default perimeter / 64.
    n_directions : int
        Directions spread over each cone (>= 1).

    Returns
    -------
    tuple of Candidate

    Raises
    ------
    InvalidInputError
        A bad argument (the field is named), or a seed without a unit direction.

    """
    mu, step, n_dir = _check(boundary, pusher_friction, spacing, n_directions)
    rot, _ = pose_matrix(pose)
    out: List[Candidate] = []
    for k, seed in enumerate(seeds):
        try:
            position = to_part(pose, np.asarray(seed.position, dtype=float))
            d = np.asarray(seed.direction, dtype=float) @ rot
            length = float(np.linalg.norm(d))
            out.append(Candidate(position, d / length, int(seed.segment), float(seed.tau),
                                 'region'))
        except (AttributeError, TypeError, ValueError, InvalidInputError) as exc:
            raise InvalidInputError(f'not a push point with a position and a unit direction: '
                                    f'{exc}', field=f'seeds[{k}]') from None
    if boundary.kind == 'polygon':
        for vertex, dirs in vertex_directions(boundary, mu, n_dir):
            point = boundary.points[vertex]
            out.extend(Candidate(point, d, vertex, 0.0, 'vertex') for d in dirs)
    seg, tau = boundary_samples(boundary, step)
    points = boundary.evaluate(seg, tau)
    normals = boundary.inward_normal(seg, tau)
    offsets = _cone_offsets(math.atan(mu), n_dir)
    base = np.arctan2(normals[:, 1], normals[:, 0])
    for j in range(len(seg)):
        if not np.all(np.isfinite(normals[j])):
            continue                    # a cusp: no normal
        for d in _unit_angles(base[j] + offsets):
            out.append(Candidate(points[j], d, int(seg[j]), float(tau[j]), 'boundary'))
    return _deduplicate(out, DEDUP_TOLERANCE * boundary.scale)


def spread_order(candidates: Sequence[Candidate]) -> List[Candidate]:
    """
    Return the candidates reordered so that any prefix covers the whole boundary.

    The one-step pushes and the vertex pushes keep their places at the front;
    the boundary samples follow by direction (the inward normal first, then the
    turned directions in their order), and within a direction by the
    bit-reversed index of their sample point (0, 32, 16, 48, ... of 64), so that
    the first k of them are spread evenly along the boundary.
    """
    front = [c for c in candidates if c.source != 'boundary']
    rest = [c for c in candidates if c.source == 'boundary']
    point_of, rank = {}, []
    last = None
    for cand in rest:
        key = (cand.segment, cand.tau)
        if key != last:
            point_of.setdefault(key, len(point_of))
            within = 0
        else:
            within += 1
        last = key
        rank.append((within, point_of[key]))
    bits = max(1, (len(point_of) - 1).bit_length())

    def reversed_bits(k: int) -> int:
        return int(format(k, f'0{bits}b')[::-1], 2)
    order = sorted(range(len(rest)), key=lambda i: (rank[i][0], reversed_bits(rank[i][1])))
    return front + [rest[i] for i in order]


def _deduplicate(candidates: List[Candidate], tol: float) -> Tuple[Candidate, ...]:
    """Drop each candidate equal to an earlier one (point within ``tol``, direction 1e-9 rad)."""
    if not candidates:
        return ()
    pos = np.array([c.position for c in candidates])
    ang = np.array([math.atan2(c.direction[1], c.direction[0]) for c in candidates])
    pairs = cKDTree(pos).query_pairs(tol, output_type='ndarray')
    if len(pairs):
        first, second = pairs.min(axis=1), pairs.max(axis=1)
        diff = np.abs((ang[first] - ang[second] + math.pi) % (2.0 * math.pi) - math.pi)
        drop = set(second[diff <= DEDUP_TOLERANCE].tolist())
    else:
        drop = set()
    return tuple(c for i, c in enumerate(candidates) if i not in drop)
