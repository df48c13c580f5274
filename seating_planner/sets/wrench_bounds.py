r"""
Conservative contact-wrench cones of boundary pieces (paper §4, eqs (29)-(30)).

:func:`piece_wrench_cones` gives four rays that contain every push wrench of every point of a
Bezier piece, for every direction in the pusher's friction cone. Construction and proof
(why the paper's extra angles are not needed): doc/theory.md (wrench_bounds).
"""

from dataclasses import dataclass
import math

import numpy as np
import numpy.typing as npt

from seating_planner.checks import as_friction
from seating_planner.errors import InvalidInputError
from seating_planner.geometry import cross2

__all__ = ['PieceCones', 'piece_wrench_cones', 'point_wrenches', 'cross2', 'WIDTH_MARGIN']

#: A direction range (widened by friction) must be narrower than pi minus this.
WIDTH_MARGIN = 1e-9


@dataclass(frozen=True)
class PieceCones:
    r"""
    Conservative wrench cones of ``k`` boundary pieces.

    Attributes
    ----------
    rays : numpy.ndarray, shape (k, 4, 3)
        Generating rays ``(fx, fy, moment)`` with unit force part, in the order
        :math:`(\hat{d}_s, X_{min})`, :math:`(\hat{d}_s, X_{max})`,
        :math:`(\hat{d}_e, X_{min})`, :math:`(\hat{d}_e, X_{max})`.  NaN for invalid
        pieces.
    valid : numpy.ndarray, shape (k,), bool
        False when the force-direction range (widened by friction) spans at
        least :math:`\pi - 10^{-9}`, or the piece has no nonzero hodograph vector;
        such a piece cannot be bounded by a four-ray cone and must be split.
    theta_start : numpy.ndarray, shape (k,)
        :math:`\theta_{start}` of eq. (29), radians (NaN for a degenerate piece).
    theta_width : numpy.ndarray, shape (k,)
        :math:`\theta_{end} - \theta_{start}` (friction included); at least
        :math:`\pi` is reported as is for invalid pieces.
    edge_rays : numpy.ndarray, shape (k, 4, 3)
        The rays :math:`(\hat{d}_s', X_{min})`, :math:`(\hat{d}_s', X_{max})`,
        :math:`(\hat{d}_e', X_{min})`, :math:`(\hat{d}_e', X_{max})` at the inner
        directions :math:`\theta_{start} + w_0` and :math:`\theta_{end} - w_0`
        (:math:`w_0` the width without friction).  With ``rays`` they give the
        cones of the two friction-edge families: ``rays[:, :2]`` with
        ``edge_rays[:, :2]`` contains the clockwise edge wrench of every point
        of the piece, ``edge_rays[:, 2:]`` with ``rays[:, 2:]`` the
        counter-clockwise one.  NaN for invalid pieces.

    """

    rays: np.ndarray
    valid: np.ndarray
    theta_start: np.ndarray
    theta_width: np.ndarray
    edge_rays: np.ndarray


def _unit(theta: np.ndarray) -> np.ndarray:
    return np.stack([np.cos(theta), np.sin(theta)], axis=-1)


def piece_wrench_cones(ctrl: npt.ArrayLike, pusher_friction: float) -> PieceCones:
    r"""
    Return conservative four-ray wrench cones of Bezier boundary pieces.

    Parameters
    ----------
    ctrl : array_like, shape (k, d + 1, 2)
        Bezier control points of each piece in the fixture frame, *relative to
        the centre of mass* (i.e. ``r`` vectors), ``d`` = 1 or 3 (any ``d >= 1``
        works).  Pieces run counter-clockwise around the part.
    pusher_friction : float
        Coefficient of friction :math:`\mu \ge 0` between pusher and part.

    Returns
    -------
    PieceCones
        See the module docstring for the construction (eqs (29)-(30)):
        :math:`\theta_{start} = \alpha_{lo} + \pi/2 - \arctan\mu`, width
        :math:`\alpha_{hi} - \alpha_{lo} + 2 \arctan\mu`, and the moments
        :math:`X_{min/max}(\hat{d}) = \min/\max_j B_j \times \hat{d}` at both ends.

    """
    mu = as_friction(pusher_friction, 'pusher.friction')
    try:
        ctrl = np.asarray(ctrl, dtype=float)
    except (TypeError, ValueError):
        raise InvalidInputError('ctrl must be an array of numbers', field='ctrl') from None
    if ctrl.ndim != 3 or ctrl.shape[1] < 2 or ctrl.shape[2] != 2:
        raise InvalidInputError(f'ctrl must have shape (k, d + 1, 2), got {ctrl.shape}',
                                field='ctrl')
    if not np.all(np.isfinite(ctrl)):
        raise InvalidInputError('ctrl must be finite', field='ctrl')
    k = ctrl.shape[0]
    hodo = np.diff(ctrl, axis=1)                                        # (k, d, 2)
    size = np.max(np.abs(ctrl), axis=(1, 2)) if k else np.zeros(0)
    usable = np.linalg.norm(hodo, axis=2) > 1e-12 * size[:, None]       # (k, d)
    angle = np.arctan2(hodo[..., 1], hodo[..., 0])
    any_usable = np.any(usable, axis=1)
    ref = angle[np.arange(k), np.argmax(usable, axis=1)]                # a usable vector
    rel = np.mod(angle - ref[:, None] + np.pi, 2.0 * np.pi) - np.pi     # [-pi, pi)
    lo = np.min(np.where(usable, rel, np.inf), axis=1)
    hi = np.max(np.where(usable, rel, -np.inf), axis=1)
    phi = math.atan(mu)
    with np.errstate(invalid='ignore'):
        theta_start = np.where(any_usable, ref + lo + 0.5 * np.pi - phi, np.nan)
        theta_width = np.where(any_usable, hi - lo + 2.0 * phi, np.nan)
    valid = any_usable & (np.nan_to_num(theta_width, nan=np.inf) < np.pi - WIDTH_MARGIN)
    d_s = _unit(theta_start)                                            # (k, 2)
    d_e = _unit(theta_start + theta_width)
    x_s = cross2(ctrl, d_s[:, None, :])                                 # (k, d+1)
    x_e = cross2(ctrl, d_e[:, None, :])
    rays = np.empty((k, 4, 3))
    rays[:, 0:2, 0:2] = d_s[:, None, :]
    rays[:, 2:4, 0:2] = d_e[:, None, :]
    if ctrl.shape[0]:
        rays[:, 0, 2] = np.min(x_s, axis=1)
        rays[:, 1, 2] = np.max(x_s, axis=1)
        rays[:, 2, 2] = np.min(x_e, axis=1)
        rays[:, 3, 2] = np.max(x_e, axis=1)
    rays[~valid] = np.nan
    # The edge families: the tangent range alone, turned by -phi and by +phi.
    edge_rays = np.empty((k, 4, 3))
    if k:
        with np.errstate(invalid='ignore'):
            d_in = np.stack([_unit(theta_start + theta_width - 2.0 * phi),
                             _unit(theta_start + 2.0 * phi)], axis=1)    # (k, 2, 2)
        x_in = cross2(ctrl[:, None, :, :], d_in[:, :, None, :])          # (k, 2, d+1)
        edge_rays[:, 0::2, 0:2] = d_in
        edge_rays[:, 1::2, 0:2] = d_in
        edge_rays[:, 0::2, 2] = np.min(x_in, axis=2)
        edge_rays[:, 1::2, 2] = np.max(x_in, axis=2)
    edge_rays[~valid] = np.nan
    return PieceCones(rays=rays, valid=valid, theta_start=theta_start,
                      theta_width=theta_width, edge_rays=edge_rays)


def point_wrenches(r: npt.ArrayLike, normal: npt.ArrayLike,
                   pusher_friction: float) -> np.ndarray:
    r"""
    Return the exact contact-wrench cone edges of single contact points.

    Parameters
    ----------
    r : array_like, shape (k, 2)
        Contact points relative to the centre of mass (fixture frame).
    normal : array_like, shape (k, 2)
        Inward normals (nonzero; normalised here).
    pusher_friction : float
        :math:`\mu \ge 0`.

    Returns
    -------
    numpy.ndarray, shape (k, 2, 3)
        For :math:`\hat{d}_{\mp} = R(\mp\arctan\mu)\, \hat{n}` (index 0: rotated
        clockwise, index 1: counter-clockwise) the wrenches
        :math:`(\hat{d}, r \times \hat{d})` of eq. (30); both are equal when
        :math:`\mu = 0`.  The point's wrench cone is generated by the two.

    """
    mu = as_friction(pusher_friction, 'pusher.friction')
    r = np.asarray(r, dtype=float)
    n = np.asarray(normal, dtype=float)
    if r.ndim != 2 or r.shape[1] != 2 or n.shape != r.shape:
        raise InvalidInputError(f'r and normal must both have shape (k, 2), got {r.shape} '
                                f'and {n.shape}', field='normal')
    length = np.linalg.norm(n, axis=1, keepdims=True)
    if np.any(length == 0) or not np.all(np.isfinite(length)) or not np.all(np.isfinite(r)):
        raise InvalidInputError('normals must be finite and nonzero, r finite', field='normal')
    n = n / length
    phi = math.atan(mu)
    c, s = math.cos(phi), math.sin(phi)
    d_minus = np.stack([c * n[:, 0] + s * n[:, 1], -s * n[:, 0] + c * n[:, 1]], axis=1)
    d_plus = np.stack([c * n[:, 0] - s * n[:, 1], s * n[:, 0] + c * n[:, 1]], axis=1)
    d = np.stack([d_minus, d_plus], axis=1)                             # (k, 2, 2)
    moment = cross2(r[:, None, :], d)
    return np.concatenate([d, moment[..., None]], axis=2)
