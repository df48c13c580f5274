"""
The ``~/plan_verified`` action in-process: the node on a SingleThreadedExecutor, an ActionClient.

The node spins in a thread of its own with the executor ``main`` uses; the
test's client node spins in the test thread.  Verification is the real
library's (MuJoCo rollouts) on the shipped rectangle fixture.  Nothing waits
on time: a :class:`Gate` holds the node's verification after a progress
report until the test has done what it must do while the goal runs (call
``~/plan``, cancel, send a second goal), and every wait is a bounded spin on
a condition (``rh.DEADLINE`` only stops a hang).
"""

from contextlib import contextmanager, ExitStack
import dataclasses
import math
import signal
import threading

from action_msgs.msg import GoalStatus
from geometry_msgs.msg import PoseStamped
import msg_adapters as ma
import numpy as np
import pytest
import rclpy
from rclpy.action import ActionClient
from rclpy.executors import SingleThreadedExecutor
import ros_helpers as rh
from seating_planner.errors import InvalidInputError
from seating_planner.execution.tip import TipConfig
from seating_planner.planner import Planner
from seating_planner.ros.node import GOAL_STOP_TIMEOUT, SeatingPlannerNode, spin
from seating_planner.ros.params import DEFAULTS, goal_config, NodeConfig
from seating_planner.scenario import (
    ExecutionConfig, load_scenario, MAX_ROLLOUTS, VerifyConfig)
from seating_planner_interfaces.action import PlanVerifiedPushes
from seating_planner_interfaces.msg import FixelArray
from seating_planner_interfaces.srv import PlanSeating

DOMAIN = rh.isolate_domain()
ACTION = '/seating_planner/plan_verified'
SCENARIO = load_scenario(rh.ROOT / 'config' / 'scenarios' / 'rectangle_fixels.yaml')

#: A small verification (a few seconds at most): 8 rollouts for each of 3 candidates.
SMALL = {'rollouts': 8, 'candidates': 3}
#: A verification far too large to finish in a test (stopped by cancel, preemption, budget).
HUGE = {'rollouts': 400, 'candidates': 10, 'time_budget': 3600.0}


def make_goal(**fields) -> PlanVerifiedPushes.Goal:
    """Return a goal on the rectangle fixture's pose and fixels (request inputs)."""
    goal = PlanVerifiedPushes.Goal(use_request_inputs=True,
                                   fixels=[ma.fixel_to_msg(f) for f in SCENARIO.fixels],
                                   **fields)
    ma.pose_to_msg(tuple(SCENARIO.problem.part.pose), goal.part_pose)
    return goal


@contextmanager
def a_goal_running(domain: int, client_name: str):
    """
    Send a :data:`HUGE` goal to the node in ``domain``; yield the client's executor once it runs.

    The goal runs once its first feedback is in; that feedback arrives even
    where the goal's response does not: rmw_fastrtps drops a response to a
    client whose reader it has not matched yet (ros2/rmw_fastrtps#842; 4 goals
    in about 290 in tools/stress_signal_exit.py runs).  A node that does not
    answer fails ``rh.spin_until`` (AssertionError).
    """
    with rh.ros_context(domain) as ctx:
        client = rclpy.create_node(client_name, context=ctx, start_parameter_services=False)
        action = ActionClient(client, PlanVerifiedPushes, ACTION)
        with rh.executor_with(ctx, client) as executor:
            rh.spin_until(executor, action.server_is_ready, what='the action server')
            feedback = []
            action.send_goal_async(make_goal(**HUGE), feedback_callback=feedback.append)
            rh.spin_until(executor, lambda: feedback, what='feedback')
            yield executor


class Gate:
    """Hold the node's verification after its ``after``-th progress report until released."""

    def __init__(self, node, after: int = 1):
        self.reached, self.released = threading.Event(), threading.Event()
        self.count = 0
        original = node._publish_progress

        def hooked(goal_handle, report, start):
            published = original(goal_handle, report, start)
            self.count += 1
            if self.count == after:
                self.reached.set()
                self.released.wait(rh.DEADLINE)
            return published
        node._publish_progress = hooked

    def release(self):
        self.released.set()


class Harness:
    """The node spun in a thread, as main() spins it (its action on its own executor); a client."""

    def __init__(self, executor, node, client):
        self.executor, self.node, self.client = executor, node, client
        self.action = ActionClient(client, PlanVerifiedPushes, ACTION)
        self.plan_client = client.create_client(PlanSeating, '/seating_planner/plan')
        self.feedback = {}
        self.published = {}  # goal id -> the last feedback the node published
        original = node._publish_progress

        def recording(goal_handle, report, start):
            published = original(goal_handle, report, start)
            self.published[bytes(goal_handle.goal_id.uuid)] = published
            return published
        node._publish_progress = recording
        rh.spin_until(executor, self.action.server_is_ready, what='the action server')
        rh.wait_for_service(executor, self.plan_client)

    def spin_until(self, condition, what='condition'):
        rh.spin_until(self.executor, condition, what=what)

    def send(self, goal):
        """Send a goal, spin until it is accepted; return its client goal handle."""
        received = []
        future = self.action.send_goal_async(
            goal, feedback_callback=lambda msg: received.append(msg.feedback))
        self.spin_until(future.done, 'the goal to be accepted')
        handle = future.result()
        assert handle.accepted
        self.feedback[bytes(handle.goal_id.uuid)] = received
        return handle

    def feedback_of(self, handle):
        return self.feedback[bytes(handle.goal_id.uuid)]

    def result(self, handle):
        """Spin until the goal's result arrives; return ``(status, result)``."""
        future = handle.get_result_async()
        self.spin_until(future.done, 'the goal result')
        return future.result().status, future.result().result

    def run(self, goal):
        handle = self.send(goal)
        return (*self.result(handle), self.feedback_of(handle))

    def wait_last_feedback(self, handle):
        """Spin until the last feedback of an ended goal is in (it may trail the result)."""
        feedback = self.feedback_of(handle)
        last = self.published[bytes(handle.goal_id.uuid)]
        # elapsed identifies a message (== on messages fails on the NaNs of a push point)
        self.spin_until(lambda: feedback and feedback[-1].elapsed == last.elapsed,
                        'the last feedback')
        return feedback


def _stop(ctx, executor, thread):
    rclpy.try_shutdown(context=ctx)
    thread.join(timeout=rh.DEADLINE)
    assert not thread.is_alive(), 'the node executor did not stop'
    executor.shutdown()


@pytest.fixture
def make_harness():
    """Return a factory of harnesses (node parameter overrides as keywords, dots as ``__``)."""
    with ExitStack() as stack:
        def make(**parameters):
            ctx = stack.enter_context(rh.ros_context(DOMAIN))
            node = SeatingPlannerNode(context=ctx, start_parameter_services=False,
                                      parameter_overrides=rh.node_overrides(**parameters))
            stack.callback(node.destroy_node)
            executor = SingleThreadedExecutor(context=ctx)
            executor.add_node(node)
            thread = threading.Thread(target=spin, args=(executor, ctx), daemon=True)
            thread.start()
            stack.callback(_stop, ctx, executor, thread)
            client = rclpy.create_node('action_test_client', context=ctx,
                                       start_parameter_services=False)
            client_executor = stack.enter_context(rh.executor_with(ctx, client))
            return Harness(client_executor, node, client)
        yield make


@pytest.fixture
def harness(make_harness):
    return make_harness()


def library_verified_plan(**goal):
    """Return the library's verified plan of the rectangle fixture (node defaults + ``goal``)."""
    v = {name.split('.', 1)[1]: DEFAULTS[name] for name in DEFAULTS if name.startswith('verify.')}
    v.update({k: goal[k] for k in ('rollouts', 'candidates') if k in goal})
    region = dataclasses.replace(SCENARIO.push_region, time_budget=v.pop('time_budget'))
    scenario = dataclasses.replace(
        SCENARIO, push_region=region,
        execution=ExecutionConfig(DEFAULTS['execution.mode'],
                                  DEFAULTS['execution.seat_tolerance']),
        verify=VerifyConfig(rollouts=v['rollouts'], pose_uncertainty=tuple(v['pose_uncertainty']),
                            friction_uncertainty=v['friction_uncertainty'],
                            candidates=v['candidates'], seed=v['seed']))
    return Planner().plan(scenario)


def assert_monotone(feedback):
    done = [f.rollouts_done for f in feedback]
    assert done == sorted(done), done
    assert all(f.rollouts_done <= f.rollouts_total for f in feedback)
    assert len({f.rollouts_total for f in feedback}) == 1
    elapsed = [f.elapsed for f in feedback]
    assert elapsed == sorted(elapsed) and elapsed[0] > 0.0


# ------------------------------------------------------------------------------ goals

def test_the_node_parameters_are_the_rectangle_scenario():
    """The node's defaults plan the same part as rectangle_fixels.yaml (the reference below)."""
    config = NodeConfig.from_values(DEFAULTS)
    part = SCENARIO.problem.part
    assert np.array_equal(config.boundary.points, part.boundary.points)
    assert (config.mass, config.inertia, config.time_step) == \
        (part.mass, part.inertia, SCENARIO.problem.time_step)
    assert config.pusher == SCENARIO.pusher
    assert config.push_region.resolution == SCENARIO.push_region.resolution
    assert config.push_region.max_push_points == SCENARIO.push_region.max_push_points


def test_a_verified_plan_with_monotone_feedback_equals_the_library(harness):
    handle = harness.send(make_goal(**SMALL))
    status, result = harness.result(handle)
    feedback = harness.wait_last_feedback(handle)
    assert status == GoalStatus.STATUS_SUCCEEDED, result.plan.message
    plan = result.plan
    assert plan.verified and not result.partial and not result.cancelled
    assert plan.header.frame_id == 'fixture'
    assert len(feedback) >= 2
    assert_monotone(feedback)
    assert feedback[-1].has_best
    lib = library_verified_plan(**SMALL)
    assert plan.status == ma.RESULT_STATUS[lib.status]
    assert plan.message == lib.message
    got = ma.plan_from_msg(plan).push_points
    assert len(got) == len(lib.push_points) > 0
    for mine, theirs in zip(got, lib.push_points):
        assert np.allclose(mine.position, theirs.position, rtol=0, atol=1e-12)
        assert np.allclose(mine.force, theirs.force, rtol=1e-12, atol=1e-12, equal_nan=True)
        assert (mine.execution, mine.rollouts, mine.outcome, mine.source) == \
            (theirs.execution, theirs.rollouts, theirs.outcome, theirs.source)
        for name in ('success_rate', 'success_lower', 'hold_time'):
            a, b = getattr(mine, name), getattr(theirs, name)
            assert a == b or (math.isnan(a) and math.isnan(b)), name
    assert SMALL['rollouts'] <= got[0].rollouts <= 2 * SMALL['rollouts']  # + confirmation
    assert feedback[-1].best.success_lower == max(p.success_lower for p in got)


def test_cancel_stops_within_one_batch_with_a_partial_result(harness):
    gate = Gate(harness.node)
    handle = harness.send(make_goal(**HUGE))
    harness.spin_until(gate.reached.is_set, 'the first progress report')
    cancel = handle.cancel_goal_async()
    harness.spin_until(cancel.done, 'the cancel response')
    assert len(cancel.result().goals_canceling) == 1
    gate.release()
    status, result = harness.result(handle)
    assert status == GoalStatus.STATUS_CANCELED
    assert result.cancelled and result.partial
    assert result.plan.verified and 'canceled by the client' in result.plan.message
    assert gate.count <= 2       # the batch under way when released, then it stopped
    feedback = harness.wait_last_feedback(handle)
    assert_monotone(feedback)
    assert feedback[-1].rollouts_done < feedback[-1].rollouts_total


def test_a_new_goal_preempts_the_running_one(harness):
    gate = Gate(harness.node)
    first = harness.send(make_goal(**HUGE))
    harness.spin_until(gate.reached.is_set, 'the first goal to run')
    second = harness.send(make_goal(**SMALL))
    gate.release()
    status, result = harness.result(first)
    assert status == GoalStatus.STATUS_ABORTED
    assert result.cancelled and result.partial
    assert 'preempted by a newer goal' in result.plan.message
    status, result = harness.result(second)
    assert status == GoalStatus.STATUS_SUCCEEDED, result.plan.message
    assert result.plan.verified and not result.partial and not result.cancelled
    assert_monotone(harness.wait_last_feedback(second))


def test_plan_service_answers_while_a_goal_runs(harness):
    gate = Gate(harness.node)
    handle = harness.send(make_goal(**SMALL))
    result_future = handle.get_result_async()
    harness.spin_until(gate.reached.is_set, 'the goal to run')
    request = PlanSeating.Request(use_request_inputs=True,
                                  fixels=[ma.fixel_to_msg(f) for f in SCENARIO.fixels])
    ma.pose_to_msg(tuple(SCENARIO.problem.part.pose), request.part_pose)
    response = rh.call(harness.executor, harness.plan_client, request)
    status, lib, message = rh.library_outcome(request.part_pose, request.fixels)
    assert response.status == status and response.message == message
    assert not response.verified
    assert len(response.push_points) == len(lib.push_points)
    assert not result_future.done() and not gate.released.is_set()  # the goal was held
    gate.release()
    harness.spin_until(result_future.done, 'the goal result')
    assert result_future.result().status == GoalStatus.STATUS_SUCCEEDED


def test_the_time_budget_stops_the_verification(harness):
    status, result, feedback = harness.run(make_goal(**{**HUGE, 'time_budget': 0.5}))
    assert status == GoalStatus.STATUS_SUCCEEDED, result.plan.message
    assert result.partial and not result.cancelled
    assert result.plan.time_budget_reached
    assert 'time budget of 0.5 s reached' in result.plan.message


@pytest.mark.parametrize('fields, text', [
    ({'rollouts': MAX_ROLLOUTS + 1}, 'rollouts: out of range'),
    ({'execution_mode': 'push'}, 'execution_mode: must be one of hold, strike'),
    ({'pose_uncertainty': [0.1]}, 'pose_uncertainty: expected 3 values'),
    ({'pose_uncertainty': [0.0, 0.0, 2.0]}, 'pose_uncertainty[2]'),
    ({'friction_uncertainty': [0.1, 0.2]}, 'friction_uncertainty: expected 1 value'),
    ({'friction_uncertainty': [1.5]}, 'friction_uncertainty: out of range'),
    ({'seat_tolerance': 0.9}, 'seat_tolerance: out of range'),
    ({'time_budget': -1.0}, 'time_budget: out of range'),
])
def test_invalid_goal_is_aborted_naming_the_field(harness, fields, text):
    status, result, feedback = harness.run(make_goal(**fields))
    assert status == GoalStatus.STATUS_ABORTED
    assert result.plan.status == ma.STATUS_INVALID_INPUT
    assert text in result.plan.message
    assert not feedback and not result.plan.verified


def test_invalid_request_inputs_and_missing_topics_abort(harness):
    goal = make_goal(**SMALL)
    goal.part_pose.position.x = math.nan
    status, result, _ = harness.run(goal)
    assert status == GoalStatus.STATUS_ABORTED
    assert result.plan.status == ma.STATUS_INVALID_INPUT
    assert 'part_pose.position' in result.plan.message
    status, result, _ = harness.run(PlanVerifiedPushes.Goal(use_request_inputs=False))
    assert status == GoalStatus.STATUS_ABORTED
    assert result.plan.status == ma.STATUS_NO_INPUT


def test_a_goal_on_the_topic_inputs(harness):
    """Plan the newest part_pose and fixels (use_request_inputs false), stamped like the pose."""
    fixels_pub = harness.client.create_publisher(FixelArray, 'fixels', rh.LATCHED_QOS)
    pose_pub = harness.client.create_publisher(PoseStamped, 'part_pose', 10)
    harness.spin_until(lambda: fixels_pub.get_subscription_count() > 0
                       and pose_pub.get_subscription_count() > 0, 'the node subscriptions')
    fixels_pub.publish(rh.fixel_array(fixels=SCENARIO.fixels))
    pose = rh.pose_stamped(tuple(SCENARIO.problem.part.pose),
                           harness.client.get_clock().now().to_msg())
    pose_pub.publish(pose)
    node = harness.node
    harness.spin_until(lambda: node._pose is not None and node._fixels is not None
                       and node._pose.header.stamp == pose.header.stamp, 'the inputs')
    status, result, _ = harness.run(PlanVerifiedPushes.Goal(use_request_inputs=False, **SMALL))
    assert status == GoalStatus.STATUS_SUCCEEDED, result.plan.message
    assert result.plan.verified and result.plan.header.stamp == pose.header.stamp
    assert result.plan.message == library_verified_plan(**SMALL).message


def test_internal_error_is_answered_and_logged_once(harness, monkeypatch):
    errors = []
    logger = harness.node.get_logger()

    class Recording:
        def error(self, message, **kwargs):
            errors.append(message)

        def __getattr__(self, name):
            return getattr(logger, name)
    monkeypatch.setattr(harness.node, 'get_logger', lambda: Recording())

    def fail(scenario, progress=None, should_stop=None):
        raise RuntimeError('verifier bug')
    real = harness.node._verify_planner.plan
    monkeypatch.setattr(harness.node._verify_planner, 'plan', fail)
    for _ in range(2):
        status, result, _ = harness.run(make_goal(**SMALL))
        assert status == GoalStatus.STATUS_ABORTED
        assert result.plan.status == ma.STATUS_INTERNAL_ERROR
        assert 'verifier bug' in result.plan.message
    tracebacks = [e for e in errors if 'Traceback' in e]
    assert len(tracebacks) == 1 and 'verifier bug' in tracebacks[0]
    monkeypatch.setattr(harness.node._verify_planner, 'plan', real)
    status, result, _ = harness.run(make_goal(**SMALL))
    assert status == GoalStatus.STATUS_SUCCEEDED and result.plan.verified


def test_topic_replanning_and_plan_never_verify(harness, monkeypatch):
    seen = []
    real = harness.node._planner.plan

    def recording(scenario):
        seen.append(scenario.verify.rollouts)
        return real(scenario)
    monkeypatch.setattr(harness.node._planner, 'plan', recording)
    request = PlanSeating.Request(use_request_inputs=True,
                                  fixels=[ma.fixel_to_msg(f) for f in SCENARIO.fixels])
    ma.pose_to_msg(tuple(SCENARIO.problem.part.pose), request.part_pose)
    response = rh.call(harness.executor, harness.plan_client, request)
    assert not response.verified and seen == [0]
    assert harness.node.config.verify.rollouts == DEFAULTS['verify.rollouts'] > 0


# -------------------------------------------------------------------- goal_config (pure)

def test_goal_zero_and_empty_fields_keep_the_parameters():
    config = goal_config(DEFAULTS, PlanVerifiedPushes.Goal())
    assert config == NodeConfig.from_values(DEFAULTS)


def test_goal_fields_override_the_parameters():
    goal = PlanVerifiedPushes.Goal(
        max_push_points=2, time_budget=5.0, execution_mode='strike', seat_tolerance=0.01,
        rollouts=7, pose_uncertainty=[0.0, 0.0, 0.0], friction_uncertainty=[0.0],
        candidates=4, seed=9)
    config = goal_config(DEFAULTS, goal)
    assert config.push_region.max_push_points == 2 and config.verify_time_budget == 5.0
    assert config.execution == ExecutionConfig('strike', 0.01)
    assert config.verify == VerifyConfig(rollouts=7, pose_uncertainty=(0.0, 0.0, 0.0),
                                         friction_uncertainty=0.0, candidates=4, seed=9,
                                         threads=DEFAULTS['verify.threads'])
    assert DEFAULTS['verify.friction_uncertainty'] > 0.0   # the explicit zero overrode it


def test_goal_tip_fields_override_the_pusher_parameters():
    goal = PlanVerifiedPushes.Goal(tip_shape='flat', tip_width=0.4,
                                   pusher_friction_uncertainty=[0.3])
    config = goal_config(DEFAULTS, goal)
    assert config.pusher.tip == TipConfig('flat', width=0.4)
    assert config.verify.pusher_friction_uncertainty == 0.3
    assert DEFAULTS['pusher.tip.shape'] == ''       # the parameter: round for held pushes
    assert NodeConfig.from_values(DEFAULTS).pusher.tip_for('hold').shape == 'round'


@pytest.mark.parametrize('goal, field', [
    (dict(tip_shape='square'), 'tip_shape'),
    (dict(tip_shape='round', tip_radius=-1.0), 'tip_radius'),
    (dict(pusher_friction_uncertainty=[0.1, 0.2]), 'pusher_friction_uncertainty'),
    (dict(pusher_friction_uncertainty=[1.5]), 'pusher_friction_uncertainty')])
def test_goal_tip_errors_name_the_goal_field(goal, field):
    with pytest.raises(InvalidInputError) as info:
        goal_config(DEFAULTS, PlanVerifiedPushes.Goal(**goal))
    assert info.value.field == field


def test_goal_errors_name_the_goal_field():
    with pytest.raises(InvalidInputError) as info:
        goal_config(DEFAULTS, PlanVerifiedPushes.Goal(candidates=100000))
    assert info.value.field == 'candidates'
    with pytest.raises(InvalidInputError) as info:
        goal_config(DEFAULTS, PlanVerifiedPushes.Goal(pose_uncertainty=[0.0, -1.0, 0.0]))
    assert info.value.field == 'pose_uncertainty[1]'


@contextmanager
def _destroying_during_a_goal(give_up=lambda: False):
    """
    Yield ``(harness, node, gate, destroyer, errors, ended)``: destroy_node running under a goal.

    As ``main`` after a signal: the node's executor is stopped first, then
    ``destroy_node(give_up)`` runs in a thread (``destroyer``; what it raises
    goes to ``errors``) while a goal is held in its progress report by
    ``gate``; ``ended`` collects ``(result, status)`` of each goal that ends.
    Yields once ``destroy_node`` has begun.
    """
    with ExitStack() as stack:
        ctx = stack.enter_context(rh.ros_context(DOMAIN))
        node = SeatingPlannerNode(context=ctx, start_parameter_services=False,
                                  parameter_overrides=rh.node_overrides())
        stack.callback(node.destroy_node)     # on failure (a call after a full one: nothing)
        ended = []
        execute = node._execute_counted

        def recording(goal_handle):
            result = execute(goal_handle)
            ended.append((result, goal_handle.status))
            return result
        node._execute_counted = recording
        executor = SingleThreadedExecutor(context=ctx)
        executor.add_node(node)
        stack.callback(executor.shutdown)
        stop_spinning = threading.Event()
        thread = threading.Thread(target=spin, args=(executor, ctx, stop_spinning.is_set),
                                  daemon=True)
        thread.start()
        stack.callback(thread.join, rh.DEADLINE)
        stack.callback(stop_spinning.set)
        client = rclpy.create_node('destroy_test_client', context=ctx,
                                   start_parameter_services=False)
        harness = Harness(stack.enter_context(rh.executor_with(ctx, client)), node, client)
        gate = Gate(node)
        stack.callback(gate.release)
        harness.send(make_goal(**HUGE))
        harness.spin_until(gate.reached.is_set, 'the goal to run')
        stop_spinning.set()
        thread.join(rh.DEADLINE)
        errors = []

        def destroy():
            try:
                node.destroy_node(give_up=give_up)
            except BaseException as exc:  # reported below, not lost in the thread
                errors.append(exc)
        destroyer = threading.Thread(target=destroy, daemon=True)
        destroyer.start()
        stack.callback(destroyer.join, rh.DEADLINE)
        stack.callback(gate.release)  # first, on failure: destroy_node waits for the held goal
        harness.spin_until(node._stopping.is_set, 'destroy_node to begin')
        yield harness, node, gate, destroyer, errors, ended


def test_destroy_node_stops_the_running_goal_before_its_executor():
    """
    destroy_node ends a running goal (after its batch) before it stops the action's executor.

    It must wait for the goal (the executor still up, so a new goal is refused
    rather than lost), and the goal ends ABORTED as stopped by the shutdown.
    Before, the executor was shut down under the running goal, which then
    failed on it ("exception was never retrieved").
    """
    with _destroying_during_a_goal() as (harness, node, gate, destroyer, errors, ended):
        # The goal is held by the gate: destroy_node waits, the action still serves.
        assert destroyer.is_alive() and not node._action_stop.is_set()
        refused = harness.action.send_goal_async(make_goal(**SMALL))
        harness.spin_until(refused.done, 'the answer to a goal sent during shutdown')
        assert not refused.result().accepted
        gate.release()
        harness.spin_until(lambda: not destroyer.is_alive(), 'destroy_node to return')
        assert not errors, errors
        ((result, status),) = ended
        assert status == GoalStatus.STATUS_ABORTED
        assert result.partial and result.cancelled
        assert result.plan.message.endswith('; stopped: the node is shutting down')


def test_destroy_node_stops_waiting_when_told_to_give_up():
    """
    ``give_up()`` (``main``: a second signal) ends destroy_node's wait for a running goal.

    The goal is still held when destroy_node returns: the action's executor is
    stopped, and its server is left until a second call, after the goal has
    ended, destroys it (a server left in the domain would answer the next
    test's client in place of that test's node).
    """
    hurry = threading.Event()
    with _destroying_during_a_goal(hurry.is_set) as (harness, node, gate, destroyer, errors,
                                                     ended):
        assert destroyer.is_alive()
        hurry.set()
        # Well before destroy_node's own limit (GOAL_STOP_TIMEOUT), which also ends the wait.
        rh.spin_until(harness.executor, lambda: not destroyer.is_alive(),
                      deadline=GOAL_STOP_TIMEOUT / 3, what='destroy_node to give up')
        assert not errors, errors
        assert node._action_stop.is_set() and not ended and node._goals_running == 1
        gate.release()
        harness.spin_until(lambda: node._goals_running == 0, 'the goal to end')
        ((result, _),) = ended
        assert result.plan.message.endswith('; stopped: the node is shutting down')
        assert not node._destroyed
        node.destroy_node()
        assert node._destroyed
        harness.spin_until(lambda: not harness.action.server_is_ready(), 'the server to go')


# -------------------------------------------------------------------------- process

@pytest.mark.parametrize('sig', [signal.SIGTERM, signal.SIGINT])
def test_a_signal_during_a_goal_exits_0(tmp_path, sig):
    """The node process stops cleanly (code 0, nothing on stderr) on a signal during a goal."""
    process = rh.start_node(rh.PARAMS_FILE, DOMAIN, log_dir=tmp_path)
    try:
        with a_goal_running(DOMAIN, 'action_process_client'):
            assert process.poll() is None
            process.send_signal(sig)
            assert process.wait(timeout=rh.DEADLINE) == 0
        stderr = (tmp_path / 'node.err').read_text(errors='replace')
        assert 'Traceback' not in stderr and 'never retrieved' not in stderr, stderr
        assert 'WARN' not in stderr and 'ERROR' not in stderr, stderr
    finally:
        rh.kill(process)
