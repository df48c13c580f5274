"""
The ``seating_planner`` ROS 2 node: where and how hard to push a part so that it seats.

A thin layer over :class:`seating_planner.planner.Planner` (the only module of
the package that imports rclpy; messages are converted by :mod:`msg_adapters`,
the parameters declared and validated by :mod:`seating_planner.ros.params`).

Interface (node name ``seating_planner``):

* subscribes ``part_pose`` (``geometry_msgs/PoseStamped``, keep last 1,
  reliable): the part's centre-of-mass frame in the fixture frame;
* subscribes ``fixels`` (``seating_planner_interfaces/FixelArray``, keep last
  1, reliable, transient local, so a node started late still gets the fixture;
  the publisher must be transient local too);
* service ``~/plan`` (``seating_planner_interfaces/PlanSeating``): fast, never
  verifies in simulation;
* action ``~/plan_verified`` (``seating_planner_interfaces/PlanVerifiedPushes``):
  the same plan with its pushes verified in time-resolved simulation under pose
  and friction errors (see "Verified plans" below);
* publishes ``~/plan_result`` (``SeatingPlan``, transient local) after every
  topic-driven replan, and ``~/markers`` (``visualization_msgs/MarkerArray``,
  transient local) with the boundary coloured by push-region status, the push
  arrows and the fixels.  Markers cost about as much as a plan to build and
  send, so they are built only while ``~/markers`` has a subscriber; a new
  subscriber (RViz started later) is sent the markers of the newest plan at
  once.

Replanning: the subscription callbacks only store the newest message and
mark the inputs dirty, then trigger a guard condition; the guard's callback
plans once from whatever is newest at that moment and clears the flag.  With
keep-last-1 subscriptions the middleware overwrites poses that were not taken
yet, so a burst of poses costs one plan per executor turn, never a backlog,
and the last plan is always on the last pose.  A parameter change (validated
in the on-set callback, applied in the post-set callback) also marks the
inputs dirty.  Service calls answer the caller only; they do not publish.

Staleness: the age of a topic pose is the node clock's ``now()`` minus the
pose's ``header.stamp`` (its measurement time), checked when planning; a
pose with a zero stamp is aged from the time the node received it.  Poses
older than ``max_input_age`` (0 disables the check) give STATUS_STALE_INPUT.
The fixture (``fixels``) is static and latched, so it does not age; request
inputs (``use_request_inputs: true``) carry no stamp and are not aged.

Frames: ``part_pose`` and ``fixels`` must carry ``header.frame_id`` equal to
the ``fixture_frame`` parameter (otherwise STATUS_INVALID_INPUT naming both).
Request inputs are taken to be in the fixture frame.

Friction: each fixel message carries its friction; NaN means "not given" and
is replaced by the ``default_fixel_friction`` parameter (topic and request
fixels alike).  The part is planned at rest (zero velocity).

Bounds (a node next to misbehaving publishers must keep answering): a boundary
has at most ``part.boundary.max_segments`` points, ``push_region.resolution``
is at least :data:`~seating_planner.ros.params.MIN_RESOLUTION`, and every plan stops at
``push_region.time_budget`` with the best partial result (its status,
``time_budget_reached`` set, and a message that says how far it got, see
:mod:`seating_planner.planner`).  Inputs
are checked before the expensive steps: the fixel count before the rays are
cast, and magnitudes above :data:`seating_planner.input.scenario.MAX_MAGNITUDE`
(friction :data:`~seating_planner.input.scenario.MAX_FRICTION`) are refused naming
the field.

Verified plans (``~/plan_verified``, doc/ros_interface.md): a goal's zero or
empty field means the node's parameter (``execution.*``, ``verify.*``); feedback
follows every batch of rollouts; one goal at a time, a new one preempts the
running one (ABORTED, partial result); cancel, preemption, shutdown and the time
budget stop it after its current batch.  The goal plans on a planner of its own,
on a helper node (``<name>_verify``) spun by a MultiThreadedExecutor in a thread
of its own, so ``~/plan`` and the topics are served meanwhile by the node's own
executor (rclpy runs execute callbacks outside callback groups: a lock
serialises the goals).

Errors never leave a callback: library errors become their status code with
the library's message (``fixels:`` in front of a degenerate-fixture message
that names no field); anything unexpected becomes STATUS_INTERNAL_ERROR and
its traceback is logged the first time it occurs.  SIGINT and SIGTERM stop
the node cleanly with exit code 0: ``main`` installs
:class:`~seating_planner.ros.stop_signals.StopSignals` instead of rclpy's
handlers, its spin loop ends within :data:`SHUTDOWN_POLL` seconds of the
signal (after a callback already running), the node is destroyed on a live
context (a running goal ends ABORTED after its batch), then the context is
shut down and ``main`` returns 0.
"""

import threading
import time
import traceback
from typing import Any, Callable, Dict, Optional, Tuple

from geometry_msgs.msg import PoseStamped
import msg_adapters as ma
from rcl_interfaces.msg import SetParametersResult
import rclpy
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.event_handler import PublisherEventCallbacks
from rclpy.exceptions import ParameterException
from rclpy.executors import (
    ExternalShutdownException, MultiThreadedExecutor, SingleThreadedExecutor)
from rclpy.logging import get_logger
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rclpy.time import Time
from seating_planner.errors import InvalidInputError, SeatingPlannerError
from seating_planner.input.scenario import check_magnitude
from seating_planner.planner import Planner
from seating_planner.ros.params import (
    descriptor, goal_config, NODE_NAME, NodeConfig, PARAMETER_NAMES, PARAMETERS)
from seating_planner.ros.stop_signals import StopSignals
from seating_planner_interfaces.action import PlanVerifiedPushes
from seating_planner_interfaces.msg import FixelArray, SeatingPlan
from seating_planner_interfaces.srv import PlanSeating
from visualization_msgs.msg import MarkerArray

#: Keep last 1, reliable, volatile: only the newest pose matters.
POSE_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)
#: Keep last 1, reliable, transient local: the latched fixture and the latest result.
LATCHED_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)

#: Longest wait of the executor before it re-checks for a stop request and the context [s]
#: (bounds the exit delay).
SHUTDOWN_POLL = 0.25

#: How many distinct unexpected errors are remembered (to log each traceback once).
MAX_REMEMBERED_ERRORS = 100

#: Threads of the action's MultiThreadedExecutor (the topics and ``~/plan`` are on the
#: caller's): a verified goal's execution, the action's goal, cancel and result requests
#: (its own group), a preempting goal waiting for the one it replaces to stop, and a spare.
EXECUTOR_THREADS = 4

#: Longest wait of :meth:`SeatingPlannerNode.destroy_node` for the goals to end [s] (a goal
#: stops after its current batch of rollouts; a second SIGINT or SIGTERM also ends the wait).
GOAL_STOP_TIMEOUT = 30.0


class SeatingPlannerNode(Node):
    """
    The planning node (see the module docstring for its interface).

    Parameters
    ----------
    **kwargs
        Passed to :class:`rclpy.node.Node` (``context``, ``parameter_overrides``,
        ``start_parameter_services``, ``cli_args``, ...).

    Raises
    ------
    InvalidInputError
        The initial parameter values are invalid.

    """

    def __init__(self, **kwargs) -> None:
        """Declare the parameters, validate them and create the ROS interfaces."""
        super().__init__(NODE_NAME, **kwargs)
        for name, default, _, _, _ in PARAMETERS:
            self.declare_parameter(name, default, descriptor(name))
        self._config = NodeConfig.from_values(self._parameter_values())
        # The frictional stable seating set is not part of the interface: not computed.
        self._planner = Planner(logger=self.get_logger(), frictional_stability=False)
        self._pose: Optional[PoseStamped] = None
        self._pose_received: Optional[Time] = None
        self._fixels: Optional[FixelArray] = None
        self._dirty = False
        self._reported = set()
        self._reported_lock = threading.Lock()
        #: Number of topic-driven plans published on ``~/plan_result``.
        self.plan_count = 0
        #: The last ``SeatingPlan`` published.
        self.last_plan: Optional[SeatingPlan] = None
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.add_post_set_parameters_callback(self._after_set_parameters)
        self._result_pub = self.create_publisher(SeatingPlan, '~/plan_result', LATCHED_QOS)
        self._markers_pending = None
        self._marker_pub = self.create_publisher(
            MarkerArray, '~/markers', LATCHED_QOS,
            event_callbacks=PublisherEventCallbacks(matched=self._on_markers_matched))
        self._replan_guard = self.create_guard_condition(self._on_replan)
        self._pose_sub = self.create_subscription(
            PoseStamped, 'part_pose', self._on_pose, POSE_QOS)
        self._fixels_sub = self.create_subscription(
            FixelArray, 'fixels', self._on_fixels, LATCHED_QOS)
        self._service = self.create_service(PlanSeating, '~/plan', self._on_plan)
        # ~/plan_verified: its own planner (a Planner is not thread-safe; the one above serves
        # the topics and ~/plan), its goal and cancel callbacks in their own group.  rclpy runs
        # an execute callback as an executor task outside every callback group, so goals are
        # serialised by a lock: one verification runs at a time.
        self._verify_planner = Planner(logger=self.get_logger(), frictional_stability=False)
        self._verify_lock = threading.Lock()
        self._goal_lock = threading.Lock()
        self._current_goal = None
        #: Goals preempted by a newer one (their ids; cleared when they end).
        self._preempted = set()
        # The action lives on a helper node with a MultiThreadedExecutor of its own, spun in a
        # background thread: a goal runs for seconds and its cancel and preempting goals need
        # threads meanwhile, while this node (the topics, ~/plan) stays on the caller's
        # executor.  On one MultiThreadedExecutor the 100 Hz pose stream fell behind (214 plans
        # for 1000 poses, p99 97 ms, against 1000 and 12 ms single-threaded: doc/benchmarks.md).
        # The helper ignores the global ROS arguments (a node-name remap is this node's).
        self._action_stop = threading.Event()
        #: Set by destroy_node: a running goal stops after its batch, new goals are rejected.
        self._stopping = threading.Event()
        #: Goals accepted and not ended, and of those the ones whose execute callback runs
        #: (destroy_node waits for them; both under ``_goals_done``).
        self._goals_open = 0
        self._goals_running = 0
        self._goals_done = threading.Condition()
        self._destroyed = False
        self._destroy_lock = threading.Lock()
        self._action_node = Node(f'{self.get_name()}_verify', namespace=self.get_namespace(),
                                 context=self.context, use_global_arguments=False,
                                 start_parameter_services=False)
        self._action_server = ActionServer(
            self._action_node, PlanVerifiedPushes, self.resolve_service_name('~/plan_verified'),
            execute_callback=self._execute_goal, goal_callback=self._on_goal,
            handle_accepted_callback=self._on_goal_accepted, cancel_callback=self._on_cancel,
            callback_group=MutuallyExclusiveCallbackGroup())
        self._action_executor = MultiThreadedExecutor(num_threads=EXECUTOR_THREADS,
                                                      context=self.context)
        self._action_executor.add_node(self._action_node)
        self._action_thread = threading.Thread(
            target=spin, args=(self._action_executor, self.context, self._action_stop.is_set),
            name='plan_verified', daemon=True)
        self._action_thread.start()

    def destroy_node(self, give_up: Callable[[], bool] = lambda: False) -> None:
        """
        End the goals, then stop the action's executor and destroy both nodes.

        New goals are refused; a running goal stops after its current batch of
        rollouts and ends ABORTED.  The wait comes before the executor's
        shutdown: a goal still running then would finish on a destroyed executor
        (rclpy reports "exception was never retrieved").  It ends after
        :data:`GOAL_STOP_TIMEOUT`, when ``give_up()`` returns True (polled every
        :data:`SHUTDOWN_POLL` seconds; ``main``: a second signal), on
        KeyboardInterrupt (a second Ctrl-C where Python's default handler is in force),
        or when the action's executor has stopped (the context is gone) with no
        goal running.  A goal left open then keeps its server, which the process
        exit removes, or a later call once the goal has ended; a call after the
        nodes are destroyed does nothing, and concurrent calls run one at a time.
        """
        with self._destroy_lock:
            if not self._destroyed:
                self._destroy(give_up)

    def _destroy(self, give_up: Callable[[], bool]) -> None:
        deadline = time.monotonic() + GOAL_STOP_TIMEOUT
        try:
            with self._goals_done:
                self._stopping.set()
                if self._goals_running:
                    self.get_logger().info(
                        'shutting down: the running plan_verified goal stops after its '
                        'current batch of rollouts')
                while self._goals_open and (self._goals_running
                                            or self._action_thread.is_alive()):
                    left = deadline - time.monotonic()
                    if left <= 0 or give_up():
                        break
                    self._goals_done.wait(min(left, SHUTDOWN_POLL))
        except KeyboardInterrupt:  # a second Ctrl-C under Python's handler: stop waiting
            pass
        self._action_stop.set()
        self._action_thread.join()
        with self._goals_done:
            open_goals = self._goals_open
        if open_goals:
            self.get_logger().warning(
                f'{open_goals} plan_verified goal(s) still open at shutdown (running when the '
                'wait ended, or accepted and never started): the action server is left to the '
                'process exit, or to destroy_node once they have ended')
            return
        self._destroyed = True
        self._action_executor.shutdown()
        self._action_server.destroy()
        self._action_node.destroy_node()
        super().destroy_node()

    @property
    def config(self) -> NodeConfig:
        """Return the configuration in force."""
        return self._config

    # ------------------------------------------------------------------ parameters

    def _parameter_values(self) -> Dict[str, Any]:
        return {name: self.get_parameter(name).value for name in PARAMETER_NAMES}

    def _on_set_parameters(self, parameters) -> SetParametersResult:
        """Validate new values together with the others; refuse with the library's reason."""
        try:
            values = self._parameter_values()
            values.update({p.name: p.value for p in parameters if p.name in values})
            NodeConfig.from_values(values)
            return SetParametersResult(successful=True)
        except SeatingPlannerError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        except Exception as exc:
            self._unexpected('the parameter check', exc)
            return SetParametersResult(successful=False, reason=ma.error_message(exc))

    def _after_set_parameters(self, parameters) -> None:
        """Apply accepted values and replan the latest inputs."""
        try:
            self._config = NodeConfig.from_values(self._parameter_values())
            if self._pose is not None or self._fixels is not None:
                self._request_replan()
        except Exception as exc:
            self._unexpected('applying parameters', exc)

    # ---------------------------------------------------------------------- topics

    def _on_pose(self, msg: PoseStamped) -> None:
        try:
            self._pose = msg
            self._pose_received = self.get_clock().now()
            self._request_replan()
        except Exception as exc:
            self._unexpected('the part_pose callback', exc)

    def _on_fixels(self, msg: FixelArray) -> None:
        try:
            self._fixels = msg
            self._request_replan()
        except Exception as exc:
            self._unexpected('the fixels callback', exc)

    def _request_replan(self) -> None:
        self._dirty = True
        self._replan_guard.trigger()

    def _on_replan(self) -> None:
        """Plan the newest topic inputs once, publish the result and the markers."""
        if not self._dirty or not self.context.ok():
            return
        self._dirty = False
        try:
            config = self._config
            msg = SeatingPlan()
            result = None
            problem = self._check_topic_inputs()
            if problem is not None:
                start = time.perf_counter()
                ma.error_to_msg(*problem, msg)
                msg.planning_time = time.perf_counter() - start
            else:
                result = self._plan_into(msg, self._pose.pose, self._fixels.fixels)
            msg.header.frame_id = config.fixture_frame
            if self._pose is not None:
                msg.header.stamp = self._pose.header.stamp
            else:
                msg.header.stamp = self.get_clock().now().to_msg()
            self._result_pub.publish(msg)
            self.plan_count += 1
            self.last_plan = msg
            self._markers_pending = (result, config.fixture_frame, msg.header.stamp,
                                     msg.status, msg.message)
            if self._marker_pub.get_subscription_count() > 0:
                self._publish_markers()
        except Exception as exc:
            self._unexpected('replanning', exc)

    def _publish_markers(self) -> None:
        """Publish the markers of the newest topic-driven plan (built only when subscribed)."""
        pending, self._markers_pending = self._markers_pending, None
        if pending is not None:
            self._marker_pub.publish(ma.plan_markers(*pending))

    def _on_markers_matched(self, status) -> None:
        """Send a new ``~/markers`` subscriber (RViz) the markers skipped until now."""
        try:
            if status.current_count_change > 0 and self.context.ok():
                self._publish_markers()
        except Exception as exc:
            self._unexpected('publishing markers', exc)

    def _check_topic_inputs(self) -> Optional[Tuple[int, str]]:
        """Return ``(status, message)`` when the topic inputs cannot be planned, else None."""
        missing = [sub.topic_name for sub, value in ((self._pose_sub, self._pose),
                                                     (self._fixels_sub, self._fixels))
                   if value is None]
        if missing:
            return ma.STATUS_NO_INPUT, f'nothing received yet on {" and ".join(missing)}'
        frame = self._config.fixture_frame
        for sub, header in ((self._pose_sub, self._pose.header),
                            (self._fixels_sub, self._fixels.header)):
            if header.frame_id != frame:
                return (ma.STATUS_INVALID_INPUT,
                        f'{sub.topic_name}: header.frame_id {header.frame_id!r} differs from '
                        f'the fixture_frame parameter {frame!r}')
        max_age = self._config.max_input_age
        if max_age > 0.0:
            stamp = Time.from_msg(self._pose.header.stamp)
            if stamp.nanoseconds == 0:
                stamp = self._pose_received
            age = (self.get_clock().now() - stamp).nanoseconds * 1e-9
            if age > max_age:
                return (ma.STATUS_STALE_INPUT,
                        f'{self._pose_sub.topic_name}: the part pose is {age:.3f} s old '
                        f'(max_input_age {max_age:g} s)')
        return None

    # --------------------------------------------------------------------- service

    def _on_plan(self, request: PlanSeating.Request,
                 response: PlanSeating.Response) -> PlanSeating.Response:
        """Answer ``~/plan`` from the request's inputs or from the latest topics."""
        try:
            if request.use_request_inputs:
                self._plan_into(response, request.part_pose, request.fixels,
                                request.max_push_points)
                return response
            start = time.perf_counter()
            problem = self._check_topic_inputs()
            if problem is not None:
                ma.error_to_msg(*problem, response)
                response.planning_time = time.perf_counter() - start
                return response
            self._plan_into(response, self._pose.pose, self._fixels.fixels,
                            request.max_push_points)
            return response
        except Exception as exc:
            self._unexpected('the plan service', exc)
            response = PlanSeating.Response()
            ma.error_to_msg(ma.STATUS_INTERNAL_ERROR, f'internal error: {ma.error_message(exc)}',
                            response)
            return response

    # ---------------------------------------------------------------------- action

    def _on_goal(self, goal) -> GoalResponse:
        """Accept every goal but while shutting down (values are checked when it runs)."""
        with self._goals_done:
            if self._stopping.is_set():
                return GoalResponse.REJECT
            self._goals_open += 1
        return GoalResponse.ACCEPT

    def _on_goal_accepted(self, goal_handle) -> None:
        """Preempt the goal in progress, if any, and start the new one."""
        try:
            with self._goal_lock:
                old, self._current_goal = self._current_goal, goal_handle
                if old is not None and old.is_active:
                    self._preempted.add(bytes(old.goal_id.uuid))
            goal_handle.execute()
        except Exception as exc:
            self._goal_ended(running=False)
            self._unexpected('accepting a plan_verified goal', exc)

    def _on_cancel(self, goal_handle) -> CancelResponse:
        """Accept a cancel request: the verification stops after its current batch."""
        return CancelResponse.ACCEPT

    def _execute_goal(self, goal_handle) -> PlanVerifiedPushes.Result:
        """Run one verified plan (one at a time); end the goal; never raise."""
        with self._goals_done:
            self._goals_running += 1
        try:
            return self._execute_counted(goal_handle)
        finally:
            self._goal_ended(running=True)

    def _goal_ended(self, running: bool) -> None:
        with self._goals_done:
            self._goals_open -= 1
            if running:
                self._goals_running -= 1
            self._goals_done.notify_all()

    def _execute_counted(self, goal_handle) -> PlanVerifiedPushes.Result:
        key = bytes(goal_handle.goal_id.uuid)
        result = PlanVerifiedPushes.Result()
        ending = 'abort'
        try:
            with self._verify_lock:
                ending = self._run_goal(goal_handle, key, result)
        except Exception as exc:
            self._unexpected('the plan_verified action', exc)
            result = PlanVerifiedPushes.Result()
            ma.error_to_msg(ma.STATUS_INTERNAL_ERROR,
                            f'internal error: {ma.error_message(exc)}', result.plan)
        try:
            if goal_handle.is_active:
                {'succeed': goal_handle.succeed, 'cancel': goal_handle.canceled,
                 'abort': goal_handle.abort}[ending]()
        except Exception as exc:  # the context went away (shutdown): nobody is listening
            self._unexpected('ending a plan_verified goal', exc)
        with self._goal_lock:
            self._preempted.discard(key)
            if self._current_goal is goal_handle:
                self._current_goal = None
        return result

    def _run_goal(self, goal_handle, key: bytes, result) -> str:
        """Plan and verify a goal into ``result``; return how the goal ends."""
        start = time.perf_counter()
        goal = goal_handle.request

        def should_stop() -> bool:
            return (goal_handle.is_cancel_requested or key in self._preempted
                    or self._stopping.is_set() or not self.context.ok())

        def progress(report) -> None:
            self._publish_progress(goal_handle, report, start)

        plan = result.plan
        try:
            config = goal_config(self._parameter_values(), goal)
        except InvalidInputError as exc:
            ma.error_to_msg(ma.STATUS_INVALID_INPUT, ma.error_message(exc), plan)
            plan.planning_time = time.perf_counter() - start
            return 'abort'
        plan.header.frame_id = config.fixture_frame
        plan.header.stamp = self.get_clock().now().to_msg()
        if goal.use_request_inputs:
            pose_msg, fixel_msgs = goal.part_pose, goal.fixels
        else:
            pose, fixels = self._pose, self._fixels  # one snapshot of the newest inputs
            problem = self._check_topic_inputs()
            if problem is not None:
                ma.error_to_msg(*problem, plan)
                plan.planning_time = time.perf_counter() - start
                return 'abort'
            plan.header.stamp = pose.header.stamp
            pose_msg, fixel_msgs = pose.pose, fixels.fixels
        lib = self._plan_into(plan, pose_msg, fixel_msgs, config=config,
                              planner=self._verify_planner, progress=progress,
                              should_stop=should_stop)
        if lib is None:
            return 'abort'
        stopped = bool(lib.verification_cancelled)
        result.partial = stopped or bool(lib.time_budget_reached)
        if stopped and key in self._preempted:
            result.cancelled = True
            plan.message += '; preempted by a newer goal'
            return 'abort'
        if stopped and goal_handle.is_cancel_requested:
            result.cancelled = True
            plan.message += '; canceled by the client'
            return 'cancel'
        if stopped and (self._stopping.is_set() or not self.context.ok()):
            result.cancelled = True
            plan.message += '; stopped: the node is shutting down'
            return 'abort'
        if plan.status in (ma.STATUS_OK, ma.STATUS_NO_PUSH_REGION, ma.STATUS_NO_ROBUST_PUSH):
            return 'succeed'
        return 'abort'

    def _publish_progress(self, goal_handle, report, start: float):
        """Publish the library's progress report as the goal's feedback (returned); never raise."""
        try:
            feedback = ma.progress_to_feedback(report, PlanVerifiedPushes.Feedback())
            feedback.elapsed = time.perf_counter() - start
            goal_handle.publish_feedback(feedback)
            return feedback
        except Exception as exc:
            self._unexpected('publishing plan_verified feedback', exc)
            return None

    # -------------------------------------------------------------------- planning

    def _plan_into(self, msg, pose_msg, fixel_msgs, max_push_points: int = 0,
                   config: Optional[NodeConfig] = None, planner: Optional[Planner] = None,
                   progress: Optional[Callable] = None,
                   should_stop: Optional[Callable[[], bool]] = None):
        """
        Plan one pose and fixture and fill the result fields of ``msg``; never raise.

        Without ``planner`` the topics' and ``~/plan``'s planner makes a fast plan
        with the node's configuration; with it (the action's), ``config`` (a
        goal's) is planned with verification, reporting to ``progress`` and
        polling ``should_stop``.

        Returns
        -------
        seating_planner.planner.PlanResult or None
            None when the plan failed (``msg`` then carries the error status).

        """
        start = time.perf_counter()
        result = None
        try:
            config = self._config if config is None else config
            pose = ma.pose_from_msg(pose_msg, 'part_pose')
            check_magnitude(pose[:2], 'part_pose.position')
            fixels = ma.fixels_from_msgs(fixel_msgs, 'fixels', config.default_fixel_friction)
            if planner is None:
                result = self._planner.plan(config.scenario(pose, fixels, max_push_points))
            else:
                result = planner.plan(config.scenario(pose, fixels, verified=True),
                                      progress=progress, should_stop=should_stop)
            ma.plan_to_msg(result, msg)
        except SeatingPlannerError as exc:
            result = None
            status = ma.status_for_error(exc)
            if status == ma.STATUS_INTERNAL_ERROR:
                self.get_logger().warning(f'planning failed: {exc}')
            message = ma.error_message(exc)
            if status == ma.STATUS_DEGENERATE_FIXTURE and not exc.field:
                message = f'fixels: {message}'  # the fixture as a whole is at fault
            ma.error_to_msg(status, message, msg)
        except Exception as exc:
            result = None
            self._unexpected('planning', exc)
            ma.error_to_msg(ma.STATUS_INTERNAL_ERROR, f'internal error: {ma.error_message(exc)}',
                            msg)
        msg.planning_time = time.perf_counter() - start
        return result

    def _unexpected(self, where: str, exc: BaseException) -> None:
        """Log an unexpected exception: with its traceback the first time, briefly after that."""
        if not self.context.ok():  # shutting down: publishing fails, nothing to report
            self.get_logger().debug(f'during shutdown, in {where}: {ma.error_message(exc)}')
            return
        key = (where, type(exc).__name__, str(exc))
        with self._reported_lock:  # the action runs in a thread of its own
            seen = key in self._reported
            if not seen and len(self._reported) < MAX_REMEMBERED_ERRORS:
                self._reported.add(key)
        if seen:
            self.get_logger().debug(f'again in {where}: {ma.error_message(exc)}')
            return
        trace = ''.join(traceback.format_exception(type(exc), exc, exc.__traceback__))
        self.get_logger().error(
            f'unexpected error in {where} (answered with STATUS_INTERNAL_ERROR; the node '
            f'keeps serving; logged once):\n{trace}')


def spin(executor, context, stop: Callable[[], bool] = lambda: False) -> None:
    """
    Spin until ``stop()`` (``main``: a SIGINT or SIGTERM) or ``context`` is shut down.

    ``spin_once`` with a timeout rather than ``Executor.spin()``: the loop
    re-checks both at least every :data:`SHUTDOWN_POLL` seconds.  Nothing
    wakes the executor on a signal: Python runs the handler in the main
    thread once ``rcl_wait`` returns, at the latest after that timeout.  An
    rclpy error raised because the context went away during an iteration
    ends the loop too; with the context still valid it is re-raised.
    """
    while context.ok() and not stop():
        try:
            executor.spin_once(timeout_sec=SHUTDOWN_POLL)
        except ExternalShutdownException:
            return
        except Exception:
            if context.ok():
                raise
            return


def main(args=None) -> int:
    """
    Run the node until SIGINT or SIGTERM; return the exit code (0, or 2 on bad parameters).

    The signals are handled by :class:`StopSignals`, not by rclpy (see
    :mod:`seating_planner.ros.stop_signals`): the node is destroyed, and only
    then is the context shut down, all in this thread, which must be the main
    thread (Python's rule for signal handlers).  A second signal ends the wait
    for a running goal, but the process still exits after that goal's batch
    (Python joins the action executor's threads).  A signal while ``rcl_init``
    hangs is recorded, not acted upon.
    """
    node = None
    code = 0
    with StopSignals() as signals:
        rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
        executor = SingleThreadedExecutor()
        try:
            node = SeatingPlannerNode()
            executor.add_node(node)
            node.get_logger().info(
                f'ready: service {node.resolve_service_name("~/plan")}, action '
                f'{node.resolve_service_name("~/plan_verified")}, '
                f'fixture_frame {node.config.fixture_frame!r}')
            spin(executor, node.context, signals.stop_requested)
        except ExternalShutdownException:  # another part of the process shut the context down
            pass
        except (SeatingPlannerError, ParameterException) as exc:
            get_logger(NODE_NAME).fatal(f'invalid parameters: {exc}')
            code = 2
        finally:
            executor.shutdown()
            if node is not None:
                node.destroy_node(give_up=signals.hurried)
            rclpy.try_shutdown()
    return code


if __name__ == '__main__':
    raise SystemExit(main())
