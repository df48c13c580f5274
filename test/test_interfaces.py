"""The generated seating_planner_interfaces types: fields, constants, serialisation."""

import array
import math
from pathlib import Path
import sys

from geometry_msgs.msg import Point
from geometry_msgs.msg import Pose
from geometry_msgs.msg import Vector3
import installed
import numpy as np
import pytest
from rclpy.serialization import deserialize_message
from rclpy.serialization import serialize_message
from seating_planner_interfaces.action import PlanVerifiedPushes
from seating_planner_interfaces.msg import Fixel
from seating_planner_interfaces.msg import FixelArray
from seating_planner_interfaces.msg import ImpulseSet
from seating_planner_interfaces.msg import PushPoint
from seating_planner_interfaces.msg import SeatingPlan
from seating_planner_interfaces.srv import PlanSeating

pytestmark = pytest.mark.ros  # needs rclpy and the interfaces (conftest.py)

STATUS = {
    'STATUS_OK': 0,
    'STATUS_NO_INPUT': 1,
    'STATUS_INVALID_INPUT': 2,
    'STATUS_DEGENERATE_FIXTURE': 3,
    'STATUS_NO_PUSH_REGION': 4,
    'STATUS_STALE_INPUT': 5,
    'STATUS_NO_ROBUST_PUSH': 6,
    'STATUS_INTERNAL_ERROR': 255,
}
REGION = {'REGION_OUT': 0, 'REGION_IN': 1, 'REGION_PARTIAL': 2}

RESULT_FIELDS = {
    'status': 'uint8',
    'message': 'string',
    'time_budget_reached': 'boolean',
    'verified': 'boolean',
    'seating_set': 'seating_planner_interfaces/ImpulseSet',
    'stable_seating_set': 'seating_planner_interfaces/ImpulseSet',
    'min_effort_impulse': 'double[3]',
    'push_points': 'sequence<seating_planner_interfaces/PushPoint>',
    'region_segment': 'sequence<uint32>',
    'region_tau0': 'sequence<double>',
    'region_tau1': 'sequence<double>',
    'region_status': 'sequence<uint8>',
    'planning_time': 'double',
}


@pytest.mark.parametrize('cls, fields', [
    (Fixel, {'position': 'geometry_msgs/Point', 'normal': 'geometry_msgs/Vector3',
             'friction': 'double'}),
    (FixelArray, {'header': 'std_msgs/Header',
                  'fixels': 'sequence<seating_planner_interfaces/Fixel>'}),
    (ImpulseSet, {'a': 'sequence<double>', 'b': 'sequence<double>', 'apex': 'double[3]',
                  'generators': 'sequence<double>', 'vertices': 'sequence<double>',
                  'empty': 'boolean'}),
    (PushPoint, {'position': 'geometry_msgs/Point', 'direction': 'geometry_msgs/Vector3',
                 'segment': 'uint32', 'tau': 'double', 'min_impulse': 'double',
                 'max_impulse': 'double', 'angular_margin': 'double',
                 'magnitude_tolerance': 'double', 'position_tolerance': 'double',
                 'score': 'double', 'impulse': 'double[3]', 'certainty': 'string',
                 'certain_min_impulse': 'double', 'certain_max_impulse': 'double',
                 'execution': 'string', 'force': 'geometry_msgs/Vector3', 'hold_time': 'double',
                 'success_rate': 'double', 'success_lower': 'double', 'rollouts': 'uint32',
                 'outcome': 'string', 'source': 'string'}),
    (SeatingPlan, {'header': 'std_msgs/Header', **RESULT_FIELDS}),
    (PlanSeating.Request, {'use_request_inputs': 'boolean', 'part_pose': 'geometry_msgs/Pose',
                           'fixels': 'sequence<seating_planner_interfaces/Fixel>',
                           'max_push_points': 'uint32'}),
    (PlanSeating.Response, RESULT_FIELDS),
    (PlanVerifiedPushes.Goal, {
        'use_request_inputs': 'boolean', 'part_pose': 'geometry_msgs/Pose',
        'fixels': 'sequence<seating_planner_interfaces/Fixel>', 'max_push_points': 'uint32',
        'time_budget': 'double', 'execution_mode': 'string', 'seat_tolerance': 'double',
        'rollouts': 'uint32', 'pose_uncertainty': 'sequence<double>',
        'friction_uncertainty': 'sequence<double>', 'candidates': 'uint32', 'seed': 'uint32',
        'tip_shape': 'string', 'tip_radius': 'double', 'tip_width': 'double',
        'pusher_friction_uncertainty': 'sequence<double>'}),
    (PlanVerifiedPushes.Result, {'plan': 'seating_planner_interfaces/SeatingPlan',
                                 'partial': 'boolean', 'cancelled': 'boolean'}),
    (PlanVerifiedPushes.Feedback, {
        'candidates_checked': 'uint32', 'candidates_total': 'uint32',
        'rollouts_done': 'uint32', 'rollouts_total': 'uint32', 'elapsed': 'double',
        'has_best': 'boolean', 'best': 'seating_planner_interfaces/PushPoint'}),
])
def test_fields(cls, fields):
    assert cls.get_fields_and_field_types() == fields


def test_constants():
    for name, value in STATUS.items():
        assert getattr(PlanSeating.Response, name) == value
        assert getattr(SeatingPlan, name) == value
    for name, value in REGION.items():
        assert getattr(SeatingPlan, name) == value
        assert getattr(PlanSeating.Response, name) == value


def test_float64_sequences_take_array_and_round_trip_through_numpy():
    a = np.arange(12.0).reshape(4, 3) - 5.5
    s = ImpulseSet()
    s.a = array.array('d', a.ravel())
    s.b = array.array('d', [1.0, -2.0, 0.5, 1e-300])
    s.generators = array.array('d', a[:2].ravel())
    s.vertices = array.array('d', [0.1, 0.2, 0.3])
    assert isinstance(s.a, array.array)
    back = np.frombuffer(s.a, dtype=np.float64).reshape(-1, 3)
    np.testing.assert_array_equal(back, a)
    np.testing.assert_array_equal(np.frombuffer(s.b, dtype=np.float64),
                                  [1.0, -2.0, 0.5, 1e-300])
    # a numpy array converted by the caller also works, and lists are accepted
    s.vertices = array.array('d', np.array([1.0, 2.0, 3.0]).tobytes())
    assert list(s.vertices) == [1.0, 2.0, 3.0]
    s.b = [0.0, 1.0]
    assert isinstance(s.b, array.array) and s.b.typecode == 'd'


def test_fixed_size_arrays_are_numpy():
    s = ImpulseSet()
    assert isinstance(s.apex, np.ndarray)
    assert s.apex.dtype == np.float64 and s.apex.shape == (3,)
    s.apex = np.array([1.0, -2.0, 3.5])
    np.testing.assert_array_equal(s.apex, [1.0, -2.0, 3.5])
    plan = SeatingPlan()
    plan.min_effort_impulse = [0.5, 0.25, -0.125]
    np.testing.assert_array_equal(plan.min_effort_impulse, [0.5, 0.25, -0.125])
    # Note: Jazzy checks sizes and types on assignment only with ROS_PYTHON_CHECK_FIELDS=1.


def _impulse_set(offset):
    s = ImpulseSet()
    s.a = array.array('d', [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0 + offset])
    s.b = array.array('d', [offset, 0.0, -1.0])
    s.apex = np.array([offset, 0.0, -1.0 / (1.0 + offset)])
    s.generators = array.array('d', [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0])
    s.vertices = array.array('d', s.apex)
    s.empty = False
    return s


def _push_point(i):
    return PushPoint(
        position=Point(x=0.01 * i, y=-0.02, z=0.0),
        direction=Vector3(x=0.6, y=0.8, z=0.0),
        segment=i, tau=0.25 * i, min_impulse=0.1, max_impulse=math.inf,
        angular_margin=0.3, magnitude_tolerance=math.inf, position_tolerance=0.004,
        score=1.0 / (1 + i), execution='hold', force=Vector3(x=0.3 * i, y=0.4),
        hold_time=0.5, success_rate=0.75, success_lower=0.6, rollouts=32, outcome='seated',
        source='vertex')


def _fill_result(msg):
    msg.status = PlanSeating.Response.STATUS_NO_PUSH_REGION
    msg.message = 'no push region: ünïcode ok'
    msg.seating_set = _impulse_set(0.5)
    msg.stable_seating_set = _impulse_set(1.5)
    msg.min_effort_impulse = np.array([0.1, -0.2, 0.003])
    msg.push_points = [_push_point(i) for i in range(3)]
    msg.region_segment = array.array('I', [0, 0, 2])
    msg.region_tau0 = array.array('d', [0.0, 0.4, 0.0])
    msg.region_tau1 = array.array('d', [0.4, 1.0, 1.0])
    msg.region_status = [SeatingPlan.REGION_OUT, SeatingPlan.REGION_IN,
                         SeatingPlan.REGION_PARTIAL]
    msg.planning_time = 0.0125
    msg.verified = True
    return msg


def _assert_result_equal(got, want):
    assert got == want
    assert got.status == want.status and got.message == want.message
    for name in ('seating_set', 'stable_seating_set'):
        g, w = getattr(got, name), getattr(want, name)
        for field in ('a', 'b', 'generators', 'vertices'):
            np.testing.assert_array_equal(np.frombuffer(getattr(g, field), dtype=np.float64),
                                          np.frombuffer(getattr(w, field), dtype=np.float64))
        np.testing.assert_array_equal(g.apex, w.apex)
        assert g.empty == w.empty
    np.testing.assert_array_equal(got.min_effort_impulse, want.min_effort_impulse)
    assert got.push_points == want.push_points
    assert math.isinf(got.push_points[0].max_impulse)
    assert list(got.region_segment) == list(want.region_segment)
    assert list(got.region_status) == [0, 1, 2]
    assert list(got.region_tau0) == list(want.region_tau0)
    assert list(got.region_tau1) == list(want.region_tau1)
    assert got.planning_time == want.planning_time


def test_seating_plan_serialisation_round_trip():
    plan = _fill_result(SeatingPlan())
    plan.header.frame_id = 'fixture'
    plan.header.stamp.sec = 12
    plan.header.stamp.nanosec = 345
    data = serialize_message(plan)
    assert isinstance(data, bytes) and len(data) > 0
    back = deserialize_message(data, SeatingPlan)
    _assert_result_equal(back, plan)
    assert back.header == plan.header


def test_plan_seating_request_and_response_round_trip():
    req = PlanSeating.Request()
    req.use_request_inputs = True
    req.part_pose = Pose()
    req.part_pose.position.x = 0.05
    req.part_pose.orientation.z = math.sin(0.1)
    req.part_pose.orientation.w = math.cos(0.1)
    req.fixels = [Fixel(position=Point(x=float(i)), normal=Vector3(y=1.0), friction=0.3)
                  for i in range(3)]
    req.max_push_points = 7
    back = deserialize_message(serialize_message(req), PlanSeating.Request)
    assert back == req
    assert back.fixels[2].position.x == 2.0 and back.fixels[0].friction == 0.3

    resp = _fill_result(PlanSeating.Response())
    _assert_result_equal(deserialize_message(serialize_message(resp), PlanSeating.Response),
                         resp)


def test_fixel_array_round_trip():
    fixels = FixelArray()
    fixels.header.frame_id = 'fixture'
    fixels.fixels = [Fixel(position=Point(x=0.1, y=0.2), normal=Vector3(x=0.0, y=1.0),
                           friction=0.0)]
    assert deserialize_message(serialize_message(fixels), FixelArray) == fixels


def test_installed_in_the_ament_index():
    """The interfaces are in the ament index: the colcon install, else the venv prefix."""
    prefix = installed.package_prefix('seating_planner_interfaces') or Path(sys.prefix)
    index = prefix / 'share' / 'ament_index' / 'resource_index'
    assert (index / 'packages' / 'seating_planner_interfaces').exists()
    assert (index / 'rosidl_interfaces' / 'seating_planner_interfaces').exists()


def test_action_goal_and_result_round_trip():
    goal = PlanVerifiedPushes.Goal(use_request_inputs=True, max_push_points=3, time_budget=5.0,
                                   execution_mode='strike', seat_tolerance=2e-3, rollouts=16,
                                   pose_uncertainty=[0.001, 0.002, 0.01],
                                   friction_uncertainty=[0.2], candidates=4, seed=7)
    goal.fixels = [Fixel(position=Point(x=1.0), normal=Vector3(y=1.0), friction=0.1)]
    back = deserialize_message(serialize_message(goal), PlanVerifiedPushes.Goal)
    assert back == goal and list(back.pose_uncertainty) == [0.001, 0.002, 0.01]
    result = PlanVerifiedPushes.Result(partial=True, cancelled=True)
    _fill_result(result.plan)
    back = deserialize_message(serialize_message(result), PlanVerifiedPushes.Result)
    _assert_result_equal(back.plan, result.plan)
    assert back.partial and back.cancelled and back.plan.verified
    feedback = PlanVerifiedPushes.Feedback(candidates_checked=2, candidates_total=10,
                                           rollouts_done=40, rollouts_total=320,
                                           has_best=True, best=_push_point(1))
    assert deserialize_message(serialize_message(feedback),
                               PlanVerifiedPushes.Feedback) == feedback
