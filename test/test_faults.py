"""
Faults: a vanishing pose publisher, bad parameters, SIGKILL and restart, vanishing clients.

Every scenario is deterministic: staleness runs on a simulated clock (the node
uses ``use_sim_time`` and this test publishes ``/clock``, so the ages are exact
and nothing waits for wall time); a client disappears *inside* the node's
service callback, so the answer is sent after it is gone; the restarted node
is a real subprocess killed with SIGKILL.  Waits are bounded ``spin_once``
loops on conditions; every node, context and subprocess is cleaned up in
``finally``.  Each test's node runs in its own namespace of this module's ROS
domain (localhost only).
"""

import math
import os
import select
import signal
import subprocess
import sys
import time

from builtin_interfaces.msg import Time as TimeMsg
from geometry_msgs.msg import PoseStamped
import msg_adapters as ma
import numpy as np
import pytest
import rclpy
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rclpy.qos import QoSProfile
import ros_helpers as rh
from rosgraph_msgs.msg import Clock
from seating_planner.ros.node import SeatingPlannerNode
from seating_planner.ros.params import MIN_RESOLUTION
from seating_planner_interfaces.msg import FixelArray, SeatingPlan
from seating_planner_interfaces.srv import PlanSeating
from test_fuzz import assert_same_answer, library_answer, pose7
import yaml

pytestmark = pytest.mark.ros  # needs rclpy and the interfaces (conftest.py)

DOMAIN = rh.isolate_domain()

#: The demo input (Example 2 at its demo pose) and the library's answer to it.
POSE = rh.example2_pose()
DEMO = library_answer(pose7(*POSE), [
    (f.position.x, f.position.y, f.position.z, f.normal.x, f.normal.y, f.normal.z, f.friction)
    for f in rh.example2_fixels()])


def request(pose=POSE, use_request_inputs=True) -> PlanSeating.Request:
    """Return a request for ``pose`` and the Example 2 fixels."""
    req = PlanSeating.Request(use_request_inputs=use_request_inputs,
                              fixels=rh.example2_fixels())
    ma.pose_to_msg(pose, req.part_pose)
    return req


def library(pose=POSE, **parameters):
    """Return the library's answer for Example 2 at ``pose`` (node parameters as keywords)."""
    return rh.library_outcome(ma.pose_to_msg(pose), rh.example2_fixels(), **parameters)


def open_fds() -> int:
    """Return the number of open file descriptors of this process."""
    return len(os.listdir('/proc/self/fd'))


def rss_kib(pid='self') -> int:
    """Return the resident set size of a process [KiB]."""
    with open(f'/proc/{pid}/status', encoding='ascii') as status:
        for line in status:
            if line.startswith('VmRSS:'):
                return int(line.split()[1])
    raise AssertionError('no VmRSS')


# -------------------------------------------------------------- pose publisher goes away

def test_stale_when_the_pose_publisher_disappears_and_planning_resumes():
    """On a simulated clock: fresh, still fresh, gone and stale, back and planning again."""
    ns = '/faults_stale'
    with rh.ros_context(DOMAIN) as ctx:
        node = SeatingPlannerNode(
            context=ctx, namespace=ns, start_parameter_services=False,
            parameter_overrides=rh.node_overrides(max_input_age=2.0, use_sim_time=True))
        client = rclpy.create_node('stale_client', namespace=ns, context=ctx,
                                   start_parameter_services=False)
        with rh.executor_with(ctx, node, client) as executor:
            clock_pub = client.create_publisher(Clock, '/clock', QoSProfile(depth=10))
            fixels_pub = client.create_publisher(FixelArray, 'fixels', rh.LATCHED_QOS)
            pose_pub = client.create_publisher(PoseStamped, 'part_pose', QoSProfile(depth=1))
            plan = client.create_client(PlanSeating, f'{ns}/seating_planner/plan')
            rh.wait_for_service(executor, plan)

            def set_clock(seconds: float) -> TimeMsg:
                stamp = TimeMsg(sec=int(seconds), nanosec=round((seconds % 1) * 1e9))
                clock_pub.publish(Clock(clock=stamp))
                rh.spin_until(executor, lambda: node.get_clock().now().nanoseconds ==
                              stamp.sec * 10 ** 9 + stamp.nanosec, what='the node clock')
                return stamp

            def publish_pose(publisher, stamp) -> None:
                before = node._pose
                publisher.publish(rh.pose_stamped(POSE, stamp))
                rh.spin_until(executor, lambda: node._pose is not before and not node._dirty,
                              what='the node to take the pose')

            def ask():
                return rh.call(executor, plan, PlanSeating.Request(use_request_inputs=False))

            rh.spin_until(executor, lambda: (clock_pub.get_subscription_count() >= 1
                                             and fixels_pub.get_subscription_count() >= 1
                                             and pose_pub.get_subscription_count() >= 1),
                          what='the node to subscribe')
            t0 = 1000.0
            stamp = set_clock(t0)
            fixels_pub.publish(rh.fixel_array())
            rh.spin_until(executor, lambda: node._fixels is not None, what='the fixture')
            publish_pose(pose_pub, stamp)
            assert_same_answer(ask(), DEMO)
            set_clock(t0 + 1.5)                       # 1.5 s old: still fresh
            assert_same_answer(ask(), DEMO)
            client.destroy_publisher(pose_pub)        # the pose publisher disappears
            rh.spin_until(executor, lambda: node._pose_sub.get_publisher_count() == 0,
                          what='the node to see the publisher go')
            set_clock(t0 + 2.5)                       # past max_input_age
            answer = ask()
            assert answer.status == PlanSeating.Response.STATUS_STALE_INPUT
            assert answer.message == (f'{ns}/part_pose: the part pose is 2.500 s old '
                                      f'(max_input_age 2 s)')
            assert answer.seating_set.empty and len(answer.push_points) == 0
            set_clock(t0 + 100.0)
            assert ask().status == PlanSeating.Response.STATUS_STALE_INPUT
            # the publisher comes back: planning resumes, on the service and the topic
            pose_pub = client.create_publisher(PoseStamped, 'part_pose', QoSProfile(depth=1))
            rh.spin_until(executor, lambda: pose_pub.get_subscription_count() >= 1,
                          what='the node to match the new publisher')
            count = node.plan_count
            publish_pose(pose_pub, set_clock(t0 + 100.25))
            assert node.plan_count > count
            assert_same_answer(node.last_plan, DEMO)
            assert_same_answer(ask(), DEMO)


# ---------------------------------------------------------------- invalid parameters

def test_invalid_parameters_over_the_parameter_service_keep_the_old_values():
    """Set through the ROS parameter services from another node, as an operator would."""
    ns = '/faults_parameters'
    with rh.ros_context(DOMAIN) as ctx:
        node = SeatingPlannerNode(context=ctx, namespace=ns,
                                  parameter_overrides=rh.node_overrides())
        client = rclpy.create_node('parameter_client', namespace=ns, context=ctx,
                                   start_parameter_services=False)
        with rh.executor_with(ctx, node, client) as executor:
            parameters = AsyncParameterClient(client, f'{ns}/seating_planner')
            plan = client.create_client(PlanSeating, f'{ns}/seating_planner/plan')
            rh.spin_until(executor, parameters.services_are_ready, what='parameter services')
            rh.wait_for_service(executor, plan)

            def done(future):
                rh.spin_until(executor, future.done, what='a parameter service answer')
                return future.result()

            def set_one(name, value):
                [result] = done(parameters.set_parameters([Parameter(name, value=value)])).results
                return result

            assert set_one('pusher.friction', 0.3).successful
            clockwise = [-1.0, -1.0, -1.0, 1.0, 1.5, 1.0, 1.5, -1.0]
            for name, value, reason in [
                    ('pusher.friction', -1.0, 'Parameter pusher.friction out of range'),
                    ('pusher.friction', math.nan, 'out of range'),
                    ('pusher.friction', 1, 'Wrong parameter type'),
                    ('part.boundary.points', clockwise, 'part.boundary.points: the boundary '
                                                        'is clockwise'),
                    ('part.boundary.points', [0.0, 0.0, 1.0, 1.0, 1.0, 0.0, 0.0, 1.0],
                     'intersects itself'),
                    ('push_region.resolution', 1e-9, 'out of range'),
                    ('fixture_frame', '', 'fixture_frame: must be a non-empty frame name')]:
                result = set_one(name, value)
                assert not result.successful, (name, value)
                assert reason in result.reason, result.reason
            # atomically: a valid and an invalid value, neither is applied
            result = done(parameters.set_parameters_atomically([
                Parameter('pusher.friction', value=0.5),
                Parameter('part.boundary.points', value=[0.0, 0.0, 1.0, 0.0, 1.0])]))
            assert not result.result.successful
            assert 'even number' in result.result.reason
            values = done(parameters.get_parameters(
                ['pusher.friction', 'part.boundary.points', 'fixture_frame'])).values
            assert values[0].double_value == 0.3
            assert list(values[1].double_array_value) == \
                rh.yaml_parameters()['part.boundary.points']
            assert values[2].string_value == 'fixture'
            assert node.config.pusher.friction == 0.3
            assert_same_answer(rh.call(executor, plan, request()),
                               library(pusher__friction=0.3))


# ----------------------------------------------------------------- SIGKILL and restart

def start_node(tmp_path, params_file, tag: str):
    """Start the node script with a params file; its output goes to files in tmp_path."""
    return rh.start_node(params_file, DOMAIN, log_dir=tmp_path, tag=tag)


@pytest.mark.slow
def test_sigkill_and_restart_serve_from_the_parameters_and_the_latched_fixture(tmp_path):
    data = yaml.safe_load(rh.PARAMS_FILE.read_text(encoding='utf-8'))
    values = data['seating_planner']['ros__parameters']
    values['pusher']['friction'] = 0.2
    values['push_region']['max_push_points'] = 3
    values['max_input_age'] = rh.LARGE_AGE
    params_file = tmp_path / 'params.yaml'
    params_file.write_text(yaml.safe_dump(data), encoding='utf-8')
    expected = {'pusher__friction': 0.2, 'push_region__max_push_points': 3}
    first = start_node(tmp_path, params_file, 'first')
    second = None
    try:
        with rh.ros_context(DOMAIN) as ctx:
            client = rclpy.create_node('restart_client', context=ctx,
                                       start_parameter_services=False)
            fixels_pub = client.create_publisher(FixelArray, 'fixels', rh.LATCHED_QOS)
            pose_pub = client.create_publisher(PoseStamped, 'part_pose', QoSProfile(depth=1))
            plans = []
            client.create_subscription(SeatingPlan, '/seating_planner/plan_result',
                                       plans.append, rh.LATCHED_QOS)
            plan = client.create_client(PlanSeating, '/seating_planner/plan')
            with rh.executor_with(ctx, client) as executor:
                rh.wait_for_service(executor, plan)
                rh.spin_until(executor, lambda: (fixels_pub.get_subscription_count() >= 1
                                                 and pose_pub.get_subscription_count() >= 1),
                              what='the first node to subscribe')
                fixels_pub.publish(rh.fixel_array())  # the only fixture message of the test

                def pose_and_plan(pose):
                    # republished until planned with the fixture: the subscription count
                    # may still include the killed node's, so the first message can go to
                    # nobody (volatile), and the pose may overtake the latched fixels on
                    # the way to a new node (a plan of the pose alone is NO_INPUT)
                    msg = rh.pose_stamped(pose, client.get_clock().now().to_msg())
                    end = time.monotonic() + rh.DEADLINE

                    def planned():
                        return [p for p in plans if p.header.stamp == msg.header.stamp
                                and p.status != SeatingPlan.STATUS_NO_INPUT]
                    while not planned():
                        assert time.monotonic() < end, 'no plan of the pose'
                        pose_pub.publish(msg)
                        for _ in range(10):
                            executor.spin_once(timeout_sec=0.01)
                    return planned()[-1]

                assert_same_answer(pose_and_plan(POSE), library(**expected))
                first.send_signal(signal.SIGKILL)
                assert first.wait(timeout=30) == -signal.SIGKILL
                plans.clear()
                second = start_node(tmp_path, params_file, 'second')
                # the new node plans the latched fixture it got without a new message
                rh.spin_until(executor, lambda: any(
                    p.status == SeatingPlan.STATUS_NO_INPUT
                    and p.message == 'nothing received yet on /part_pose' for p in plans),
                    what='the restarted node to report the latched fixture')
                rh.spin_until(executor, lambda: pose_pub.get_subscription_count() >= 1,
                              what='the restarted node to subscribe the pose')
                moved = (POSE[0] + 0.01, POSE[1], POSE[2])
                assert_same_answer(pose_and_plan(moved), library(moved, **expected))
                answer = rh.call(executor, plan, PlanSeating.Request(use_request_inputs=False))
                assert_same_answer(answer, library(moved, **expected))
        second.send_signal(signal.SIGTERM)
        assert second.wait(timeout=30) == 0
        assert 'Traceback' not in (tmp_path / 'second.err').read_text(errors='replace')
    finally:
        rh.kill(first)
        if second is not None:
            rh.kill(second)


# ------------------------------------------------------- clients that vanish mid-call

CLIENT_SCRIPT = r"""
import sys
import rclpy
import msg_adapters as ma
from rclpy.context import Context
from seating_planner_interfaces.srv import PlanSeating
sys.path.insert(0, sys.argv[1])
import ros_helpers as rh
ctx = Context()
rclpy.init(context=ctx, domain_id=int(sys.argv[2]))
node = rclpy.create_node('vanishing_client', context=ctx, start_parameter_services=False)
client = node.create_client(PlanSeating, sys.argv[3])
assert client.wait_for_service(timeout_sec=30.0)
request = PlanSeating.Request(use_request_inputs=True, fixels=rh.example2_fixels())
ma.pose_to_msg(rh.example2_pose(), request.part_pose)
client.call_async(request)
print('sent', flush=True)
sys.stdin.read()  # never answered: killed by the test while the node plans
"""


@pytest.mark.slow
def test_clients_that_vanish_before_the_answer_leave_no_pending_state():
    """Clients destroyed (in-process) or SIGKILLed (subprocesses) while the node plans."""
    ns = '/faults_vanishing'
    service = f'{ns}/seating_planner/plan'
    with rh.ros_context(DOMAIN) as ctx:
        node = SeatingPlannerNode(context=ctx, namespace=ns, start_parameter_services=False,
                                  parameter_overrides=rh.node_overrides())
        callers = rclpy.create_node('callers', context=ctx, start_parameter_services=False)
        with rh.executor_with(ctx, node, callers) as executor:
            real_plan = node._planner.plan
            vanish = []     # what to do to the caller in the middle of the next plan
            planned = []

            def plan_after_the_caller_vanished(scenario):
                while vanish:
                    vanish.pop()()
                planned.append(1)
                return real_plan(scenario)
            node._planner.plan = plan_after_the_caller_vanished
            stable = callers.create_client(PlanSeating, service)
            rh.wait_for_service(executor, stable)
            state_before = (dict(node.__dict__), len(node._reported))

            def one_vanishing_call():
                client = callers.create_client(PlanSeating, service)
                rh.wait_for_service(executor, client)
                vanish.append(lambda: callers.destroy_client(client))
                count = len(planned)
                future = client.call_async(request())
                rh.spin_until(executor, lambda: len(planned) > count, what='the node to plan')
                for _ in range(5):  # let the node send its answer to nobody
                    executor.spin_once(timeout_sec=0)
                assert not future.done()

            for _ in range(30):  # warm-up: the DDS and allocator caches settle
                one_vanishing_call()
            fds, rss = open_fds(), rss_kib()
            for _ in range(300):
                one_vanishing_call()
            assert open_fds() <= fds, 'file descriptors leak'
            assert rss_kib() - rss < 8 * 1024, 'memory grows by more than 8 MiB'
            # subprocess clients SIGKILLed while the node plans their request
            for _ in range(2):
                process = subprocess.Popen(
                    [sys.executable, '-c', CLIENT_SCRIPT, str(rh.ROOT / 'test'), str(DOMAIN),
                     service], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                    env=rh.domain_env(DOMAIN))
                try:
                    ready, _, _ = select.select([process.stdout], [], [], rh.DEADLINE)
                    assert ready and process.stdout.readline() == b'sent\n'
                    vanish.append(lambda p=process: (p.kill(), p.wait(timeout=30)))
                    count = len(planned)
                    rh.spin_until(executor, lambda: len(planned) > count,
                                  what='the request of the subprocess')
                    assert process.returncode == -signal.SIGKILL
                finally:
                    rh.kill(process)
            # nothing is pending in the node, and it answers as before
            assert (dict(node.__dict__), len(node._reported)) == state_before
            for pose in (POSE, (POSE[0] + 0.02, POSE[1], POSE[2])):
                assert_same_answer(rh.call(executor, stable, request(pose)), library(pose))


# ------------------------------------------------------------- bounded computations

def test_long_computations_are_refused_or_capped_and_the_node_keeps_answering():
    ns = '/faults_bounds'
    with rh.ros_context(DOMAIN) as ctx:
        node = SeatingPlannerNode(context=ctx, namespace=ns, start_parameter_services=False,
                                  parameter_overrides=rh.node_overrides())
        client = rclpy.create_node('bounds_client', context=ctx, start_parameter_services=False)
        with rh.executor_with(ctx, node, client) as executor:
            plan = client.create_client(PlanSeating, f'{ns}/seating_planner/plan')
            rh.wait_for_service(executor, plan)
            angles = np.linspace(0.0, 2 * math.pi, 10_000, endpoint=False)
            circle = [float(v) for v in np.stack([np.cos(angles), np.sin(angles)],
                                                 axis=1).ravel()]
            start = time.perf_counter()
            [result] = node.set_parameters([Parameter('part.boundary.points', value=circle)])
            assert time.perf_counter() - start < 1.0
            assert not result.successful
            assert 'more than part.boundary.max_segments (1000)' in result.reason
            [result] = node.set_parameters([Parameter('push_region.resolution', value=1e-9)])
            assert not result.successful and 'out of range' in result.reason
            # allowed explicitly, 10,000 segments plan within the time budget
            result = node.set_parameters_atomically([
                Parameter('part.boundary.max_segments', value=10_000),
                Parameter('part.boundary.points', value=circle)])
            assert result.successful, result.reason
            answer = rh.call(executor, plan, request())
            assert answer.status != PlanSeating.Response.STATUS_INTERNAL_ERROR, answer.message
            assert answer.planning_time < 3.0
            assert node.set_parameters_atomically([
                Parameter('part.boundary.points', value=rh.yaml_parameters()[
                    'part.boundary.points']),
                Parameter('part.boundary.max_segments', value=1000)]).successful
            # a pushing region that takes about 30 times the budget to refine (30 ms, at the
            # smallest resolution) stops at the budget; a second request queued behind it is
            # answered too.  (Before issue 12's edge-family certificate, pusher friction 0.3
            # took 25 s; now it is decided in one level, so the budget is made small instead.)
            assert node.set_parameters_atomically([
                Parameter('pusher.friction', value=0.1),
                Parameter('push_region.time_budget', value=1e-3),
                Parameter('push_region.resolution', value=MIN_RESOLUTION)]).successful
            futures = [plan.call_async(request()), plan.call_async(request())]
            start = time.monotonic()
            rh.spin_until(executor, lambda: all(f.done() for f in futures),
                          what='both answers')
            elapsed = time.monotonic() - start
            for future in futures:
                answer = future.result()
                assert answer.status in (PlanSeating.Response.STATUS_OK,
                                         PlanSeating.Response.STATUS_NO_PUSH_REGION)
                assert 'planning time budget of 0.001 s reached: partial result' in answer.message
                assert answer.time_budget_reached
                assert answer.planning_time < 2.5, answer.planning_time
            assert elapsed < 6.0, elapsed
            assert node.set_parameters_atomically([
                Parameter('pusher.friction', value=0.0),
                Parameter('push_region.time_budget', value=1.0),
                Parameter('push_region.resolution', value=0.01)]).successful
            assert_same_answer(rh.call(executor, plan, request()), DEMO)


if __name__ == '__main__':
    sys.exit(pytest.main([__file__]))
