"""
Part pose: ``geometry_msgs/Pose`` (or ``PoseStamped``) <-> the library's ``(x, y, theta)``.

The part moves in the fixture's x-y plane, so a pose message must describe a
rotation about the fixture z axis only.  The quaternion is normalised when its
squared norm is within :data:`QUATERNION_TOLERANCE` of 1 (tf2's
``QUATERNION_NORMALIZATION_TOLERANCE``, so a hand-typed 4-digit quaternion
passes) and rejected beyond that.  A
roll or pitch larger than :data:`PLANAR_TOLERANCE` is rejected as well.  The
position's z component is checked for finiteness and otherwise ignored (the
height of the part frame above the fixture plane does not enter the plan).
"""

import math
from typing import Tuple

from geometry_msgs.msg import Pose
from seating_planner.errors import InvalidInputError

#: Largest accepted deviation of the quaternion's squared norm from 1 (normalised within);
#: tf2's ``QUATERNION_NORMALIZATION_TOLERANCE`` (tf2/utils, tf2_geometry_msgs).
QUATERNION_TOLERANCE = 1e-2

#: Largest accepted tilt of the part's z axis from the fixture's z axis [rad].
PLANAR_TOLERANCE = 1e-3


def quaternion_norm_ok(squared_norm: float) -> bool:
    """
    Return whether a quaternion of this squared norm is accepted (and normalised).

    The one statement of the rule: ``|x^2 + y^2 + z^2 + w^2 - 1| <= QUATERNION_TOLERANCE``,
    as tf2 checks before it normalises.
    """
    return abs(squared_norm - 1.0) <= QUATERNION_TOLERANCE


def pose_from_msg(msg, field: str = 'part_pose') -> Tuple[float, float, float]:
    """
    Return the planar pose ``(x, y, theta)`` of a ``Pose`` or ``PoseStamped`` message.

    Parameters
    ----------
    msg : geometry_msgs.msg.Pose or geometry_msgs.msg.PoseStamped
        The part frame in the fixture frame [m, unit quaternion].
    field : str
        Name of the message field, used in error messages.

    Returns
    -------
    tuple of float
        ``(x [m], y [m], theta [rad])``, theta in ``[-pi, pi]``.

    Raises
    ------
    InvalidInputError
        A non-finite value, a quaternion whose squared norm is not within
        :data:`QUATERNION_TOLERANCE` of 1 (:func:`quaternion_norm_ok`), or a
        rotation that is not about z (tilt above :data:`PLANAR_TOLERANCE`);
        ``field`` names the part at fault (``part_pose.position`` or ``part_pose.orientation``).

    """
    pose = msg.pose if hasattr(msg, 'header') else msg
    p, q = pose.position, pose.orientation
    x, y, z = p.x, p.y, p.z
    if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(z)):
        raise InvalidInputError(f'must be finite, got ({x}, {y}, {z})', field=f'{field}.position')
    qx, qy, qz, qw = q.x, q.y, q.z, q.w
    if not (math.isfinite(qx) and math.isfinite(qy) and math.isfinite(qz)
            and math.isfinite(qw)):
        raise InvalidInputError(
            f'must be finite, got ({qx}, {qy}, {qz}, {qw})', field=f'{field}.orientation')
    squared = qx * qx + qy * qy + qz * qz + qw * qw
    if not quaternion_norm_ok(squared):
        raise InvalidInputError(
            f'must be a unit quaternion (squared norm within {QUATERNION_TOLERANCE:g} of 1), '
            f'got length {math.sqrt(squared):.9g}', field=f'{field}.orientation')
    norm = math.sqrt(squared)
    qx, qy, qz, qw = qx / norm, qy / norm, qz / norm, qw / norm
    tilt = 2.0 * math.asin(min(1.0, math.hypot(qx, qy)))
    if tilt > PLANAR_TOLERANCE:
        raise InvalidInputError(
            f'must be a rotation about the fixture z axis only (planar part), got a roll/pitch '
            f'tilt of {tilt:.6g} rad (tolerance {PLANAR_TOLERANCE:g})',
            field=f'{field}.orientation')
    theta = math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
    return (float(x), float(y), theta)


def pose_to_msg(pose, msg=None) -> Pose:
    """
    Return a ``geometry_msgs/Pose`` for the planar pose ``(x, y, theta)``.

    Parameters
    ----------
    pose : sequence of float
        ``(x [m], y [m], theta [rad])``.
    msg : geometry_msgs.msg.Pose, optional
        Filled in place when given.

    Returns
    -------
    geometry_msgs.msg.Pose
        z = 0, the quaternion ``(0, 0, sin(theta / 2), cos(theta / 2))``.

    """
    x, y, theta = (float(v) for v in pose)
    msg = Pose() if msg is None else msg
    msg.position.x, msg.position.y, msg.position.z = x, y, 0.0
    msg.orientation.x = 0.0
    msg.orientation.y = 0.0
    msg.orientation.z = math.sin(0.5 * theta)
    msg.orientation.w = math.cos(0.5 * theta)
    return msg
