"""
Planar geometry of parts: frames, Bezier segments, boundaries, ray casting, fixel contacts.

One module per topic: :mod:`.frames` (poses), :mod:`.bezier` (curves, roots, the arc-length
quadrature), :mod:`.boundary` (:class:`Boundary` and its checks), :mod:`.raycast` (rays and
fixel gaps). Import from here; the names below are the package's interface.
"""

from seating_planner.geometry.bezier import (
    _roots_unit_interval, bezier_arc_lengths, bezier_derivative_ctrl, bezier_eval, bezier_restrict,
    bezier_split, gauss_arc_lengths, GAUSS_ORDER, RELATIVE_TOLERANCE)
from seating_planner.geometry.boundary import (
    Boundary, BSPLINE_CHECK_SAMPLES, KIND_DEGREES, MAX_COORDINATE)
from seating_planner.geometry.frames import cross2, pose_matrix, rotate, to_fixture, to_part
from seating_planner.geometry.raycast import fixel_contacts, FixelGeometry, ray_hit, RayHit

__all__ = [
    'bezier_arc_lengths', 'bezier_derivative_ctrl', 'bezier_eval', 'bezier_restrict',
    'bezier_split', 'Boundary', 'BSPLINE_CHECK_SAMPLES', 'cross2', 'fixel_contacts',
    'FixelGeometry', 'gauss_arc_lengths', 'GAUSS_ORDER', 'KIND_DEGREES', 'MAX_COORDINATE',
    'pose_matrix', 'ray_hit', 'RayHit', 'RELATIVE_TOLERANCE', 'rotate', 'to_fixture', 'to_part',
    '_roots_unit_interval',
]
