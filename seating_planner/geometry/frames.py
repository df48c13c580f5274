"""
Planar frames: the cross product, poses and the maps between part and fixture frames.

A pose ``(x, y, theta)`` maps the part frame (origin at the centre of mass) into the
fixture frame: ``p_fixture = R(theta) p_part + (x, y)``. SI units.
"""

import math
from typing import Tuple

import numpy as np
import numpy.typing as npt

from seating_planner.errors import InvalidInputError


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
    if not np.isfinite(pose).all():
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
