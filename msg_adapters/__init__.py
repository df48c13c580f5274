"""
Conversions between seating_planner types and seating_planner_interfaces messages.

Pure functions, no business logic: the ROS node converts its inputs with these,
calls the library once, and converts the answer back.  The library itself
never imports ROS; this package, ``seating_planner.ros.node`` and
``seating_planner.ros.params`` (the parameter messages) are the only places that do.
"""

from .fixels import fixel_array_to_msg, fixel_from_msg, fixel_to_msg, fixels_from_msgs
from .impulse_set import empty_impulse_set_msg, impulse_set_from_msg, impulse_set_to_msg
from .markers import plan_markers
from .plan import (
    error_message, error_to_msg, plan_from_msg, plan_to_msg, PlanFields, RESULT_STATUS,
    STATUS_DEGENERATE_FIXTURE, status_for_error, STATUS_INTERNAL_ERROR, STATUS_INVALID_INPUT,
    status_name, STATUS_NO_INPUT, STATUS_NO_PUSH_REGION, STATUS_NO_ROBUST_PUSH, STATUS_OK,
    STATUS_STALE_INPUT)
from .pose import (
    PLANAR_TOLERANCE, pose_from_msg, pose_to_msg, quaternion_norm_ok, QUATERNION_TOLERANCE)
from .progress import progress_to_feedback
from .push import (
    push_point_from_msg, push_point_to_msg, push_points_to_msgs, PushPointFields, REGION_CODES,
    region_from_msg, region_to_msg, RegionPiece)

__all__ = [
    'empty_impulse_set_msg', 'error_message', 'error_to_msg', 'fixel_array_to_msg',
    'fixel_from_msg', 'fixel_to_msg', 'fixels_from_msgs', 'impulse_set_from_msg',
    'impulse_set_to_msg', 'PLANAR_TOLERANCE', 'plan_from_msg', 'plan_markers', 'plan_to_msg',
    'PlanFields', 'pose_from_msg', 'pose_to_msg', 'progress_to_feedback',
    'push_point_from_msg', 'push_point_to_msg', 'push_points_to_msgs', 'PushPointFields',
    'QUATERNION_TOLERANCE', 'quaternion_norm_ok', 'REGION_CODES',
    'region_from_msg', 'region_to_msg', 'RegionPiece', 'RESULT_STATUS',
    'STATUS_DEGENERATE_FIXTURE', 'STATUS_INTERNAL_ERROR', 'STATUS_INVALID_INPUT',
    'STATUS_NO_INPUT', 'STATUS_NO_PUSH_REGION', 'STATUS_NO_ROBUST_PUSH', 'STATUS_OK',
    'STATUS_STALE_INPUT',
    'status_for_error', 'status_name',
]
