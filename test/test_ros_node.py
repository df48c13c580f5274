"""
The seating_planner node in-process: node and a test client on one executor, private context.

Every status code is produced by the input that should produce it; the answers
equal the library's for the same input; topics, parameters and bursts replan as
documented.  Nothing waits on time: every wait is a bounded ``spin_once`` loop
on a condition (the deadline only stops a hang), and poses carry stamps chosen
so that staleness never depends on how fast the test runs.
"""

from contextlib import ExitStack
import dataclasses
import math
import signal
import threading

from builtin_interfaces.msg import Time as TimeMsg
from geometry_msgs.msg import PoseStamped
import msg_adapters as ma
import numpy as np
import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile
from rclpy.signals import get_current_signal_handlers_options, SignalHandlerOptions
from rclpy.time import Duration
import ros_helpers as rh
from seating_planner.dynamics.model import Fixel, Part, problem_from_fixels
from seating_planner.errors import NoPushRegionError, SolverError
from seating_planner.geometry import Boundary
from seating_planner.planner import Planner
from seating_planner.ros import node as node_module
from seating_planner.ros.node import SeatingPlannerNode, spin
from seating_planner.ros.params import DEFAULTS, PARAMETER_NAMES, PARAMETERS
from seating_planner.ros.stop_signals import StopSignals
from seating_planner.scenario import load_scenario
from seating_planner_interfaces.msg import FixelArray, SeatingPlan
from seating_planner_interfaces.srv import PlanSeating
from visualization_msgs.msg import Marker, MarkerArray

pytestmark = pytest.mark.ros  # needs rclpy and the interfaces (conftest.py)

DOMAIN = rh.isolate_domain()
SERVICE = '/seating_planner/plan'


class Harness:
    """A node under test, a client node with publishers, service client and subscribers."""

    def __init__(self, executor, node, client):
        self.executor, self.node, self.client = executor, node, client
        self.plan_client = client.create_client(PlanSeating, SERVICE)
        self.pose_pub = client.create_publisher(PoseStamped, 'part_pose', QoSProfile(depth=10))
        self.fixels_pub = client.create_publisher(FixelArray, 'fixels', rh.LATCHED_QOS)
        self.results, self.markers = [], []
        self.result_sub = client.create_subscription(
            SeatingPlan, '/seating_planner/plan_result', self.results.append, QoSProfile(depth=10))
        self.marker_sub = client.create_subscription(
            MarkerArray, '/seating_planner/markers', self.markers.append, QoSProfile(depth=10))
        rh.wait_for_service(executor, self.plan_client)
        self.spin_until(lambda: (self.pose_pub.get_subscription_count() >= 1
                                 and self.fixels_pub.get_subscription_count() >= 1
                                 and self.result_sub.get_publisher_count() >= 1
                                 and self.marker_sub.get_publisher_count() >= 1),
                        'the test endpoints to match the node')

    def spin_until(self, condition, what='condition'):
        rh.spin_until(self.executor, condition, what=what)

    def now(self, offset: float = 0.0) -> TimeMsg:
        return (self.client.get_clock().now() + Duration(seconds=offset)).to_msg()

    def call(self, use_request_inputs=True, pose=None, fixels=None, max_push_points=0):
        request = PlanSeating.Request(use_request_inputs=use_request_inputs,
                                      max_push_points=max_push_points)
        request.fixels = rh.example2_fixels() if fixels is None else fixels
        ma.pose_to_msg(rh.example2_pose() if pose is None else pose, request.part_pose)
        return rh.call(self.executor, self.plan_client, request)

    def publish_fixels(self, msg=None):
        self.fixels_pub.publish(rh.fixel_array() if msg is None else msg)

    def publish_pose(self, pose=None, stamp=None, frame_id='fixture') -> PoseStamped:
        msg = rh.pose_stamped(rh.example2_pose() if pose is None else pose,
                              self.now() if stamp is None else stamp, frame_id)
        self.pose_pub.publish(msg)
        return msg

    def wait_plan_of(self, pose_msg: PoseStamped) -> SeatingPlan:
        """Spin until the node has published the plan of ``pose_msg``; return that plan."""
        self.spin_until(lambda: (self.node.last_plan is not None
                                 and self.node.last_plan.header.stamp == pose_msg.header.stamp),
                        'the plan of the published pose')
        return self.node.last_plan


@pytest.fixture
def make_harness():
    """Return a factory of harnesses (node parameter overrides as keywords, dots as ``__``)."""
    with ExitStack() as stack:
        def make(**parameters):
            ctx = stack.enter_context(rh.ros_context(DOMAIN))
            node = SeatingPlannerNode(context=ctx, start_parameter_services=False,
                                      parameter_overrides=rh.node_overrides(**parameters))
            client = rclpy.create_node('test_client', context=ctx,
                                       start_parameter_services=False)
            executor = stack.enter_context(rh.executor_with(ctx, node, client))
            return Harness(executor, node, client)
        yield make


@pytest.fixture
def harness(make_harness):
    """Return a harness with the default parameters (and a large max_input_age)."""
    return make_harness()


def assert_equals_library(msg, pose_msg, fixel_msgs, max_push_points=0, **parameters) -> None:
    """Assert a node answer (response or SeatingPlan) equals the library's for the same input."""
    assert_matches(msg, *rh.library_outcome(pose_msg, fixel_msgs, max_push_points,
                                            **parameters))


def assert_matches(msg, status, lib, message) -> None:
    """Assert a node answer equals a library outcome ``(status, PlanResult or None, message)``."""
    got = ma.plan_from_msg(msg)
    assert got.status == status, got.message
    if lib is None:
        assert message in got.message
        return
    assert got.message == message
    for mine, theirs in ((got.seating_set, lib.seating.seating_set),
                         (got.stable_seating_set, lib.seating.stable_seating_set)):
        assert mine.empty == theirs.empty
        for name in ('A', 'b', 'vertices', 'generators'):
            assert np.allclose(getattr(mine, name), getattr(theirs, name), rtol=0, atol=1e-12)
    # the node's planner is warm-started, the reference's is fresh (OSQP eps 1e-10)
    assert np.allclose(got.min_effort_impulse, lib.min_effort.impulse, rtol=0, atol=1e-7)
    assert len(got.push_points) == len(lib.push_points)
    for mine, theirs in zip(got.push_points, lib.push_points):
        assert np.allclose(mine.position, theirs.position, rtol=0, atol=1e-12)
        assert np.allclose(mine.direction, theirs.direction, rtol=0, atol=1e-12)
        assert mine.segment == theirs.segment
        for name in ma.push.SCALAR_FIELDS:
            a, b = getattr(mine, name), getattr(theirs, name)
            assert (math.isnan(a) and math.isnan(b)) or math.isclose(
                a, b, rel_tol=1e-9, abs_tol=1e-12), name
        assert np.allclose(mine.impulse, theirs.impulse, rtol=1e-9, atol=1e-12)
        assert mine.certainty == theirs.certainty
    pieces = () if lib.push_region is None else tuple(lib.push_region.pieces)
    assert [(p.segment, p.tau0, p.tau1, p.status) for p in got.region] == \
        [(int(p.segment), float(p.tau0), float(p.tau1), str(p.status)) for p in pieces]


DEMO_STATUS = rh.demo_status()


def test_the_demo_input_plans():
    """Example 2 at the demo pose: OK, or NO_PUSH_REGION (a rectangle pushed along its normals)."""
    assert DEMO_STATUS in (ma.STATUS_OK, ma.STATUS_NO_PUSH_REGION)


# ------------------------------------------------------------------------ parameters

def test_declared_defaults_equal_the_params_file(make_harness):
    h = make_harness(max_input_age=DEFAULTS['max_input_age'])
    values = {name: h.node.get_parameter(name).value for name in PARAMETER_NAMES}
    values['part.boundary.points'] = list(values['part.boundary.points'])
    assert values == rh.yaml_parameters()
    for name, _, ptype, description, _ in PARAMETERS:
        desc = h.node.describe_parameter(name)
        assert desc.type == ptype and desc.description == description
        if ptype == Parameter.Type.DOUBLE.value:
            assert len(desc.floating_point_range) == 1, name
        if ptype == Parameter.Type.INTEGER.value:
            assert len(desc.integer_range) == 1, name


def test_the_demo_fixture_has_positive_gaps():
    frame, fixels, pose = rh.load_fixture()
    values = rh.yaml_parameters()
    assert frame == values['fixture_frame']
    boundary = Boundary(values['part.boundary.kind'],
                        np.reshape(values['part.boundary.points'], (-1, 2)))
    problem = problem_from_fixels(Part(mass=1.0, inertia=1.0, pose=pose, boundary=boundary),
                                  fixels, values['time_step'])
    gaps = [c.gap for c in problem.contacts]
    assert min(gaps) > 0.01, gaps
    assert [tuple(f.position) for f in fixels] == [(-1.0, 0.0), (0.0, -1.0), (1.0, -1.0)]
    assert [tuple(f.normal) for f in fixels] == [(1.0, 0.0), (0.0, 1.0), (0.0, 1.0)]
    assert all(f.friction == 0.1 for f in fixels)


def test_the_params_file_is_read():
    with rh.ros_context(DOMAIN) as ctx:
        node = SeatingPlannerNode(
            context=ctx, start_parameter_services=False, use_global_arguments=False,
            cli_args=['--ros-args', '--params-file', str(rh.PARAMS_FILE),
                      '-p', 'pusher.friction:=0.25'])
        try:
            assert node.get_parameter('pusher.friction').value == 0.25
            assert node.config.pusher.friction == 0.25
            assert list(node.get_parameter('part.boundary.points').value) == \
                rh.yaml_parameters()['part.boundary.points']
        finally:
            node.destroy_node()


def test_invalid_initial_parameters_refuse_to_start():
    with rh.ros_context(DOMAIN) as ctx:
        with pytest.raises(Exception) as info:
            SeatingPlannerNode(context=ctx, start_parameter_services=False,
                               parameter_overrides=[Parameter('part.boundary.points',
                                                              value=[0.0, 0.0, 1.0, 0.0])])
        assert 'part.boundary.points' in str(info.value)


def test_parameter_change_triggers_a_replan(harness):
    h = harness
    h.publish_fixels()
    pose = h.publish_pose()
    first = h.wait_plan_of(pose)
    assert first.status == DEMO_STATUS
    count = h.node.plan_count
    [result] = h.node.set_parameters([Parameter('pusher.friction', value=0.3)])
    assert result.successful, result.reason
    assert h.node.config.pusher.friction == 0.3
    h.spin_until(lambda: h.node.plan_count > count, 'a replan after the parameter change')
    assert h.node.plan_count == count + 1
    assert h.node.last_plan.header.stamp == pose.header.stamp
    assert_equals_library(h.node.last_plan, pose, rh.example2_fixels(), pusher__friction=0.3)
    # the replan is published too
    h.spin_until(lambda: len(h.results) >= 2, 'the replan on ~/plan_result')


@pytest.mark.parametrize('name, value, text', [
    ('part.mass', -1.0, 'out of range'),
    ('part.mass', 0.0, 'out of range'),
    ('part.inertia', math.nan, 'out of range'),
    ('time_step', 2, 'Wrong parameter type'),
    ('pusher.friction', -0.5, 'out of range'),
    ('push_region.max_push_points', 0, 'out of range'),
    ('part.boundary.kind', 'circle', 'unknown boundary kind'),
    ('part.boundary.points', [-1.0, -1.0, -1.0, 1.0, 1.5, 1.0, 1.5, -1.0], 'clockwise'),
    ('part.boundary.points', [0.0, 0.0, 1.0, 0.0, 1.0], 'even number'),
    ('part.boundary.points', [0.0, 0.0, 1.0, 0.0], 'at least 3 points'),
    ('fixture_frame', '', 'non-empty'),
    ('max_input_age', -1.0, 'out of range'),
    # just past a range bound that rclpy's descriptor check lets through (found by make fuzz)
    ('time_step', 1e6 + 0.001, 'Parameter time_step out of range'),
    ('push_region.resolution', 1e6 + 0.001, 'Parameter push_region.resolution out of range'),
    ('part.mass', 1e9 * (1 + 1e-12), 'Parameter part.mass out of range'),
    # execution and verification (defaults of ~/plan_verified goals)
    ('execution.mode', 'push', 'execution.mode: must be one of hold, strike'),
    ('execution.seat_tolerance', 0.0, 'Parameter execution.seat_tolerance out of range'),
    ('verify.seed', 2 ** 32, 'Parameter verify.seed out of range'),
    ('execution.seat_tolerance', 0.75, 'Parameter execution.seat_tolerance out of range'),
    ('verify.rollouts', 0, 'Parameter verify.rollouts out of range'),
    ('verify.rollouts', 10001, 'Parameter verify.rollouts out of range'),
    ('verify.pose_uncertainty', [0.001, 0.001], 'verify.pose_uncertainty'),
    ('verify.pose_uncertainty', [0.001, -0.001, 0.0], 'verify.pose_uncertainty[1]'),
    ('verify.pose_uncertainty', [0.0, 0.0, 1.5], 'verify.pose_uncertainty[2]'),
    ('verify.pose_uncertainty', [math.nan, 0.0, 0.0], 'verify.pose_uncertainty[0]'),
    ('verify.friction_uncertainty', 1.5, 'Parameter verify.friction_uncertainty out of range'),
    ('verify.candidates', 0, 'Parameter verify.candidates out of range'),
    ('verify.seed', -1, 'Parameter verify.seed out of range'),
    ('verify.threads', 0, 'Parameter verify.threads out of range'),
    ('verify.time_budget', 0.0, 'Parameter verify.time_budget out of range'),
])
def test_invalid_parameter_is_refused_and_the_old_value_stays(harness, name, value, text):
    h = harness
    before = h.node.get_parameter(name).value
    config = h.node.config
    [result] = h.node.set_parameters([Parameter(name, value=value)])
    assert not result.successful
    assert text in result.reason
    after = h.node.get_parameter(name).value
    assert (list(after) == list(before)) if isinstance(before, (list, tuple)) or \
        hasattr(before, 'typecode') else after == before
    assert h.node.config is config


def test_execution_and_verify_parameters_apply(harness):
    h = harness
    result = h.node.set_parameters_atomically([
        Parameter('execution.mode', value='strike'),
        Parameter('verify.pose_uncertainty', value=[0.01, 0.0, 0.02]),
        Parameter('verify.rollouts', value=64), Parameter('verify.seed', value=5)])
    assert result.successful, result.reason
    config = h.node.config
    assert config.execution.mode == 'strike'
    assert config.verify.pose_uncertainty == (0.01, 0.0, 0.02)
    assert (config.verify.rollouts, config.verify.seed) == (64, 5)
    assert not h.call().verified     # ~/plan never verifies


def test_atomic_boundary_change_is_accepted(harness):
    h = harness
    points = [-1.0, -1.0, 1.5, -1.0, 1.5, 1.0, -1.0, 1.0, -1.2, 0.0]
    result = h.node.set_parameters_atomically([
        Parameter('part.boundary.kind', value='polygon'),
        Parameter('part.boundary.points', value=points)])
    assert result.successful, result.reason
    assert h.node.config.boundary.n_segments == 5


# ------------------------------------------------------------------ service statuses

def test_no_input_before_any_topic(harness):
    h = harness
    response = h.call(use_request_inputs=False)
    assert response.status == PlanSeating.Response.STATUS_NO_INPUT
    assert '/part_pose' in response.message and '/fixels' in response.message
    assert response.seating_set.empty and response.stable_seating_set.empty
    h.publish_fixels()
    h.spin_until(lambda: h.node._fixels is not None, 'the fixels to arrive')
    response = h.call(use_request_inputs=False)
    assert response.status == PlanSeating.Response.STATUS_NO_INPUT
    assert '/part_pose' in response.message and '/fixels' not in response.message


def test_example2_request_equals_the_library(harness):
    response = harness.call()
    assert response.status == DEMO_STATUS, response.message
    assert response.planning_time > 0.0
    assert_equals_library(response, harness_pose_msg(), rh.example2_fixels())
    assert harness.node.plan_count == 0  # service calls answer only


def harness_pose_msg(pose=None):
    """Return the pose message a request with ``pose`` carries."""
    return ma.pose_to_msg(rh.example2_pose() if pose is None else pose)


@pytest.mark.parametrize('max_push_points', [1, 2])
def test_max_push_points_of_the_request_and_of_the_parameter(harness, max_push_points):
    h = harness
    response = h.call(max_push_points=max_push_points)
    assert_equals_library(response, harness_pose_msg(), rh.example2_fixels(), max_push_points)
    assert len(response.push_points) <= max_push_points
    [ok] = h.node.set_parameters([Parameter('push_region.max_push_points',
                                            value=max_push_points)])
    assert ok.successful
    assert_equals_library(h.call(max_push_points=0), harness_pose_msg(), rh.example2_fixels(),
                          max_push_points)


def test_topic_inputs_plan_equals_the_library(harness):
    h = harness
    h.publish_fixels()
    pose = h.publish_pose(pose=(0.05, 0.1, -0.01))
    plan = h.wait_plan_of(pose)
    assert plan.header.frame_id == 'fixture'
    assert_equals_library(plan, pose, rh.example2_fixels())
    response = h.call(use_request_inputs=False)
    assert_equals_library(response, pose, rh.example2_fixels())


def _unit_normal_off():
    fixels = rh.example2_fixels()
    fixels[1].normal.y = 1.01
    return {'fixels': fixels}


def _fixels(n):
    return {'fixels': rh.example2_fixels()[:n]}


@pytest.mark.parametrize('kwargs, text', [
    ({'pose': (math.nan, 0.0, 0.0)}, 'part_pose.position'),
    ({'pose': (0.1, math.inf, 0.0)}, 'part_pose.position'),
    (_unit_normal_off(), 'fixels[1].normal'),
    (_fixels(2), 'contacts'),
    (_fixels(0), 'fixels'),
    ({'fixels': rh.example2_fixels() + rh.example2_fixels()[:1]}, 'contacts'),
    ({'pose': (-0.2, 0.05, 0.0)}, 'penetrat'),
])
def test_invalid_request_inputs(harness, kwargs, text):
    response = harness.call(**kwargs)
    assert response.status == PlanSeating.Response.STATUS_INVALID_INPUT
    assert text in response.message
    assert response.seating_set.empty and len(response.push_points) == 0
    assert harness.call().status == DEMO_STATUS


def test_non_unit_quaternion_in_the_request(harness):
    h = harness
    request = PlanSeating.Request(use_request_inputs=True, fixels=rh.example2_fixels())
    request.part_pose.orientation.w = 1.1
    response = rh.call(h.executor, h.plan_client, request)
    assert response.status == PlanSeating.Response.STATUS_INVALID_INPUT
    assert 'part_pose.orientation' in response.message


@pytest.mark.parametrize('which', ['pose', 'fixels'])
def test_frame_mismatch_names_both_frames(harness, which):
    h = harness
    h.publish_fixels(rh.fixel_array('world' if which == 'fixels' else 'fixture'))
    pose = h.publish_pose(frame_id='world' if which == 'pose' else 'fixture')
    plan = h.wait_plan_of(pose)
    response = h.call(use_request_inputs=False)
    for answer in (plan, response):
        assert answer.status == SeatingPlan.STATUS_INVALID_INPUT
        assert "'world'" in answer.message and "'fixture'" in answer.message
    assert which.replace('pose', 'part_pose') in response.message


def test_degenerate_fixture(harness):
    parallel = [Fixel((x, -1.05), (0.0, 1.0), 0.1) for x in (-0.5, 0.0, 0.5)]
    response = harness.call(fixels=[ma.fixel_to_msg(f) for f in parallel], pose=(0.0, 0.0, 0.0))
    assert response.status == PlanSeating.Response.STATUS_DEGENERATE_FIXTURE, response.message
    assert response.seating_set.empty
    assert harness.call().status == DEMO_STATUS


def test_stale_pose(make_harness):
    h = make_harness(max_input_age=1000.0)
    h.publish_fixels()
    old = h.publish_pose(stamp=h.now(-1e5))
    plan = h.wait_plan_of(old)
    response = h.call(use_request_inputs=False)
    for answer in (plan, response):
        assert answer.status == SeatingPlan.STATUS_STALE_INPUT
        assert 'max_input_age 1000 s' in answer.message
    # a fresh pose, and one without a stamp (aged from its receipt), plan again
    for stamp in (h.now(), TimeMsg()):
        fresh = h.publish_pose(stamp=stamp)
        h.spin_until(lambda: h.node._pose is not None
                     and h.node._pose.header.stamp == fresh.header.stamp, 'the fresh pose')
        assert h.call(use_request_inputs=False).status == DEMO_STATUS


def test_request_inputs_are_not_aged(make_harness):
    h = make_harness(max_input_age=1e-9)
    assert h.call().status == DEMO_STATUS


def test_no_push_region_status_of_the_library_keeps_the_sets(harness, monkeypatch):
    h = harness
    plan = h.node._planner.plan

    def no_region(scenario):
        return dataclasses.replace(plan(scenario), status='no_push_region',
                                   message='no point of the boundary seats the part')
    monkeypatch.setattr(h.node._planner, 'plan', no_region)
    response = h.call()
    assert response.status == PlanSeating.Response.STATUS_NO_PUSH_REGION
    assert response.message == 'no point of the boundary seats the part'
    assert not response.seating_set.empty


def test_no_push_region_error(harness, monkeypatch):
    def raise_no_region(scenario):
        raise NoPushRegionError('no point of the boundary can seat the part')
    monkeypatch.setattr(harness.node._planner, 'plan', raise_no_region)
    response = harness.call()
    assert response.status == PlanSeating.Response.STATUS_NO_PUSH_REGION
    assert 'no point of the boundary' in response.message


#: Example 2 fixels with friction 1 at a pose where the conservative stable seating set is
#: empty: with require_stability no push can seat the part stably.
AXIS_GAPS_POSE = (0.1, 0.05, 0.02)
STABLE_EMPTY_POSE = (0.0758757021246801, 0.1907242719589523, -0.08319693128352304)


def _friction(value):
    fixels = rh.example2_fixels()
    for f in fixels:
        f.friction = value
    return fixels


@pytest.mark.parametrize('pose, fixels, parameters', [
    # a frictionless pusher on the rectangle pushes along +-x or +-y only; at this pose
    # (no rotation to speak of) no such impulse closes the x and the y gaps at once
    (AXIS_GAPS_POSE, None, {}),
    (STABLE_EMPTY_POSE, _friction(1.0), {'push_region__require_stability': True}),
], ids=['rectangle', 'empty-stable-set'])
def test_no_push_region_from_real_geometry(make_harness, pose, fixels, parameters):
    h = make_harness(**parameters)
    fixels = rh.example2_fixels() if fixels is None else fixels
    response = h.call(fixels=fixels, pose=pose)
    expected = rh.library_outcome(harness_pose_msg(pose), fixels, **parameters)[0]
    assert_equals_library(response, harness_pose_msg(pose), fixels, **parameters)
    assert expected == PlanSeating.Response.STATUS_NO_PUSH_REGION, response.message
    assert response.status == PlanSeating.Response.STATUS_NO_PUSH_REGION
    assert len(response.push_points) == 0


def test_curved_part_with_push_points_equals_the_library(make_harness):
    """The shipped curved B-spline scenario through the node equals the library's plan of it."""
    scenario = load_scenario(rh.ROOT / 'config' / 'scenarios' / 'curved_bspline.yaml')
    part = scenario.problem.part
    h = make_harness(**{
        'part__mass': part.mass, 'part__inertia': part.inertia,
        'part__boundary__kind': part.boundary.kind,
        'part__boundary__points': [float(v) for v in part.boundary.points.ravel()],
        'time_step': scenario.problem.time_step, 'pusher__friction': scenario.pusher.friction,
        'push_region__resolution': scenario.push_region.resolution,
        'push_region__max_push_points': scenario.push_region.max_push_points,
        'push_region__require_stability': scenario.push_region.require_stability})
    response = h.call(pose=tuple(part.pose), fixels=[ma.fixel_to_msg(f) for f in scenario.fixels])
    lib = Planner().plan(scenario)
    assert_matches(response, ma.RESULT_STATUS[lib.status], lib,
                   '' if lib.status == 'ok' else lib.message)
    assert lib.push_region is not None
    assert len(response.push_points) > 0


@pytest.mark.parametrize('exc', [RuntimeError('boom'), SolverError('OSQP failed')])
def test_internal_error_and_the_node_keeps_serving(harness, monkeypatch, exc):
    h = harness
    real_plan = h.node._planner.plan
    errors = []
    logger = h.node.get_logger()
    monkeypatch.setattr(h.node, 'get_logger', lambda: _RecordingLogger(logger, errors))

    def fail(scenario):
        raise exc
    monkeypatch.setattr(h.node._planner, 'plan', fail)
    for _ in range(2):
        response = h.call()
        assert response.status == PlanSeating.Response.STATUS_INTERNAL_ERROR
        assert str(exc) in response.message
    if isinstance(exc, RuntimeError):
        tracebacks = [e for e in errors if 'Traceback' in e]
        assert len(tracebacks) == 1 and 'boom' in tracebacks[0]
    monkeypatch.setattr(h.node._planner, 'plan', real_plan)
    assert h.call().status == DEMO_STATUS


def test_internal_error_on_topics_is_published(harness, monkeypatch):
    h = harness

    def fail(scenario):
        raise ZeroDivisionError('planner bug')
    monkeypatch.setattr(h.node._planner, 'plan', fail)
    h.publish_fixels()
    plan = h.wait_plan_of(h.publish_pose())
    assert plan.status == SeatingPlan.STATUS_INTERNAL_ERROR
    assert 'planner bug' in plan.message


class _RecordingLogger:
    def __init__(self, logger, errors):
        self._logger, self._errors = logger, errors

    def error(self, message, **kwargs):
        self._errors.append(message)

    def __getattr__(self, name):
        return getattr(self._logger, name)


# ---------------------------------------------------------------------------- topics

def test_published_pose_triggers_plan_result_and_markers(harness):
    h = harness
    h.publish_fixels()
    pose = h.publish_pose()
    h.spin_until(lambda: any(r.header.stamp == pose.header.stamp for r in h.results),
                 'a plan_result for the pose')
    [plan] = [r for r in h.results if r.header.stamp == pose.header.stamp]
    assert plan.header.frame_id == 'fixture'
    assert_equals_library(plan, pose, rh.example2_fixels())
    h.spin_until(lambda: any(any(m.ns == 'boundary' for m in a.markers) for a in h.markers),
                 'markers with the boundary')
    markers = [a for a in h.markers if any(m.ns == 'boundary' for m in a.markers)][-1].markers
    assert markers[0].action == Marker.DELETEALL
    assert {m.ns for m in markers[1:]} >= {'boundary', 'fixels', 'status'}
    # ~/plan_result is latched: a late subscriber still gets the last plan
    late = []
    h.client.create_subscription(SeatingPlan, '/seating_planner/plan_result', late.append,
                                 rh.LATCHED_QOS)
    h.spin_until(lambda: late, 'the latched plan_result')
    assert late[-1].header.stamp == pose.header.stamp


def test_markers_are_built_only_for_subscribers_and_sent_to_a_late_one(harness):
    h = harness
    h.client.destroy_subscription(h.marker_sub)
    h.spin_until(lambda: h.node._marker_pub.get_subscription_count() == 0,
                 'the marker subscription to go away')
    h.publish_fixels()
    built = []
    original = ma.plan_markers

    def counting(*args):
        built.append(args)
        return original(*args)
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(ma, 'plan_markers', counting)
        first = h.wait_plan_of(h.publish_pose())
        second = h.wait_plan_of(h.publish_pose(pose=(0.06, 0.1, -0.06)))
        assert not built                        # nobody listens: no markers built
        late = []
        h.client.create_subscription(MarkerArray, '/seating_planner/markers', late.append,
                                     QoSProfile(depth=10))
        h.spin_until(lambda: late, 'the markers of the newest plan')
    assert len(built) == 1 and built[0][2] == second.header.stamp != first.header.stamp
    stamps = {m.header.stamp.sec * 10 ** 9 + m.header.stamp.nanosec
              for m in late[-1].markers if m.action != Marker.DELETEALL}
    assert stamps == {second.header.stamp.sec * 10 ** 9 + second.header.stamp.nanosec}


def test_fixels_are_latched_for_a_late_node(make_harness):
    h = make_harness()
    h.publish_fixels()
    # a second node (another context) started after the fixture was published gets it
    with rh.ros_context(DOMAIN) as ctx:
        late = SeatingPlannerNode(context=ctx, start_parameter_services=False,
                                  parameter_overrides=rh.node_overrides())
        with rh.executor_with(ctx, late) as executor:
            rh.spin_until(executor, lambda: late._fixels is not None, what='the latched fixels')
            assert len(late._fixels.fixels) == 3


def test_burst_of_poses_gives_a_bounded_number_of_plans_on_the_last_pose(harness):
    h = harness
    h.publish_fixels()
    h.wait_plan_of(h.publish_pose())
    count = h.node.plan_count
    base = h.now()
    poses = []
    for i in range(1000):
        stamp = TimeMsg(sec=base.sec, nanosec=(base.nanosec + i) % 1_000_000_000)
        poses.append(h.publish_pose(pose=(0.1 + 1e-5 * i, 0.05, 0.02), stamp=stamp))
    last = h.wait_plan_of(poses[-1])
    plans = h.node.plan_count - count
    assert 1 <= plans <= 20, plans
    assert_equals_library(last, poses[-1], rh.example2_fixels())
    # nothing is left over: no further plan without a new input
    for _ in range(20):
        h.executor.spin_once(timeout_sec=0)
    assert h.node.plan_count - count == plans


def test_spin_returns_when_the_context_is_shut_down():
    """The node's spin loop ends on shutdown even without a wake-up of the executor."""
    ctx = Context()
    rclpy.init(context=ctx, domain_id=DOMAIN)
    node = SeatingPlannerNode(context=ctx, start_parameter_services=False)
    executor = SingleThreadedExecutor(context=ctx)
    executor.add_node(node)
    thread = threading.Thread(target=spin, args=(executor, ctx))
    try:
        thread.start()
        rclpy.shutdown(context=ctx)
        thread.join(timeout=rh.DEADLINE)
        assert not thread.is_alive()
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)


def test_main_runs_on_its_own_handlers_and_exits_0_on_sigint(monkeypatch):
    """
    The node's main installs no rclpy signal handlers: SIGINT only asks its loop to stop.

    ``main`` runs in this process, in this module's ROS domain, with its spin
    loop (the main thread's; the action's thread spins as ever) replaced by
    one that checks which handlers are in force and signals itself.

    With rclpy's (the default of ``rclpy.init``), SIGINT raised
    KeyboardInterrupt in the main thread while rclpy's own thread triggered
    the executors' guard conditions, which that KeyboardInterrupt then had
    destroyed: SIGSEGV in ``rcl_trigger_guard_condition``.
    """
    seen = {}
    spin = node_module.spin

    def one_signal(executor, context, stop):
        if threading.current_thread() is not threading.main_thread():
            return spin(executor, context, stop)  # the action's thread
        seen['rclpy handlers'] = get_current_signal_handlers_options()
        seen['ours'] = signal.getsignal(signal.SIGINT)
        seen['before'] = stop()
        signal.raise_signal(signal.SIGINT)
        seen['after'] = stop()
        seen['context up'] = context.ok()
    monkeypatch.setattr(node_module, 'spin', one_signal)
    monkeypatch.setenv('ROS_DOMAIN_ID', str(DOMAIN))
    previous = signal.getsignal(signal.SIGINT)
    code = node_module.main(['seating_planner_node', '--ros-args', '--params-file',
                             str(rh.PARAMS_FILE)])
    assert code == 0
    assert seen['rclpy handlers'] == SignalHandlerOptions.NO
    assert getattr(seen['ours'], '__self__', None).__class__ is StopSignals
    assert not seen['before'] and seen['after'] and seen['context up']
    assert signal.getsignal(signal.SIGINT) is previous
