"""
The curve pieces of a drawing: elliptic (and circular) arcs and Bezier curves, exactly.

Each piece is kept as the drawing gave it (no sampling), and gives its end points, its
reverse, a polyline within a chord tolerance (:meth:`flatten`), and the line integrals
of Green's theorem (:meth:`green`) from which the area, centroid and second moments of
the region a closed chain of pieces bounds follow (:mod:`seating_planner.input.cad.mass`).
"""

from dataclasses import dataclass
import functools
import math
from typing import Tuple

import numpy as np

#: Gauss-Legendre points per panel of :meth:`Piece.green`: exact for the polynomials of a
#: Bezier curve up to degree 5 (the integrands have degree at most 4 d - 1).
GAUSS_POINTS = 24
#: Largest angle of one quadrature panel of an arc [rad]: the trigonometric integrands are
#: then integrated to rounding error.
ARC_PANEL = math.pi / 8
#: Most vertices one piece may flatten into (a tolerance finer than this allows is refused).
MAX_PIECE_VERTICES = 200000


class FlatteningError(ValueError):
    """A chord tolerance so fine that a piece would need too many vertices."""


@functools.lru_cache(maxsize=None)
def _gauss(n: int) -> Tuple[np.ndarray, np.ndarray]:
    """Return Gauss-Legendre nodes and weights on [0, 1]."""
    x, w = np.polynomial.legendre.leggauss(n)
    return 0.5 * (x + 1.0), 0.5 * w


def green_integrals(pts: np.ndarray, der: np.ndarray, weights: np.ndarray) -> np.ndarray:
    r"""
    Return the five Green's-theorem line integrals from quadrature points.

    With :math:`(x, y)` the points and :math:`(x', y')` the derivatives along the
    curve's parameter, the integrals (summed with ``weights``) are

    .. math::

        \oint \tfrac12 (x\,dy - y\,dx) = A, \quad
        \oint \tfrac12 x^2\,dy = \iint x, \quad
        -\oint \tfrac12 y^2\,dx = \iint y, \quad
        \oint \tfrac13 x^3\,dy = \iint x^2, \quad
        -\oint \tfrac13 y^3\,dx = \iint y^2

    over a closed counter-clockwise chain (each piece contributes its share).
    """
    x, y = pts[:, 0], pts[:, 1]
    dx, dy = der[:, 0], der[:, 1]
    terms = np.stack([0.5 * (x * dy - y * dx), 0.5 * x * x * dy, -0.5 * y * y * dx,
                      x ** 3 * dy / 3.0, -(y ** 3) * dx / 3.0])
    return terms @ weights


@dataclass(frozen=True)
class Arc:
    r"""
    An arc of an ellipse (a circle when ``u`` and ``v`` are orthogonal of equal length).

    :math:`p(\theta) = c + u \cos\theta + v \sin\theta` for :math:`\theta` from
    ``theta0`` to ``theta0 + sweep`` (the sweep's sign gives the direction).  Any
    affine image of a circle has this form, so transforms (an SVG skew, a DXF
    extrusion of -z) keep it exact.
    """

    centre: np.ndarray
    u: np.ndarray
    v: np.ndarray
    theta0: float
    sweep: float

    def point(self, theta) -> np.ndarray:
        """Return the points at angles ``theta`` (shape (k, 2))."""
        theta = np.atleast_1d(np.asarray(theta, dtype=float))
        return (self.centre[None, :] + np.cos(theta)[:, None] * self.u[None, :]
                + np.sin(theta)[:, None] * self.v[None, :])

    @property
    def start(self) -> np.ndarray:
        """Return the first point."""
        return self.point(self.theta0)[0]

    @property
    def end(self) -> np.ndarray:
        """Return the last point."""
        return self.point(self.theta0 + self.sweep)[0]

    @property
    def is_closed(self) -> bool:
        """Return whether the arc is a whole ellipse."""
        return abs(abs(self.sweep) - 2.0 * math.pi) <= 1e-12

    def reversed(self) -> 'Arc':
        """Return the same arc run the other way."""
        return Arc(self.centre, self.u, self.v, self.theta0 + self.sweep, -self.sweep)

    def bounds(self) -> np.ndarray:
        """Return the corners (lower, upper) of a box holding the whole ellipse, (2, 2)."""
        half = np.hypot(self.u, self.v)
        return np.stack([self.centre - half, self.centre + half])

    def _axis_norm(self) -> float:
        """Return the largest stretch of the map from the unit circle (its largest radius)."""
        return float(np.linalg.norm(np.stack([self.u, self.v], axis=1), 2))

    def flatten(self, tolerance: float) -> np.ndarray:
        r"""
        Return a polyline within ``tolerance`` of the arc: its vertices without the last.

        A chord of the unit circle over an angle :math:`\Delta` departs from it by
        :math:`1 - \cos(\Delta/2)`; the affine map to the ellipse stretches that by
        at most its largest radius, so equal angle steps meeting that bound are enough.
        """
        radius = self._axis_norm()
        ratio = min(tolerance / radius, 1.0)
        step = 2.0 * math.acos(1.0 - ratio)
        if not step > 0.0:
            raise FlatteningError(f'a chord tolerance of {tolerance:.3g} is below rounding')
        count = max(1, math.ceil(abs(self.sweep) / step - 1e-9))
        if self.is_closed:
            count = max(count, 3)
        if count > MAX_PIECE_VERTICES:
            raise FlatteningError(f'needs {count} vertices at this tolerance')
        return self.point(self.theta0 + self.sweep * np.arange(count) / count)

    def green(self) -> np.ndarray:
        """Return the five integrals of :func:`green_integrals` over the arc."""
        panels = max(1, math.ceil(abs(self.sweep) / ARC_PANEL))
        nodes, weights = _gauss(GAUSS_POINTS)
        t = (np.arange(panels)[:, None] + nodes[None, :]).ravel() / panels
        w = np.tile(weights, panels) / panels * self.sweep
        theta = self.theta0 + self.sweep * t
        der = (-np.sin(theta)[:, None] * self.u[None, :]
               + np.cos(theta)[:, None] * self.v[None, :])
        return green_integrals(self.point(theta), der, w)

    def transformed(self, matrix: np.ndarray, offset: np.ndarray) -> 'Arc':
        """Return the arc under ``x -> matrix @ x + offset``."""
        return Arc(matrix @ self.centre + offset, matrix @ self.u, matrix @ self.v,
                   self.theta0, self.sweep)


@dataclass(frozen=True)
class Bezier:
    """A Bezier curve of degree 1 (a line) to 5, by its control points ``ctrl`` (d + 1, 2)."""

    ctrl: np.ndarray

    @property
    def degree(self) -> int:
        """Return the degree."""
        return self.ctrl.shape[0] - 1

    @property
    def start(self) -> np.ndarray:
        """Return the first point."""
        return self.ctrl[0]

    @property
    def end(self) -> np.ndarray:
        """Return the last point."""
        return self.ctrl[-1]

    @property
    def is_closed(self) -> bool:
        """Return False: a Bezier piece alone never closes a contour."""
        return False

    def bounds(self) -> np.ndarray:
        """Return the corners (lower, upper) of the control points' box, (2, 2)."""
        return np.stack([self.ctrl.min(axis=0), self.ctrl.max(axis=0)])

    def reversed(self) -> 'Bezier':
        """Return the same curve run the other way."""
        return Bezier(self.ctrl[::-1].copy())

    def point(self, t) -> np.ndarray:
        """Return the points at parameters ``t`` (shape (k, 2)), by de Casteljau."""
        t = np.atleast_1d(np.asarray(t, dtype=float))[:, None, None]
        pts = np.broadcast_to(self.ctrl, (t.shape[0],) + self.ctrl.shape)
        while pts.shape[1] > 1:
            pts = (1.0 - t) * pts[:, :-1] + t * pts[:, 1:]
        return pts[:, 0]

    def derivative(self, t) -> np.ndarray:
        """Return the derivatives at parameters ``t`` (shape (k, 2))."""
        hodograph = Bezier(self.degree * np.diff(self.ctrl, axis=0))
        if hodograph.ctrl.shape[0] == 1:
            return np.broadcast_to(hodograph.ctrl[0], (np.size(t), 2)).copy()
        return hodograph.point(t)

    def split(self) -> Tuple['Bezier', 'Bezier']:
        """Return the two halves (de Casteljau at 1/2)."""
        left, right = [self.ctrl[0]], [self.ctrl[-1]]
        pts = self.ctrl
        while pts.shape[0] > 1:
            pts = 0.5 * (pts[:-1] + pts[1:])
            left.append(pts[0])
            right.append(pts[-1])
        return Bezier(np.array(left)), Bezier(np.array(right[::-1]))

    def _flat_enough(self, tolerance: float) -> bool:
        """Return whether every control point lies within ``tolerance`` of the chord."""
        a, b = self.ctrl[0], self.ctrl[-1]
        chord = b - a
        length2 = float(chord @ chord)
        inner = self.ctrl[1:-1]
        if length2 == 0.0:
            dist = np.linalg.norm(inner - a, axis=1)
        else:
            s = np.clip((inner - a) @ chord / length2, 0.0, 1.0)
            dist = np.linalg.norm(inner - (a + s[:, None] * chord), axis=1)
        return bool(np.all(dist <= tolerance))

    def flatten(self, tolerance: float) -> np.ndarray:
        """
        Return a polyline within ``tolerance`` of the curve: its vertices without the last.

        The curve is halved until every control point of each part lies within the
        tolerance of that part's chord; the curve lies in the convex hull of its
        control points, so it then lies within the tolerance of the chord too.
        """
        if self.degree == 1:
            return self.ctrl[:1].copy()
        out = []
        stack = [self]
        while stack:
            piece = stack.pop()
            if piece._flat_enough(tolerance):
                out.append(piece.ctrl[0])
                if len(out) > MAX_PIECE_VERTICES:
                    raise FlatteningError(f'needs more than {MAX_PIECE_VERTICES} '
                                          'vertices at this tolerance')
                continue
            left, right = piece.split()
            stack.extend([right, left])
        return np.array(out)

    def green(self) -> np.ndarray:
        """Return the five integrals of :func:`green_integrals` over the curve (exact)."""
        nodes, weights = _gauss(GAUSS_POINTS)
        return green_integrals(self.point(nodes), self.derivative(nodes), weights)

    def transformed(self, matrix: np.ndarray, offset: np.ndarray) -> 'Bezier':
        """Return the curve under ``x -> matrix @ x + offset``."""
        return Bezier(self.ctrl @ matrix.T + offset)


def line(a, b) -> Bezier:
    """Return the segment from ``a`` to ``b``."""
    return Bezier(np.array([a, b], dtype=float))


def bulge_arc(a, b, bulge: float):
    """
    Return the piece of a polyline segment from ``a`` to ``b`` with a DXF bulge.

    The bulge is the tangent of a quarter of the included angle (positive:
    counter-clockwise); 0 is a straight segment.
    """
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    if bulge == 0.0:
        return line(a, b)
    sweep = 4.0 * math.atan(bulge)
    chord = b - a
    half = 0.5 * float(np.linalg.norm(chord))
    radius = half / abs(math.sin(0.5 * sweep))
    # The centre lies on the chord's bisector, to the left of a->b for a
    # counter-clockwise arc of less than a half turn.
    normal = np.array([-chord[1], chord[0]]) / (2.0 * half)
    offset = radius * math.cos(0.5 * sweep)
    centre = 0.5 * (a + b) + math.copysign(1.0, sweep) * offset * normal
    theta0 = math.atan2(a[1] - centre[1], a[0] - centre[0])
    return Arc(centre, np.array([radius, 0.0]), np.array([0.0, radius]), theta0, sweep)
