r"""
Planar part boundaries, Bezier pieces, poses, ray casting and fixel gaps.

The boundary of a part is a closed curve made of segments, each defined
parametrically on a local parameter (paper eq. (28))

.. math::

    s(\tau) = (x(\tau), y(\tau)), \qquad \tau \in [0, 1].

Two kinds are supported: a polygon (segment ``i`` is the straight edge from
point ``i`` to point ``i + 1 mod n``) and a closed uniform cubic B-spline
(segment ``i`` uses the control points ``i .. i + 3 mod n``).  Every segment is
also available in Bezier form, whose control polygon bounds the segment
(paper §4.1, assumption 2) and whose hodograph bounds its tangent directions
(assumption 3, eq. (29)); :mod:`seating_planner.wrench_bounds` builds on this.

Conventions: SI units; the part frame has its origin at the centre of mass; a
pose ``(x, y, theta)`` maps the part frame into the fixture frame,

.. math::

    p_{fixture} = R(\theta)\, p_{part} + (x, y)^T.
"""

from dataclasses import dataclass, field
import math
from typing import Tuple

import numpy as np
import numpy.typing as npt

from seating_planner.errors import GeometryError, InvalidInputError

#: Boundary kinds and the polynomial degree of their segments.
KIND_DEGREES = {'polygon': 1, 'bspline': 3}

#: Samples per segment of the dense polyline used to check a B-spline
#: boundary's orientation and self-intersection.
BSPLINE_CHECK_SAMPLES = 64

#: Relative tolerance (times the geometric scale) of coincidence and on-boundary tests.
RELATIVE_TOLERANCE = 1e-12

#: Largest accepted boundary coordinate [m]: far beyond any part, and small enough that
#: squared lengths and areas stay finite (1e300 overflows them).
MAX_COORDINATE = 1e6

_GAUSS_ORDER = 16
_GAUSS_NODES, _GAUSS_WEIGHTS = np.polynomial.legendre.leggauss(_GAUSS_ORDER)


# ----------------------------------------------------------------------------------------------
# Small vector helpers
# ----------------------------------------------------------------------------------------------

def cross2(a: npt.ArrayLike, b: npt.ArrayLike) -> np.ndarray:
    r"""
    Return the planar cross product of two (broadcast) arrays of 2-vectors.

    Parameters
    ----------
    a, b : array_like, shape (..., 2)
        Vectors; the leading dimensions broadcast.

    Returns
    -------
    numpy.ndarray, shape (...)
        .. math:: a \times b = a_x b_y - a_y b_x.

    """
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def _rotation(theta: float) -> np.ndarray:
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s], [s, c]])


def pose_matrix(pose: npt.ArrayLike) -> Tuple[np.ndarray, np.ndarray]:
    r"""
    Return the rotation and translation of a pose.

    Parameters
    ----------
    pose : array_like, shape (3,)
        ``(x, y, theta)``: position of the centre of mass in the fixture frame and
        orientation of the part.

    Returns
    -------
    R : numpy.ndarray, shape (2, 2)
        Rotation matrix :math:`R(\theta)`.
    t : numpy.ndarray, shape (2,)
        Translation ``(x, y)``.

    Raises
    ------
    InvalidInputError
        If ``pose`` is not three finite numbers.

    """
    try:
        pose = np.asarray(pose, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f'pose must be three numbers (x, y, theta): {exc}',
                                field='pose') from None
    if pose.shape != (3,):
        raise InvalidInputError(f'pose must have shape (3,), got {pose.shape}', field='pose')
    if not np.all(np.isfinite(pose)):
        raise InvalidInputError('pose must be finite', field='pose')
    return _rotation(float(pose[2])), pose[:2].copy()


def to_fixture(pose: npt.ArrayLike, points_part: npt.ArrayLike) -> np.ndarray:
    r"""
    Map points from the part frame into the fixture frame.

    Parameters
    ----------
    pose : array_like, shape (3,)
        ``(x, y, theta)``.
    points_part : array_like, shape (..., 2)
        Points in the part frame.

    Returns
    -------
    numpy.ndarray, shape (..., 2)
        .. math:: p_{fixture} = R(\theta) p_{part} + (x, y)^T.

    """
    rot, trans = pose_matrix(pose)
    return np.asarray(points_part, dtype=float) @ rot.T + trans


def to_part(pose: npt.ArrayLike, points_fixture: npt.ArrayLike) -> np.ndarray:
    r"""
    Map points from the fixture frame into the part frame (inverse of :func:`to_fixture`).

    Parameters
    ----------
    pose : array_like, shape (3,)
        ``(x, y, theta)``.
    points_fixture : array_like, shape (..., 2)
        Points in the fixture frame.

    Returns
    -------
    numpy.ndarray, shape (..., 2)
        .. math:: p_{part} = R(\theta)^T (p_{fixture} - (x, y)^T).

    """
    rot, trans = pose_matrix(pose)
    return (np.asarray(points_fixture, dtype=float) - trans) @ rot


def rotate(theta: float, vectors: npt.ArrayLike) -> np.ndarray:
    r"""
    Rotate vectors by an angle.

    Parameters
    ----------
    theta : float
        Angle in radians (counter-clockwise positive).
    vectors : array_like, shape (..., 2)
        Vectors to rotate.

    Returns
    -------
    numpy.ndarray, shape (..., 2)
        :math:`R(\theta) v` for each vector ``v``.

    """
    return np.asarray(vectors, dtype=float) @ _rotation(float(theta)).T


# ----------------------------------------------------------------------------------------------
# Bezier curves (batched)
# ----------------------------------------------------------------------------------------------

def _bernstein(degree: int, t: np.ndarray) -> np.ndarray:
    """Return the Bernstein basis of ``degree`` at ``t``: shape ``t.shape + (degree + 1,)``."""
    t = np.asarray(t, dtype=float)[..., None]
    j = np.arange(degree + 1)
    comb = np.array([math.comb(degree, int(i)) for i in j], dtype=float)
    return comb * t ** j * (1.0 - t) ** (degree - j)


def _bernstein_scalar(coeffs: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Evaluate scalar Bernstein polynomials: ``coeffs (..., d+1)``, ``t (...)`` -> ``(...)``."""
    coeffs = np.asarray(coeffs, dtype=float)
    return np.sum(_bernstein(coeffs.shape[-1] - 1, t) * coeffs, axis=-1)


def bezier_eval(ctrl: npt.ArrayLike, t: npt.ArrayLike) -> np.ndarray:
    r"""
    Evaluate Bezier curves.

    Parameters
    ----------
    ctrl : array_like, shape (..., d + 1, 2)
        Control points :math:`B_j` of each curve.
    t : array_like
        Parameters, broadcastable against ``ctrl.shape[:-2]`` (a scalar, or one
        value per curve; pass ``ctrl[:, None]`` to evaluate ``(k, m)`` parameters).

    Returns
    -------
    numpy.ndarray, shape (broadcast(...), 2)
        .. math:: B(t) = \sum_{j=0}^{d} \binom{d}{j} t^j (1 - t)^{d - j} B_j.

    """
    ctrl = np.asarray(ctrl, dtype=float)
    basis = _bernstein(ctrl.shape[-2] - 1, t)
    return np.sum(basis[..., None] * ctrl, axis=-2)


def bezier_derivative_ctrl(ctrl: npt.ArrayLike) -> np.ndarray:
    r"""
    Return the hodograph control vectors of Bezier curves.

    Parameters
    ----------
    ctrl : array_like, shape (..., d + 1, 2)
        Control points, ``d >= 1``.

    Returns
    -------
    numpy.ndarray, shape (..., d, 2)
        :math:`H_j = d (B_{j+1} - B_j)`, so that
        :math:`B'(t) = \sum_{j=0}^{d-1} \binom{d-1}{j} t^j (1-t)^{d-1-j} H_j`; the
        tangent directions lie in the cone of the :math:`H_j` (nonnegative weights).

    """
    ctrl = np.asarray(ctrl, dtype=float)
    degree = ctrl.shape[-2] - 1
    return degree * np.diff(ctrl, axis=-2)


def bezier_split(ctrl: npt.ArrayLike,
                 t: npt.ArrayLike) -> Tuple[np.ndarray, np.ndarray]:
    r"""
    Split Bezier curves at a parameter (de Casteljau).

    Parameters
    ----------
    ctrl : array_like, shape (..., d + 1, 2)
        Control points (a batch of ``k`` curves, typically ``(k, d + 1, 2)``).
    t : float or array_like, shape broadcastable to ``ctrl.shape[:-2]``
        Split parameters, scalar or ``(k,)``.

    Returns
    -------
    left, right : numpy.ndarray, shape (..., d + 1, 2)
        Control points of the parts :math:`\tau \in [0, t]` and :math:`[t, 1]`,
        each reparametrised onto :math:`[0, 1]`.

    """
    pts = np.asarray(ctrl, dtype=float)
    tt = np.asarray(t, dtype=float)[..., None, None]
    left = [pts[..., 0, :]]
    right = [pts[..., -1, :]]
    for _ in range(pts.shape[-2] - 1):
        pts = (1.0 - tt) * pts[..., :-1, :] + tt * pts[..., 1:, :]
        left.append(pts[..., 0, :])
        right.append(pts[..., -1, :])
    left = np.stack(np.broadcast_arrays(*left), axis=-2)
    right = np.stack(np.broadcast_arrays(*right[::-1]), axis=-2)
    return left, right


def bezier_restrict(ctrl: npt.ArrayLike, tau0: npt.ArrayLike,
                    tau1: npt.ArrayLike) -> np.ndarray:
    r"""
    Return the control points of sub-curves (blossoming).

    The sub-curve of curve ``B`` on :math:`[\tau_0, \tau_1]`, reparametrised as
    :math:`u \mapsto B(\tau_0 + (\tau_1 - \tau_0) u)`, has the control points

    .. math:: C_j = b(\underbrace{\tau_0, ..., \tau_0}_{d - j},
                      \underbrace{\tau_1, ..., \tau_1}_{j}),

    where ``b`` is the blossom (polar form) of ``B``, evaluated by de Casteljau
    steps with varying parameters.  This is stable for any ``tau0``, ``tau1``
    (including ``tau0 == tau1`` and ``tau0 > tau1``, which reverses the piece).
    A piece keeps its ``(segment, tau0, tau1)`` in the original coordinates; this
    function only produces its Bezier control points.

    Parameters
    ----------
    ctrl : array_like, shape (..., d + 1, 2)
        Control points of each curve (batch ``(k, d + 1, 2)``).
    tau0, tau1 : array_like, shape broadcastable to ``ctrl.shape[:-2]``
        Sub-interval ends, scalars or ``(k,)``.

    Returns
    -------
    numpy.ndarray, shape (..., d + 1, 2)
        Control points of the sub-curves.

    """
    ctrl = np.asarray(ctrl, dtype=float)
    u0 = np.asarray(tau0, dtype=float)[..., None, None]
    u1 = np.asarray(tau1, dtype=float)[..., None, None]
    degree = ctrl.shape[-2] - 1
    out = []
    for j in range(degree + 1):
        pts = ctrl
        for u in [u0] * (degree - j) + [u1] * j:
            pts = (1.0 - u) * pts[..., :-1, :] + u * pts[..., 1:, :]
        out.append(pts[..., 0, :])
    return np.stack(np.broadcast_arrays(*out), axis=-2)


# ----------------------------------------------------------------------------------------------
# Polynomial roots (batched, degree <= 3)
# ----------------------------------------------------------------------------------------------

# Power coefficients (c0 .. cd) of a Bernstein polynomial: c = b @ _BERN_TO_POWER[d].T
_BERN_TO_POWER = {
    1: np.array([[1.0, 0.0], [-1.0, 1.0]]),
    3: np.array([[1.0, 0.0, 0.0, 0.0],
                 [-3.0, 3.0, 0.0, 0.0],
                 [3.0, -6.0, 3.0, 0.0],
                 [-1.0, 3.0, -3.0, 1.0]]),
}


def _power_coefficients(bern: np.ndarray) -> np.ndarray:
    """Return power coefficients ``(m, 4)`` (c0..c3) of Bernstein polynomials ``(m, d+1)``."""
    degree = bern.shape[-1] - 1
    power = bern @ _BERN_TO_POWER[degree].T
    out = np.zeros(bern.shape[:-1] + (4,))
    out[..., :degree + 1] = power
    return out


def _roots_linear(bern: np.ndarray) -> np.ndarray:
    r"""
    Return the root in ``[0, 1]`` of linear Bernstein polynomials (polygon edges).

    The same rules as the general case of :func:`_roots_unit_interval`
    (a slope below 1e-7 of the coefficient scale counts as constant: no root;
    roots within 1e-9 of the interval are clipped into it), in closed form:
    :math:`\tau = f_0 / (f_0 - f_1)`.
    """
    f0, f1 = bern[:, 0], bern[:, 1]
    slope = f1 - f0
    scale = np.maximum(np.abs(f0), np.abs(slope))
    sloped = np.abs(slope) > 1e-7 * scale
    with np.errstate(divide='ignore', invalid='ignore'):
        t = np.where(sloped, -f0 / np.where(sloped, slope, 1.0), np.nan)
    eps = 1e-9
    out = np.full((bern.shape[0], 3), np.nan)
    out[:, 0] = np.where((t >= -eps) & (t <= 1.0 + eps), np.clip(t, 0.0, 1.0), np.nan)
    return out


def _roots_unit_interval(bern: np.ndarray) -> np.ndarray:
    """
    Return the real roots in ``[0, 1]`` of scalar Bernstein polynomials.

    Parameters
    ----------
    bern : numpy.ndarray, shape (m, d + 1)
        Bernstein coefficients, ``d`` in ``{1, 3}``.

    Returns
    -------
    numpy.ndarray, shape (m, 3)
        Roots (ascending per row), NaN where there are fewer than three.  Cubics
        are solved by batched companion-matrix eigenvalues, lower effective
        degrees by closed forms, then every root is polished by guarded Newton
        steps on the full polynomial.  Identically zero rows have no roots.

    """
    m = bern.shape[0]
    if bern.shape[1] == 2:
        return _roots_linear(bern)
    coef = _power_coefficients(bern)
    scale = np.max(np.abs(coef), axis=1)
    roots = np.full((m, 3), np.nan, dtype=complex)
    if m == 0:
        return roots.real
    safe = np.where(scale > 0, scale, 1.0)
    c = coef / safe[:, None]
    small = 1e-7
    cubic = np.abs(c[:, 3]) > small
    quad = ~cubic & (np.abs(c[:, 2]) > small)
    lin = ~cubic & ~quad & (np.abs(c[:, 1]) > small)
    if np.any(cubic):
        cc = c[cubic]
        comp = np.zeros((cc.shape[0], 3, 3))
        comp[:, 0, :] = -cc[:, [2, 1, 0]] / cc[:, 3:4]
        comp[:, 1, 0] = 1.0
        comp[:, 2, 1] = 1.0
        roots[cubic] = np.linalg.eigvals(comp)
    if np.any(quad):
        a, b, cq = c[quad, 2], c[quad, 1], c[quad, 0]
        disc = b * b - 4.0 * a * cq
        # Accept slightly negative discriminants (tangency) as a double root.
        near = disc >= -1e-12 * np.maximum(b * b, np.abs(4.0 * a * cq))
        sq = np.sqrt(np.where(near, np.maximum(disc, 0.0), 0.0))
        q = -0.5 * (b + np.where(b >= 0, sq, -sq))
        with np.errstate(divide='ignore', invalid='ignore'):
            r1 = np.where(q != 0, q / a, 0.0)
            r2 = np.where(q != 0, cq / np.where(q != 0, q, 1.0), 0.0)
        qr = np.full((a.shape[0], 3), np.nan, dtype=complex)
        qr[:, 0] = np.where(near, r1, np.nan)
        qr[:, 1] = np.where(near, r2, np.nan)
        roots[quad] = qr
    if np.any(lin):
        lr = np.full((int(np.count_nonzero(lin)), 3), np.nan, dtype=complex)
        lr[:, 0] = -c[lin, 0] / c[lin, 1]
        roots[lin] = lr
    real = np.abs(roots.imag) <= 1e-6 * np.maximum(1.0, np.abs(roots.real))
    t = np.where(real, roots.real, np.nan)
    # Polish with guarded Newton steps on the full cubic.
    for _ in range(4):
        p = ((c[:, 3:4] * t + c[:, 2:3]) * t + c[:, 1:2]) * t + c[:, 0:1]
        dp = (3.0 * c[:, 3:4] * t + 2.0 * c[:, 2:3]) * t + c[:, 1:2]
        with np.errstate(divide='ignore', invalid='ignore'):
            step = np.where(dp != 0, p / np.where(dp != 0, dp, 1.0), 0.0)
        tn = t - step
        pn = ((c[:, 3:4] * tn + c[:, 2:3]) * tn + c[:, 1:2]) * tn + c[:, 0:1]
        t = np.where(np.abs(pn) < np.abs(p), tn, t)
    eps = 1e-9
    t = np.where((t >= -eps) & (t <= 1.0 + eps), np.clip(t, 0.0, 1.0), np.nan)
    t[scale == 0] = np.nan
    return np.sort(t, axis=1)


# ----------------------------------------------------------------------------------------------
# Segment intersection (for simplicity checks)
# ----------------------------------------------------------------------------------------------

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


# ----------------------------------------------------------------------------------------------
# Boundary
# ----------------------------------------------------------------------------------------------

_BSPLINE_TO_BEZIER = np.array([[1.0, 4.0, 1.0, 0.0],
                               [0.0, 4.0, 2.0, 0.0],
                               [0.0, 2.0, 4.0, 0.0],
                               [0.0, 1.0, 4.0, 1.0]]) / 6.0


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
        """Validate the boundary and store read-only arrays."""
        if not isinstance(self.kind, str) or self.kind not in KIND_DEGREES:
            raise GeometryError(
                f'unknown boundary kind {self.kind!r}; expected one of '
                f'{sorted(KIND_DEGREES)}', field='part.boundary.kind')
        fld = 'part.boundary.points'
        try:
            pts = np.array(self.points, dtype=float)
        except (TypeError, ValueError) as exc:
            raise GeometryError(f'points must be an (n, 2) array of numbers: {exc}',
                                field=fld) from None
        if pts.ndim != 2 or pts.shape[1] != 2:
            raise GeometryError(f'points must have shape (n, 2), got {pts.shape}', field=fld)
        n = pts.shape[0]
        minimum = 3 if self.kind == 'polygon' else 4
        if n < minimum:
            raise GeometryError(f'a {self.kind} boundary needs at least {minimum} points, '
                                f'got {n}', field=fld)
        bad = ~np.all(np.isfinite(pts), axis=1)
        if np.any(bad):
            i = int(np.argmax(bad))
            raise GeometryError(f'point {i} is not finite: {pts[i].tolist()}', field=fld)
        huge = np.max(np.abs(pts), axis=1) > MAX_COORDINATE
        if np.any(huge):
            i = int(np.argmax(huge))
            raise GeometryError(f'point {i} is beyond +-{MAX_COORDINATE:g} m: {pts[i].tolist()}',
                                field=fld)
        scale = float(np.max(np.abs(pts - pts.mean(axis=0))))
        tol = RELATIVE_TOLERANCE * max(scale, float(np.max(np.abs(pts))))
        step = np.linalg.norm(np.roll(pts, -1, axis=0) - pts, axis=1)
        short = step <= tol
        if np.any(short):
            i = int(np.argmax(short))
            raise GeometryError(
                f'points {i} and {(i + 1) % n} coincide: zero-length edge between them '
                f'(consecutive points must be distinct)', field=fld)
        pts.setflags(write=False)
        object.__setattr__(self, 'points', pts)
        if self.kind == 'polygon':
            bez = np.stack([pts, np.roll(pts, -1, axis=0)], axis=1)
        else:
            idx = (np.arange(n)[:, None] + np.arange(4)[None, :]) % n
            bez = np.einsum('jm,imc->ijc', _BSPLINE_TO_BEZIER, pts[idx])
            spread = np.max(np.linalg.norm(bez - bez[:, :1], axis=2), axis=1)
            flat = spread <= tol
            if np.any(flat):
                i = int(np.argmax(flat))
                raise GeometryError(f'segment {i} (control points {i}..{(i + 3) % n}) has '
                                    f'zero length: its Bezier control points coincide',
                                    field=fld)
        bez.setflags(write=False)
        object.__setattr__(self, '_bezier', bez)
        object.__setattr__(self, '_scale', max(scale, float(np.max(np.abs(bez)))))
        if self.kind == 'polygon':
            ring = pts
        else:
            ring = self.polyline(BSPLINE_CHECK_SAMPLES)[:-1]
        crossing = _first_self_intersection(ring)
        if crossing is not None:
            i, j = crossing
            if self.kind == 'polygon':
                raise GeometryError(
                    f'the boundary intersects itself: edge {i} (points {i}->{(i + 1) % n}) '
                    f'meets edge {j} (points {j}->{(j + 1) % n})', field=fld)
            si, sj = i // BSPLINE_CHECK_SAMPLES, j // BSPLINE_CHECK_SAMPLES
            raise GeometryError(
                f'the boundary curve intersects itself near segments {si} and {sj} '
                f'(sampled check, {BSPLINE_CHECK_SAMPLES} samples per segment)', field=fld)
        area = _shoelace(ring)
        if abs(area) <= RELATIVE_TOLERANCE * self._scale ** 2:
            raise GeometryError('the boundary encloses no area', field=fld)
        if area < 0:
            raise GeometryError(
                f'the boundary is clockwise (signed area {area:.6g}); list the points in '
                f'counter-clockwise order (reverse the point order)', field=fld)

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
        norm = np.linalg.norm(tan, axis=1, keepdims=True)
        with np.errstate(divide='ignore', invalid='ignore'):
            out = np.stack([-tan[:, 1], tan[:, 0]], axis=1) / norm
        out[norm[:, 0] == 0] = np.nan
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
        return float(_arc_lengths(self._bezier[seg], np.array([float(tau0)]),
                                  np.array([float(tau1)]))[0])

    def segment_lengths(self) -> np.ndarray:
        """Return the arc length of every segment, shape ``(n_segments,)`` (read-only)."""
        lengths = self.__dict__.get('_segment_lengths')
        if lengths is None:     # computed once: the boundary is immutable
            n = self.n_segments
            lengths = _arc_lengths(self._bezier, np.zeros(n), np.ones(n))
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


def _arc_lengths(bez: np.ndarray, tau0: np.ndarray, tau1: np.ndarray) -> np.ndarray:
    """Arc lengths of Bezier curves ``bez (m, d+1, 2)`` between ``tau0`` and ``tau1`` ``(m,)``."""
    hodo = bezier_derivative_ctrl(bez)
    previous = None
    for level in range(13):
        panels = 2 ** level
        edges = np.linspace(0.0, 1.0, panels + 1)
        # Quadrature nodes in [0, 1]: (panels * order,), weights summing to 1.
        u = ((edges[:-1, None] + edges[1:, None]) / 2
             + (edges[1:, None] - edges[:-1, None]) / 2 * _GAUSS_NODES).ravel()
        w = (np.tile(_GAUSS_WEIGHTS, panels) / (2 * panels))
        tt = tau0[:, None] + (tau1 - tau0)[:, None] * u[None, :]
        speed = np.linalg.norm(bezier_eval(hodo[:, None], tt), axis=2)
        length = (tau1 - tau0) * (speed @ w)
        if previous is not None and np.all(
                np.abs(length - previous) <= 1e-13 * np.maximum(np.abs(length), 1e-300)):
            return length
        previous = length
    return length


# ----------------------------------------------------------------------------------------------
# Ray casting
# ----------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class _Cast:
    """Batched result of casting ``k`` rays (part frame, unit directions)."""

    hit: np.ndarray        # (k,) bool: the forward ray (s >= 0) meets the boundary
    distance: np.ndarray   # (k,) first hit distance (NaN if none)
    segment: np.ndarray    # (k,) int segment of the first hit (-1 if none)
    tau: np.ndarray        # (k,) local parameter of the first hit (NaN if none)
    crossings: np.ndarray  # (k,) int boundary crossings of the forward ray, s > tolerance
    on_line: np.ndarray    # (k,) bool: the origin lies on the boundary (|s| <= tolerance)
    tolerance: np.ndarray  # (k,) the distance tolerance used


def _cast(bez: np.ndarray, origins: np.ndarray, dirs: np.ndarray) -> _Cast:
    r"""
    Cast rays against Bezier segments, all in the same frame.

    Parameters
    ----------
    bez : numpy.ndarray, shape (n, d + 1, 2)
        Segments of a closed curve, in order.
    origins, dirs : numpy.ndarray, shape (k, 2)
        Ray origins and unit directions.

    Notes
    -----
    For ray ``r`` and segment ``i`` the signed distance of the curve from the
    line and the coordinate along the line,

    .. math::

        f(\tau) = \hat{d} \times (B_i(\tau) - o), \qquad
        s(\tau) = \hat{d} \cdot (B_i(\tau) - o),

    are polynomials of the segment's degree whose Bernstein coefficients are
    those expressions applied to the control points.  Intersections with the
    line are the real roots of ``f`` in [0, 1]; a segment lying on the line
    (``f`` identically zero) contributes its ends and the roots of ``s``.
    Crossings are counted with the half-open rule: the curve is split at the
    roots into pieces classified as *above* (``f > tol``) or not, and every
    change of class around the closed curve at a point with ``s > tol`` is a
    crossing (tangencies give two changes at one point, so parity is robust).

    """
    k, n, d1 = origins.shape[0], bez.shape[0], bez.shape[1]
    rel = bez[None, :, :, :] - origins[:, None, None, :]           # (k, n, d+1, 2)
    tol = RELATIVE_TOLERANCE * np.max(np.abs(rel), axis=(1, 2, 3))  # (k,)
    dd = dirs[:, None, None, :]
    f = cross2(dd, rel)                                            # (k, n, d+1)
    s = np.sum(dd * rel, axis=-1)                                  # (k, n, d+1)
    fr = _roots_unit_interval(f.reshape(k * n, d1)).reshape(k, n, 3)
    flat = np.max(np.abs(f), axis=2) <= tol[:, None]               # (k, n) segment on the line
    fr[flat] = np.nan
    cand = np.full((k, n, 8), np.nan)
    cand[:, :, :3] = fr
    if np.any(flat):
        sub = np.full((int(np.count_nonzero(flat)), 5), np.nan)
        sub[:, 0] = 0.0
        sub[:, 1] = 1.0
        sub[:, 2:] = _roots_unit_interval(s[flat])
        cand[flat, 3:] = sub
    ok = ~np.isnan(cand)
    s_c = _bernstein_scalar(s[:, :, None, :], np.where(ok, cand, 0.0))   # (k, n, 8)
    s_c = np.where(ok, s_c, np.nan)
    tol3 = tol[:, None, None]
    on_line = np.any(np.abs(s_c) <= tol3, axis=(1, 2))
    fwd = ok & (s_c >= -tol3)
    s_f = np.where(fwd, np.maximum(s_c, 0.0), np.inf).reshape(k, n * 8)
    best = np.argmin(s_f, axis=1)
    hit = np.isfinite(s_f[np.arange(k), best])
    distance = np.where(hit, s_f[np.arange(k), best], np.nan)
    distance = np.where(distance <= tol, 0.0, distance)
    segment = np.where(hit, best // 8, -1)
    tau = np.where(hit, cand.reshape(k, n * 8)[np.arange(k), best], np.nan)
    # Crossing count of the forward ray (half-open rule on the sign of f).
    brk = np.concatenate([np.zeros((k, n, 1)), np.where(np.isnan(fr), 1.0, fr),
                          np.ones((k, n, 1))], axis=2)
    brk = np.sort(brk, axis=2)                                     # (k, n, 5)
    mid = 0.5 * (brk[:, :, :-1] + brk[:, :, 1:])                   # (k, n, 4)
    above = _bernstein_scalar(f[:, :, None, :], mid) > tol3
    above = above.reshape(k, n * 4)
    change = above != np.roll(above, -1, axis=1)
    s_at = _bernstein_scalar(s[:, :, None, :], brk[:, :, 1:]).reshape(k, n * 4)
    crossings = np.sum(change & (s_at > tol[:, None]), axis=1)
    return _Cast(hit=hit, distance=distance, segment=segment.astype(int), tau=tau,
                 crossings=crossings.astype(int), on_line=on_line, tolerance=tol)


@dataclass(frozen=True)
class RayHit:
    """
    First intersection of a ray with a placed boundary.

    Attributes
    ----------
    distance : float
        Euclidean distance from the ray origin to the hit point (0 when the
        origin is on the boundary, within ``1e-12`` relative).
    segment : int
        Segment hit.
    tau : float
        Local parameter of the hit on that segment.
    point : numpy.ndarray, shape (2,)
        Hit point, fixture frame (evaluated on the curve).
    crossings : int
        Number of boundary crossings of the whole forward ray beyond the origin
        (odd means the origin is inside the part).

    """

    distance: float
    segment: int
    tau: float
    point: np.ndarray
    crossings: int


def _rays_part_frame(pose: npt.ArrayLike, origins: np.ndarray,
                     directions: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    rot, trans = pose_matrix(pose)
    return (origins - trans) @ rot, directions @ rot


def ray_hit(boundary: Boundary, pose: npt.ArrayLike, origin: npt.ArrayLike,
            direction: npt.ArrayLike) -> RayHit | None:
    r"""
    Return the first intersection of a ray with the boundary placed at ``pose``.

    The ray is :math:`o + s \hat{d}`, :math:`s \ge 0`, in the fixture frame.  It is
    mapped into the part frame and intersected exactly with every segment:
    polygon edges through the linear equation :math:`\hat{d} \times (B(\tau) - o) = 0`
    (a 2x2 solve), cubic segments through the real roots in [0, 1] of the cubic
    :math:`\hat{d}_\perp \cdot (B(\tau) - o) = 0` (batched companion-matrix
    eigenvalues, polished by Newton steps).

    Parameters
    ----------
    boundary : Boundary
        The part boundary (part frame).
    pose : array_like, shape (3,)
        Part pose ``(x, y, theta)``.
    origin : array_like, shape (2,)
        Ray origin, fixture frame.
    direction : array_like, shape (2,)
        Ray direction, fixture frame (any nonzero length; normalised).

    Returns
    -------
    RayHit or None
        None when the forward ray misses the boundary.

    """
    o = np.asarray(origin, dtype=float)
    d = np.asarray(direction, dtype=float)
    if o.shape != (2,) or not np.all(np.isfinite(o)):
        raise InvalidInputError('origin must be two finite numbers', field='origin')
    norm = float(np.linalg.norm(d)) if d.shape == (2,) else 0.0
    if not np.isfinite(norm) or norm == 0.0:
        raise InvalidInputError('direction must be a finite nonzero 2-vector',
                                field='direction')
    op, dp = _rays_part_frame(pose, o[None, :], (d / norm)[None, :])
    cast = _cast(boundary.bezier(), op, dp)
    if not cast.hit[0]:
        return None
    seg, tau = int(cast.segment[0]), float(cast.tau[0])
    point = to_fixture(pose, boundary.evaluate(seg, tau)[0])
    return RayHit(distance=float(cast.distance[0]), segment=seg, tau=tau, point=point,
                  crossings=int(cast.crossings[0]))


# ----------------------------------------------------------------------------------------------
# Fixels
# ----------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class FixelGeometry:
    """
    Where the fixels' normal rays meet the part (fixture frame).

    Attributes
    ----------
    gaps : numpy.ndarray, shape (k,)
        Distance from each fixel along its unit normal to the part (0 in contact).
    points : numpy.ndarray, shape (k, 2)
        Hit points on the part boundary.
    r : numpy.ndarray, shape (k, 2)
        Hit points relative to the centre of mass, :math:`r_i = p_i - (x, y)`.
    segments : numpy.ndarray, shape (k,)
        Boundary segment of each hit.
    taus : numpy.ndarray, shape (k,)
        Local parameter of each hit.

    """

    gaps: np.ndarray
    points: np.ndarray
    r: np.ndarray
    segments: np.ndarray
    taus: np.ndarray


def fixel_contacts(boundary: Boundary, pose: npt.ArrayLike, positions: npt.ArrayLike,
                   normals: npt.ArrayLike) -> FixelGeometry:
    r"""
    Return the gaps and prospective contact points of fixels against a placed part.

    Fixel ``i`` at :math:`f_i` with unit inward normal :math:`\hat{n}_i` (pointing
    from the fixel into the part) casts the ray :math:`f_i + g \hat{n}_i`,
    :math:`g \ge 0`; its gap is the first :math:`g` where the ray meets the
    boundary placed at ``pose``, and the hit point is the contact point the part
    reaches when the gap closes by translation along the normal.

    Parameters
    ----------
    boundary : Boundary
        Part boundary (part frame).
    pose : array_like, shape (3,)
        Part pose ``(x, y, theta)`` in the fixture frame.
    positions : array_like, shape (k, 2)
        Fixel positions, fixture frame.
    normals : array_like, shape (k, 2)
        Fixel normals into the part, fixture frame (nonzero; normalised here).

    Returns
    -------
    FixelGeometry

    Raises
    ------
    GeometryError
        ``field='fixels'`` for malformed arrays; ``field='fixels[i]'`` when
        fixel ``i`` is not finite, has a zero normal, its normal ray misses the
        part, or it lies inside the part (penetration; the depth along the
        normal is given).  A fixel within ``1e-12`` (relative) of the boundary
        has gap 0 and is accepted.

    """
    try:
        pos = np.array(positions, dtype=float)
        nrm = np.array(normals, dtype=float)
    except (TypeError, ValueError) as exc:
        raise GeometryError(f'fixel positions and normals must be numbers: {exc}',
                            field='fixels') from None
    if pos.ndim != 2 or pos.shape[1] != 2 or nrm.shape != pos.shape:
        raise GeometryError(f'fixel positions and normals must both have shape (k, 2), got '
                            f'{pos.shape} and {nrm.shape}', field='fixels')
    k = pos.shape[0]
    finite = np.all(np.isfinite(pos), axis=1) & np.all(np.isfinite(nrm), axis=1)
    if not np.all(finite):
        i = int(np.argmin(finite))
        raise GeometryError('fixel position and normal must be finite', field=f'fixels[{i}]')
    length = np.linalg.norm(nrm, axis=1)
    if np.any(length == 0):
        i = int(np.argmax(length == 0))
        raise GeometryError('fixel normal is zero', field=f'fixels[{i}]')
    unit = nrm / length[:, None] if k else nrm
    rot, trans = pose_matrix(pose)
    if k == 0:
        empty = np.zeros((0, 2))
        return FixelGeometry(np.zeros(0), empty, empty, np.zeros(0, int), np.zeros(0))
    op, dp = _rays_part_frame(pose, np.vstack([pos, pos]), np.vstack([unit, -unit]))
    cast = _cast(boundary.bezier(), op, dp)
    for i in range(k):
        if cast.on_line[i]:
            continue
        if cast.crossings[i] % 2 == 1:
            depth = cast.distance[k + i]
            raise GeometryError(
                f'fixel at {pos[i].tolist()} lies inside the part at pose '
                f'{np.asarray(pose, dtype=float).tolist()} (penetration {depth:.6g} m '
                f'along the fixel normal)', field=f'fixels[{i}]')
        if not cast.hit[i]:
            raise GeometryError(
                f'the normal ray of the fixel at {pos[i].tolist()} in direction '
                f'{unit[i].tolist()} misses the part (does the normal point toward the '
                f'part?)', field=f'fixels[{i}]')
    seg = cast.segment[:k]
    tau = cast.tau[:k]
    gaps = np.where(cast.on_line[:k], 0.0, cast.distance[:k])
    points = bezier_eval(boundary.bezier()[seg], tau) @ rot.T + trans
    return FixelGeometry(gaps=gaps, points=points, r=points - trans, segments=seg, taus=tau)
