"""
The boundary of a planar part (paper eq. (28)): a polygon or a closed uniform cubic B-spline.

:class:`Boundary` validates its points once (simple, counter-clockwise, finite) and gives
points, tangents, inward normals and arc lengths of its Bezier segments.
"""

from dataclasses import dataclass, field
from typing import Tuple

import numpy as np
import numpy.typing as npt

from seating_planner.checks import MAX_MAGNITUDE
from seating_planner.errors import GeometryError, InvalidInputError
from seating_planner.geometry.bezier import (
    bezier_arc_lengths, bezier_derivative_ctrl, bezier_eval, RELATIVE_TOLERANCE)
from seating_planner.geometry.frames import cross2
from seating_planner.geometry.raycast import _cast

#: Boundary kinds and the polynomial degree of their segments.
KIND_DEGREES = {'polygon': 1, 'bspline': 3}

#: Samples per segment of the dense polyline used to check a B-spline
#: boundary's orientation and self-intersection.
BSPLINE_CHECK_SAMPLES = 64

#: Largest accepted boundary coordinate [m]: far beyond any part, and small enough that
#: squared lengths and areas stay finite (1e300 overflows them); the library-wide limit.
MAX_COORDINATE = MAX_MAGNITUDE


# Segment intersection (for the simplicity check)

def _orient(p: np.ndarray, q: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Sign of the turn p -> q -> r (+1 left, -1 right, 0 collinear)."""
    return np.sign(cross2(q - p, r - p))


def _on_segment(p: np.ndarray, q: np.ndarray, r: np.ndarray) -> np.ndarray:
    """For collinear p, q, r: whether r lies in the closed bounding box of segment pq."""
    return np.all((np.minimum(p, q) <= r) & (r <= np.maximum(p, q)), axis=-1)


def _segments_intersect(a0: np.ndarray, a1: np.ndarray, b0: np.ndarray,
                        b1: np.ndarray) -> np.ndarray:
    """Return whether closed segments ``a0 a1`` and ``b0 b1`` meet (batched, shape (...))."""
    d1 = _orient(b0, b1, a0)
    d2 = _orient(b0, b1, a1)
    d3 = _orient(a0, a1, b0)
    d4 = _orient(a0, a1, b1)
    proper = (d1 * d2 < 0) & (d3 * d4 < 0)
    touch = (((d1 == 0) & _on_segment(b0, b1, a0)) | ((d2 == 0) & _on_segment(b0, b1, a1))
             | ((d3 == 0) & _on_segment(a0, a1, b0)) | ((d4 == 0) & _on_segment(a0, a1, b1)))
    return proper | touch


def _first_self_intersection(vertices: np.ndarray) -> Tuple[int, int] | None:
    """
    Find two intersecting edges of a closed polyline, or None if it is simple.

    Edge ``i`` runs from ``vertices[i]`` to ``vertices[i + 1 mod m]``.  Adjacent
    edges only intersect if the polyline doubles back on itself (collinear,
    opposite directions).  Non-adjacent edges are paired by a vectorised sweep
    over the edges sorted by their smallest x (only pairs whose x-ranges
    overlap), filtered by their bounding boxes, then tested with exact
    orientation predicates (touching and collinear overlap count).
    """
    m = vertices.shape[0]
    start = vertices
    end = np.roll(vertices, -1, axis=0)
    edge = end - start
    nxt = np.roll(edge, -1, axis=0)
    back = (cross2(edge, nxt) == 0) & (np.sum(edge * nxt, axis=1) < 0)
    if np.any(back):
        i = int(np.argmax(back))
        return i, (i + 1) % m
    lo = np.minimum(start, end)
    hi = np.maximum(start, end)
    order = np.argsort(lo[:, 0], kind='stable')
    xs = lo[order, 0]
    # In sorted order, edge at position p overlaps in x the edges at p+1 .. stop[p]-1.
    stop = np.searchsorted(xs, hi[order, 0], side='right')
    counts = np.maximum(stop - np.arange(m) - 1, 0)
    ends = np.cumsum(counts)
    budget = 2_000_000
    first = 0
    while first < m:
        # Positions [first, last) give at most about `budget` pairs.
        base = ends[first - 1] if first else 0
        last = max(first + 1, int(np.searchsorted(ends, base + budget, side='right')))
        last = min(last, m)
        cnt = counts[first:last]
        total = int(np.sum(cnt))
        first_next = last
        if total:
            pos = np.repeat(np.arange(first, last), cnt)
            offset = np.arange(total) - np.repeat(np.cumsum(cnt) - cnt, cnt)
            ii = order[pos]
            jj = order[pos + 1 + offset]
            gap = np.abs(ii - jj)
            keep = (gap != 1) & (gap != m - 1)
            keep &= np.all((lo[ii] <= hi[jj]) & (lo[jj] <= hi[ii]), axis=1)
            ii, jj = ii[keep], jj[keep]
            hit = _segments_intersect(start[ii], end[ii], start[jj], end[jj])
            if np.any(hit):
                k = int(np.argmax(hit))
                return min(int(ii[k]), int(jj[k])), max(int(ii[k]), int(jj[k]))
        first = first_next
    return None


def _shoelace(vertices: np.ndarray) -> float:
    """Signed area of a closed polygon (positive when counter-clockwise)."""
    return 0.5 * float(np.sum(cross2(vertices, np.roll(vertices, -1, axis=0))))


_BSPLINE_TO_BEZIER = np.array([[1.0, 4.0, 1.0, 0.0],
                               [0.0, 4.0, 2.0, 0.0],
                               [0.0, 2.0, 4.0, 0.0],
                               [0.0, 1.0, 4.0, 1.0]]) / 6.0


_POINTS_FIELD = 'part.boundary.points'


def _checked_points(kind: str, points) -> np.ndarray:
    """Return ``points`` as an ``(n, 2)`` float array: numbers, enough, finite, in range."""
    try:
        pts = np.array(points, dtype=float)
    except (TypeError, ValueError) as exc:
        raise GeometryError(f'points must be an (n, 2) array of numbers: {exc}',
                            field=_POINTS_FIELD) from None
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise GeometryError(f'points must have shape (n, 2), got {pts.shape}',
                            field=_POINTS_FIELD)
    n = pts.shape[0]
    minimum = 3 if kind == 'polygon' else 4
    if n < minimum:
        raise GeometryError(f'a {kind} boundary needs at least {minimum} points, got {n}',
                            field=_POINTS_FIELD)
    bad = ~np.all(np.isfinite(pts), axis=1)
    if np.any(bad):
        i = int(np.argmax(bad))
        raise GeometryError(f'point {i} is not finite: {pts[i].tolist()}', field=_POINTS_FIELD)
    huge = np.max(np.abs(pts), axis=1) > MAX_COORDINATE
    if np.any(huge):
        i = int(np.argmax(huge))
        raise GeometryError(f'point {i} is beyond +-{MAX_COORDINATE:g} m: {pts[i].tolist()}',
                            field=_POINTS_FIELD)
    return pts


def _check_distinct_neighbours(pts: np.ndarray, tol: float) -> None:
    """Refuse two consecutive points closer than ``tol`` (a zero-length edge)."""
    n = pts.shape[0]
    step = np.linalg.norm(np.roll(pts, -1, axis=0) - pts, axis=1)
    short = step <= tol
    if np.any(short):
        i = int(np.argmax(short))
        raise GeometryError(
            f'points {i} and {(i + 1) % n} coincide: zero-length edge between them '
            f'(consecutive points must be distinct)', field=_POINTS_FIELD)


def _bezier_form(kind: str, pts: np.ndarray, tol: float) -> np.ndarray:
    """Return the Bezier control points of every segment; refuse a zero-length segment."""
    n = pts.shape[0]
    if kind == 'polygon':
        return np.stack([pts, np.roll(pts, -1, axis=0)], axis=1)
    idx = (np.arange(n)[:, None] + np.arange(4)[None, :]) % n
    bez = np.einsum('jm,imc->ijc', _BSPLINE_TO_BEZIER, pts[idx])
    spread = np.max(np.linalg.norm(bez - bez[:, :1], axis=2), axis=1)
    flat = spread <= tol
    if np.any(flat):
        i = int(np.argmax(flat))
        raise GeometryError(f'segment {i} (control points {i}..{(i + 3) % n}) has '
                            f'zero length: its Bezier control points coincide',
                            field=_POINTS_FIELD)
    return bez


def _check_simple(kind: str, ring: np.ndarray, n: int) -> None:
    """Refuse a boundary that intersects itself (exact for a polygon, sampled for a B-spline)."""
    crossing = _first_self_intersection(ring)
    if crossing is None:
        return
    i, j = crossing
    if kind == 'polygon':
        raise GeometryError(
            f'the boundary intersects itself: edge {i} (points {i}->{(i + 1) % n}) '
            f'meets edge {j} (points {j}->{(j + 1) % n})', field=_POINTS_FIELD)
    si, sj = i // BSPLINE_CHECK_SAMPLES, j // BSPLINE_CHECK_SAMPLES
    raise GeometryError(
        f'the boundary curve intersects itself near segments {si} and {sj} '
        f'(sampled check, {BSPLINE_CHECK_SAMPLES} samples per segment)', field=_POINTS_FIELD)


def _check_counter_clockwise(ring: np.ndarray, scale: float) -> None:
    """Refuse a boundary that encloses no area or runs clockwise."""
    area = _shoelace(ring)
    if abs(area) <= RELATIVE_TOLERANCE * scale ** 2:
        raise GeometryError('the boundary encloses no area', field=_POINTS_FIELD)
    if area < 0:
        raise GeometryError(
            f'the boundary is clockwise (signed area {area:.6g}); list the points in '
            f'counter-clockwise order (reverse the point order)', field=_POINTS_FIELD)


@dataclass(frozen=True, eq=False)
class Boundary:
    r"""
    Closed, simple, counter-clockwise boundary of a planar part (paper eq. (28)).

    Parameters
    ----------
    kind : {'polygon', 'bspline'}
        ``'polygon'``: segment ``i`` is the edge from ``points[i]`` to
        ``points[(i + 1) % n]`` (degree 1).  ``'bspline'``: closed uniform cubic
        B-spline; segment ``i`` uses the control points
        :math:`P_i, P_{i+1}, P_{i+2}, P_{i+3}` (indices mod ``n``), with the Bezier form

        .. math::

            B_0 = (P_i + 4 P_{i+1} + P_{i+2}) / 6, \quad
            B_1 = (2 P_{i+1} + P_{i+2}) / 3, \\
            B_2 = (P_{i+1} + 2 P_{i+2}) / 3, \quad
            B_3 = (P_{i+1} + 4 P_{i+2} + P_{i+3}) / 6.

        Each segment has a local parameter :math:`\tau \in [0, 1]`.
    points : array_like, shape (n, 2)
        Vertices (polygon) or control points (bspline) in the part frame (origin
        at the centre of mass), counter-clockwise.  Stored as a read-only copy.

    Raises
    ------
    GeometryError
        With ``field='part.boundary.kind'`` for an unknown kind, or
        ``field='part.boundary.points'`` (the message names the point or
        segment) when: the array is not ``(n, 2)``; it has fewer than 3
        (polygon) or 4 (bspline) points; a value is not finite; two consecutive
        points coincide (zero-length edge), or a B-spline segment has all its
        Bezier control points coincident; the boundary intersects itself; the
        boundary is clockwise or encloses no area.

    Notes
    -----
    *Clockwise boundaries are rejected, not reversed*: reversing silently would
    renumber the segments, and segment indices are what callers use to report
    pushing regions.  The orientation is the sign of the shoelace area of the
    vertices (polygon) or of a dense sampling of the curve, 64 samples per
    segment (bspline); the error message tells the user to reverse the order.

    *Self-intersection* of a polygon is checked exactly: every pair of
    non-adjacent edges by orientation predicates (including touching and
    collinear overlap), and adjacent edges for doubling back.  For a B-spline
    the same test runs on a dense polyline of the curve (64 samples per
    segment): this is a *sampled* check, which can miss intersections finer
    than the sampling (e.g. two loops touching between samples).

    With the boundary counter-clockwise, the left normal of the tangent points
    into the part (:meth:`inward_normal`).

    """

    kind: str
    points: np.ndarray
    _bezier: np.ndarray = field(init=False, repr=False)
    _scale: float = field(init=False, repr=False)

    def __post_init__(self) -> None:
        """Validate the boundary and store read-only arrays (checks in the order below)."""
        if not isinstance(self.kind, str) or self.kind not in KIND_DEGREES:
            raise GeometryError(
                f'unknown boundary kind {self.kind!r}; expected one of '
                f'{sorted(KIND_DEGREES)}', field='part.boundary.kind')
        pts = _checked_points(self.kind, self.points)
        scale = float(np.max(np.abs(pts - pts.mean(axis=0))))
        tol = RELATIVE_TOLERANCE * max(scale, float(np.max(np.abs(pts))))
        _check_distinct_neighbours(pts, tol)
        pts.setflags(write=False)
        object.__setattr__(self, 'points', pts)
        bez = _bezier_form(self.kind, pts, tol)
        bez.setflags(write=False)
        object.__setattr__(self, '_bezier', bez)
        object.__setattr__(self, '_scale', max(scale, float(np.max(np.abs(bez)))))
        ring = pts if self.kind == 'polygon' else self.polyline(BSPLINE_CHECK_SAMPLES)[:-1]
        _check_simple(self.kind, ring, len(pts))
        _check_counter_clockwise(ring, self._scale)

    def __eq__(self, other: object) -> bool:
        """Return whether two boundaries have the same kind and points."""
        if not isinstance(other, Boundary):
            return NotImplemented
        return self.kind == other.kind and np.array_equal(self.points, other.points)

    def __hash__(self) -> int:
        """Hash of the kind and the point values."""
        return hash((self.kind, self.points.tobytes()))

    @property
    def n_segments(self) -> int:
        """Return the number of segments (equal to the number of points for both kinds)."""
        return int(self.points.shape[0])

    @property
    def degree(self) -> int:
        """Polynomial degree of the segments: 1 (polygon) or 3 (bspline)."""
        return KIND_DEGREES[self.kind]

    @property
    def scale(self) -> float:
        """Geometric size of the boundary (largest control-point coordinate), metres."""
        return self._scale

    def bezier(self) -> np.ndarray:
        """
        Return the Bezier control points of all segments.

        Returns
        -------
        numpy.ndarray, shape (n_segments, degree + 1, 2)
            Read-only, part frame.

        """
        return self._bezier

    def vertex_tuples(self) -> Tuple[Tuple[float, float], ...]:
        """Return the points as ``(x, y)`` float pairs (computed once; for plain-float code)."""
        ring = self.__dict__.get('_vertex_tuples')
        if ring is None:        # the boundary is immutable
            ring = tuple((x, y) for x, y in self.points.tolist())
            object.__setattr__(self, '_vertex_tuples', ring)
        return ring

    def _index(self, segment: npt.ArrayLike, tau: npt.ArrayLike
               ) -> Tuple[np.ndarray, np.ndarray]:
        seg, tt = np.broadcast_arrays(np.asarray(segment), np.asarray(tau, dtype=float))
        seg = seg.ravel()
        if seg.size and (not np.issubdtype(seg.dtype, np.integer)
                         or np.any((seg < 0) | (seg >= self.n_segments))):
            raise InvalidInputError(f'segment indices must be integers in '
                                    f'[0, {self.n_segments})', field='segment')
        return seg.astype(int), tt.ravel()

    def evaluate(self, segment: npt.ArrayLike, tau: npt.ArrayLike) -> np.ndarray:
        r"""
        Return boundary points.

        Parameters
        ----------
        segment : int or array_like of int
            Segment indices.
        tau : float or array_like
            Local parameters (broadcast against ``segment``), normally in [0, 1].

        Returns
        -------
        numpy.ndarray, shape (k, 2)
            :math:`s_i(\tau)` in the part frame, ``k`` the broadcast size.

        """
        seg, tt = self._index(segment, tau)
        return bezier_eval(self._bezier[seg], tt)

    def tangent(self, segment: npt.ArrayLike, tau: npt.ArrayLike) -> np.ndarray:
        r"""Return :math:`ds_i / d\tau` (not normalised), shape ``(k, 2)``, part frame."""
        seg, tt = self._index(segment, tau)
        return bezier_eval(bezier_derivative_ctrl(self._bezier[seg]), tt)

    def inward_normal(self, segment: npt.ArrayLike, tau: npt.ArrayLike) -> np.ndarray:
        """
        Return the unit inward normals, shape ``(k, 2)``, part frame.

        The left normal of the tangent, :math:`n = (-t_y, t_x) / |t|`, which points
        into the part because the boundary is counter-clockwise.  NaN where the
        tangent vanishes (a cusp).
        """
        tan = self.tangent(segment, tau)
        return self.normals_from_tangents(tan, np.linalg.norm(tan, axis=1))

    @staticmethod
    def normals_from_tangents(tangent: np.ndarray, norm: np.ndarray) -> np.ndarray:
        r"""
        Return :meth:`inward_normal` from the tangents and their norms.

        Parameters
        ----------
        tangent : numpy.ndarray
            ``(k, 2)`` :math:`t` (:meth:`tangent`).
        norm : numpy.ndarray
            ``(k,)`` :math:`|t|`.

        Returns
        -------
        numpy.ndarray
            ``(k, 2)`` :math:`(-t_y, t_x) / |t|`, NaN where :math:`|t| = 0`.

        """
        with np.errstate(divide='ignore', invalid='ignore'):
            out = np.stack([-tangent[:, 1], tangent[:, 0]], axis=1) / norm[:, None]
        out[norm == 0] = np.nan
        return out

    def arc_length(self, segment: int, tau0: float, tau1: float) -> float:
        r"""
        Return the arc length of segment ``segment`` between ``tau0`` and ``tau1``.

        .. math:: L = \int_{\tau_0}^{\tau_1} |s_i'(\tau)| \, d\tau

        by composite 16-point Gauss-Legendre quadrature, doubling the number of
        panels until two successive estimates agree to 1e-13 relative (about
        1e-9 relative or better for any curve without cusps).  Negative when
        ``tau1 < tau0``.
        """
        seg, _ = self._index(segment, 0.0)
        if seg.size != 1:
            raise InvalidInputError('segment must be a single index', field='segment')
        return float(bezier_arc_lengths(self._bezier[seg], np.array([float(tau0)]),
                                        np.array([float(tau1)]))[0])

    def segment_lengths(self) -> np.ndarray:
        """Return the arc length of every segment, shape ``(n_segments,)`` (read-only)."""
        lengths = self.__dict__.get('_segment_lengths')
        if lengths is None:     # computed once: the boundary is immutable
            n = self.n_segments
            lengths = bezier_arc_lengths(self._bezier, np.zeros(n), np.ones(n))
            lengths.setflags(write=False)
            object.__setattr__(self, '_segment_lengths', lengths)
        return lengths

    @property
    def perimeter(self) -> float:
        """Total arc length of the boundary."""
        return float(np.sum(self.segment_lengths()))

    def polyline(self, samples_per_segment: int = 32) -> np.ndarray:
        r"""
        Return a closed polyline through the boundary (for plotting).

        Parameters
        ----------
        samples_per_segment : int
            Points per segment, at :math:`\tau = j / m`, ``j = 0 .. m - 1``.

        Returns
        -------
        numpy.ndarray, shape (n_segments * samples_per_segment + 1, 2)
            Part frame; the last point repeats the first.

        """
        m = int(samples_per_segment)
        if m < 1:
            raise InvalidInputError('samples_per_segment must be >= 1',
                                    field='samples_per_segment')
        tau = np.arange(m) / m
        pts = bezier_eval(self._bezier[:, None], tau[None, :]).reshape(-1, 2)
        return np.vstack([pts, pts[:1]])

    def contains(self, point: npt.ArrayLike) -> bool:
        r"""
        Return whether a point (part frame) lies in the closed region of the part.

        Points within ``1e-12 * scale`` of the boundary (found as exact
        intersections of the horizontal and vertical lines through the point
        with the segments) count as inside.  Otherwise the crossing number of
        the ray in the +x direction is computed from the exact real roots of
        :math:`y_i(\tau) = p_y` on every segment, and the point is inside when it
        is odd.
        """
        p = np.asarray(point, dtype=float)
        if p.shape != (2,) or not np.all(np.isfinite(p)):
            raise InvalidInputError('point must be two finite numbers', field='point')
        dirs = np.array([[1.0, 0.0], [0.0, 1.0]])
        cast = _cast(self._bezier, np.stack([p, p]), dirs)
        if np.any(cast.on_line):
            return True
        return bool(cast.crossings[0] % 2 == 1)
