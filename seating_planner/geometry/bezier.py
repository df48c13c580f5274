"""
Bezier curves, batched: evaluation, hodographs, splitting, roots on [0, 1], arc length.

The boundary segments of :mod:`seating_planner.geometry.boundary` are Bezier curves of
degree 1 or 3; :func:`bezier_arc_lengths` is the library's one arc-length quadrature.
"""

import functools
import math
from typing import Optional, Tuple

import numpy as np
import numpy.typing as npt


#: Relative tolerance (times the geometric scale) of coincidence and on-boundary tests.
RELATIVE_TOLERANCE = 1e-12

#: Gauss-Legendre order of :func:`gauss_arc_lengths` unless the caller picks another.
GAUSS_ORDER = 16


@functools.lru_cache(maxsize=None)
def _bernstein_exponents(degree: int) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return ``j = 0..degree``, the binomials ``C(degree, j)`` and ``degree - j`` (read-only)."""
    j = np.arange(degree + 1)
    comb = np.array([math.comb(degree, int(i)) for i in j], dtype=float)
    rest = degree - j
    for arr in (j, comb, rest):
        arr.setflags(write=False)
    return j, comb, rest


def _bernstein(degree: int, t: np.ndarray) -> np.ndarray:
    r"""
    Return the Bernstein basis of ``degree`` at ``t``: shape ``t.shape + (degree + 1,)``.

    .. math:: b_j(t) = \binom{d}{j} t^j (1 - t)^{d - j}
    """
    j, comb, rest = _bernstein_exponents(degree)
    t = np.asarray(t, dtype=float)[..., None]
    return comb * t ** j * (1.0 - t) ** rest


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
    degree = ctrl.shape[-2] - 1
    if degree <= 1:
        # The same values in closed form: x**0 == 1 and x**1 == x exactly, so the basis is
        # (1) for degree 0 and (1 - t, t) for degree 1 (hodographs and points of polygons);
        # the sum starts from +0.0 as numpy.sum's does (a -0.0 total is +0.0).
        t = np.asarray(t, dtype=float)[..., None]
        if degree == 0:
            return np.zeros(t.shape) + ctrl[..., 0, :]
        return (0.0 + (1.0 - t) * ctrl[..., 0, :]) + t * ctrl[..., 1, :]
    basis = _bernstein(degree, t)
    return np.add.reduce(basis[..., None] * ctrl, axis=-2)     # as numpy.sum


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


# Polynomial roots (batched, degree <= 3)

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


@functools.lru_cache(maxsize=None)
def _gauss_rule(order: int, panels: int) -> Tuple[np.ndarray, np.ndarray]:
    """Return nodes in [0, 1] and weights summing to 1 of composite Gauss-Legendre (read-only)."""
    nodes, weights = np.polynomial.legendre.leggauss(order)
    edges = np.linspace(0.0, 1.0, panels + 1)
    u = ((edges[:-1, None] + edges[1:, None]) / 2
         + (edges[1:, None] - edges[:-1, None]) / 2 * nodes).ravel()
    w = np.tile(weights, panels) / (2 * panels)
    u.setflags(write=False)
    w.setflags(write=False)
    return u, w


@functools.lru_cache(maxsize=None)
def _hodograph_basis(degree: int, order: int) -> np.ndarray:
    """Return the Bernstein basis of ``degree`` at the nodes of the one-panel rule (read-only)."""
    basis = _bernstein(degree, _gauss_rule(order, 1)[0])
    basis.setflags(write=False)
    return basis


def gauss_arc_lengths(hodo: np.ndarray, tau0: Optional[np.ndarray] = None,
                      tau1: Optional[np.ndarray] = None, *, order: int = GAUSS_ORDER,
                      panels: int = 1) -> np.ndarray:
    r"""
    Return arc lengths by composite Gauss-Legendre quadrature: the library's one rule.

    .. math:: L_k = \int_{\tau_{0,k}}^{\tau_{1,k}} |h_k(\tau)|\, d\tau
              \approx (\tau_1 - \tau_0) \sum_j w_j\, |h_k(\tau_0 + (\tau_1 - \tau_0) u_j)|

    Parameters
    ----------
    hodo : numpy.ndarray
        ``(k, d, 2)`` hodograph control vectors (:func:`bezier_derivative_ctrl`).
    tau0, tau1 : numpy.ndarray, optional
        ``(k,)`` parameter intervals; both omitted: the whole curve, ``[0, 1]``, evaluated
        with a cached basis (the fast path for many short pieces).
    order : int
        Gauss-Legendre points per panel (exact for polynomial speeds of degree
        ``2 order - 1``, so for straight segments).
    panels : int
        Equal panels of the interval.

    Returns
    -------
    numpy.ndarray
        ``(k,)`` lengths; negative where ``tau1 < tau0``.

    """
    u, w = _gauss_rule(order, panels)
    if tau0 is None and tau1 is None and panels == 1:
        speed = np.linalg.norm(_hodograph_basis(hodo.shape[1] - 1, order) @ hodo, axis=-1)
        return speed @ w
    tau0 = np.zeros(len(hodo)) if tau0 is None else tau0
    tau1 = np.ones(len(hodo)) if tau1 is None else tau1
    tt = tau0[:, None] + (tau1 - tau0)[:, None] * u[None, :]
    speed = np.linalg.norm(bezier_eval(hodo[:, None], tt), axis=-1)
    return (tau1 - tau0) * (speed @ w)


def bezier_arc_lengths(bez: np.ndarray, tau0: np.ndarray, tau1: np.ndarray) -> np.ndarray:
    """
    Return arc lengths of Bezier curves ``bez (m, d+1, 2)`` between ``tau0`` and ``tau1`` ``(m,)``.

    :func:`gauss_arc_lengths` with 16 points a panel, doubling the panels until two
    successive estimates agree to 1e-13 relative; negative where ``tau1 < tau0``.
    """
    hodo = bezier_derivative_ctrl(bez)
    previous = None
    for level in range(13):
        length = gauss_arc_lengths(hodo, tau0, tau1, panels=2 ** level)
        if previous is not None and np.all(
                np.abs(length - previous) <= 1e-13 * np.maximum(np.abs(length), 1e-300)):
            return length
        previous = length
    return length
