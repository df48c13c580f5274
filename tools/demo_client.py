#!/usr/bin/env python3
"""
Demo client of the seating_planner node (``make demo``): plan the paper's Example 2 over ROS.

Publishes the fixture (``fixels``, transient local) and the part pose
(``part_pose``) of config/example2_fixture.yaml, waits for the node's service,
calls ``/seating_planner/plan`` with the same pose and fixels in the request,
prints the status, the seating set and the ranked push points, reports the
node's topic-driven ``plan_result`` for the published pose, and writes a
picture when :func:`seating_planner.plotting.plot_plan` is available (the
picture is drawn from the library's plan of the same input).  A fixel without
a friction (or with ``.nan``) gets ``default_fixel_friction`` from the params
file.  Then it asks the action ``/seating_planner/plan_verified`` for a verified
plan of the shipped rectangle fixture (config/scenarios/rectangle_fixels.yaml:
its pose and fixels in the goal; its part must be the node's), prints one
feedback line per progress report and the verified pushes (``--no-verified``
skips this).

Exit code 0 when the service answers STATUS_OK, and also for
STATUS_NO_PUSH_REGION (a complete plan: the seating sets are there, the
library found no boundary point that seats the part with one push, which is
the case for the Example 2 rectangle pushed by a frictionless finger), and the
verified goal SUCCEEDED; 1 otherwise; 3 when the node does not answer in time.
"""

import argparse
import math
from pathlib import Path
import sys
import time

from action_msgs.msg import GoalStatus
from geometry_msgs.msg import PoseStamped
import msg_adapters as ma
import numpy as np
import rclpy
from rclpy.action import ActionClient
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from seating_planner.dynamics.model import Fixel
from seating_planner.ros.params import DEFAULTS, NodeConfig, read_params_file
from seating_planner.scenario import load_scenario
from seating_planner_interfaces.action import PlanVerifiedPushes
from seating_planner_interfaces.msg import FixelArray, SeatingPlan
from seating_planner_interfaces.srv import PlanSeating
import yaml

ROOT = Path(__file__).resolve().parents[1]
LATCHED = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                     reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)


def load_parameters(path: Path) -> dict:
    """Return the node parameters of a params file (dotted names) over the node's defaults."""
    return {**DEFAULTS, **read_params_file(path)}


def load_fixture(path: Path, default_friction: float):
    """Return ``(frame_id, fixels, pose)`` of a fixture file."""
    data = yaml.safe_load(path.read_text(encoding='utf-8'))
    fixels = []
    for i, item in enumerate(data['fixels']):
        friction = item.get('friction', math.nan)
        if friction is None or math.isnan(float(friction)):
            friction = default_friction
        fixels.append(Fixel(position=item['position'], normal=item['normal'],
                            friction=friction, name=f'fixels[{i}]'))
    return str(data['frame_id']), tuple(fixels), tuple(float(v) for v in data['part_pose'])


def spin_until(executor, condition, timeout: float) -> bool:
    """Spin once at a time until ``condition()`` holds; return False after ``timeout`` s."""
    end = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > end:
            return False
        executor.spin_once(timeout_sec=0.05)
    return True


def print_plan(response) -> None:
    """Print the status, the seating sets, the least-effort impulse and the push points."""
    fields = ma.plan_from_msg(response)
    print(f'status: {ma.status_name(fields.status)}'
          + (f' ({fields.message})' if fields.message else '')
          + f'; planned in {fields.planning_time * 1e3:.2f} ms')
    np.set_printoptions(precision=4, suppress=True)
    for name, impulse_set in (('seating set', fields.seating_set),
                              ('stable seating set', fields.stable_seating_set)):
        if impulse_set.empty:
            print(f'{name}: empty')
            continue
        print(f'{name}: apex {impulse_set.apex} + cone of')
        for g in impulse_set.generators:
            print(f'    {g}')
    if fields.status in (ma.STATUS_OK, ma.STATUS_NO_PUSH_REGION):
        print(f'least-effort seating impulse (px, py, L): {fields.min_effort_impulse}')
    counts = {}
    for piece in fields.region:
        counts[piece.status] = counts.get(piece.status, 0) + 1
    if counts:
        print('push region pieces: ' + ', '.join(f'{k} {v}' for k, v in sorted(counts.items())))
    if not fields.push_points:
        print('push points: none')
        return
    print('push points, best first:')
    print('  #  position (x, y)     direction (x, y)   seg  tau    impulse [N s]     score')
    for rank, p in enumerate(fields.push_points, 1):
        high = 'inf' if math.isinf(p.max_impulse) else f'{p.max_impulse:.3f}'
        print(f'{rank:3d}  ({p.position[0]:7.3f}, {p.position[1]:7.3f})  '
              f'({p.direction[0]:6.3f}, {p.direction[1]:6.3f})  {p.segment:3d}  '
              f'{p.tau:.3f}  [{p.min_impulse:.3f}, {high}]  {p.score:.3f}')


GOAL_STATUS = {GoalStatus.STATUS_SUCCEEDED: 'SUCCEEDED', GoalStatus.STATUS_ABORTED: 'ABORTED',
               GoalStatus.STATUS_CANCELED: 'CANCELED'}


def print_feedback(feedback) -> None:
    """Print one progress line of a verified goal."""
    line = (f'  [{feedback.elapsed:6.2f} s] rollouts {feedback.rollouts_done:5d}/'
            f'{feedback.rollouts_total:<5d} candidates {feedback.candidates_checked}/'
            f'{feedback.candidates_total}')
    if feedback.has_best:
        best = feedback.best
        line += (f'; best so far: {best.source} push at ({best.position.x:.3f}, '
                 f'{best.position.y:.3f}) seats {best.success_rate:.0%}, 95 % lower bound '
                 f'{best.success_lower:.2f}')
    print(line, flush=True)


def print_verified(status: int, result) -> None:
    """Print how a verified goal ended and its verified pushes."""
    plan = result.plan
    print(f'goal {GOAL_STATUS.get(status, status)}: {ma.status_name(plan.status)}'
          + (' (partial)' if result.partial else '')
          + (' (cancelled)' if result.cancelled else '')
          + f'; {plan.planning_time:.2f} s')
    if plan.message:
        print(f'  {plan.message}')
    if not plan.push_points:
        return
    print('verified pushes, best first:')
    print('  #  source    position (x, y)     force (x, y) [N]   hold [s]  seats  lower  '
          'outcome')
    for rank, p in enumerate(ma.plan_from_msg(plan).push_points, 1):
        print(f'{rank:3d}  {p.source:8s}  ({p.position[0]:7.3f}, {p.position[1]:7.3f})  '
              f'({p.force[0]:7.3f}, {p.force[1]:7.3f})  {p.hold_time:8.3f}  '
              f'{p.success_rate:5.0%}  {p.success_lower:5.2f}  {p.outcome}')


def verified_goal(values: dict, path: Path) -> PlanVerifiedPushes.Goal:
    """
    Return the goal for the fixture scenario at ``path`` (its pose and fixels).

    Raises
    ------
    ValueError
        The scenario's part is not the part of the node's parameters.

    """
    scenario = load_scenario(path)
    part, config = scenario.problem.part, NodeConfig.from_values(values)
    if (part.mass, part.inertia, part.boundary.kind) != \
            (config.mass, config.inertia, config.boundary.kind) or \
            not np.array_equal(part.boundary.points, config.boundary.points):
        raise ValueError(f'the part of {path} is not the part of the node parameters')
    goal = PlanVerifiedPushes.Goal(use_request_inputs=True,
                                   fixels=[ma.fixel_to_msg(f) for f in scenario.fixels])
    ma.pose_to_msg(tuple(part.pose), goal.part_pose)
    return goal


def run_verified(node, executor, goal, timeout: float):
    """Send a verified goal, print its feedback; return ``(goal status, result)`` or None."""
    client = ActionClient(node, PlanVerifiedPushes, '/seating_planner/plan_verified')
    if not spin_until(executor, client.server_is_ready, timeout):
        print('the action /seating_planner/plan_verified is not served', file=sys.stderr)
        return None
    future = client.send_goal_async(goal, feedback_callback=lambda m: print_feedback(m.feedback))
    if not spin_until(executor, future.done, timeout) or not future.result().accepted:
        print('the verified goal was not accepted', file=sys.stderr)
        return None
    result = future.result().get_result_async()
    # the goal's own time budget (verify.time_budget) bounds it; this only stops a hang
    if not spin_until(executor, result.done, timeout + 3600.0):
        return None
    return result.result().status, result.result().result


def write_picture(path: Path, values: dict, fixels, pose) -> None:
    """Draw the library's plan of the same input, when the plotting module is there."""
    try:
        from seating_planner.plotting import plot_plan
    except ImportError as exc:
        print(f'picture skipped: seating_planner.plotting.plot_plan is not available ({exc})')
        return
    try:
        from seating_planner.planner import Planner
        config = NodeConfig.from_values(values)
        result = Planner().plan(config.scenario(pose, fixels))
        path.parent.mkdir(parents=True, exist_ok=True)
        print(f'picture: {plot_plan(result, path)}')
    except Exception as exc:  # the picture is optional: report and go on
        print(f'picture skipped: {type(exc).__name__}: {exc}')


def main(argv=None) -> int:
    """Run the demo; return the exit code."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--params', type=Path, default=ROOT / 'config' / 'seating_planner.yaml')
    parser.add_argument('--fixture', type=Path,
                        default=ROOT / 'config' / 'example2_fixture.yaml')
    parser.add_argument('--plot', type=Path, default=ROOT / 'build' / 'demo_example2.png')
    parser.add_argument('--timeout', type=float, default=30.0,
                        help='seconds to wait for the node [s]')
    parser.add_argument('--verified-scenario', type=Path,
                        default=ROOT / 'config' / 'scenarios' / 'rectangle_fixels.yaml',
                        help='fixture scenario of the verified plan (its part must be the '
                             "node's)")
    parser.add_argument('--no-verified', action='store_true',
                        help='skip the verified plan (action ~/plan_verified)')
    args, ros_args = parser.parse_known_args(argv)
    values = load_parameters(args.params)
    frame_id, fixels, pose = load_fixture(args.fixture, values['default_fixel_friction'])

    rclpy.init(args=[sys.argv[0], *ros_args])
    node = rclpy.create_node('seating_planner_demo_client', start_parameter_services=False)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        fixels_pub = node.create_publisher(FixelArray, 'fixels', LATCHED)
        pose_pub = node.create_publisher(PoseStamped, 'part_pose', 10)
        results = []
        node.create_subscription(SeatingPlan, '/seating_planner/plan_result', results.append,
                                 10)
        client = node.create_client(PlanSeating, '/seating_planner/plan')
        print(f'waiting for {client.srv_name} ...')
        if not spin_until(executor, lambda: (client.service_is_ready()
                                             and pose_pub.get_subscription_count() > 0),
                          args.timeout):
            print(f'no seating_planner node answered within {args.timeout:g} s', file=sys.stderr)
            return 3

        stamp = node.get_clock().now().to_msg()
        fixels_pub.publish(ma.fixel_array_to_msg(fixels, frame_id, stamp))
        pose_msg = PoseStamped()
        pose_msg.header.frame_id = frame_id
        pose_msg.header.stamp = node.get_clock().now().to_msg()
        ma.pose_to_msg(pose, pose_msg.pose)
        pose_pub.publish(pose_msg)
        print(f'published {len(fixels)} fixels and the part pose (x, y, theta) = {pose}')

        request = PlanSeating.Request(use_request_inputs=True,
                                      fixels=[ma.fixel_to_msg(f) for f in fixels])
        ma.pose_to_msg(pose, request.part_pose)
        future = client.call_async(request)
        if not spin_until(executor, future.done, args.timeout):
            print(f'{client.srv_name} did not answer within {args.timeout:g} s',
                  file=sys.stderr)
            return 3
        response = future.result()
        print_plan(response)

        if spin_until(executor, lambda: any(r.header.stamp == pose_msg.header.stamp
                                            for r in results), min(args.timeout, 5.0)):
            topic = [r for r in results if r.header.stamp == pose_msg.header.stamp][-1]
            print(f'topic-driven plan on /seating_planner/plan_result: '
                  f'{ma.status_name(topic.status)}')
        else:
            print('no plan_result for the published pose yet (topic path)')
        write_picture(args.plot, values, fixels, pose)
        if response.status == PlanSeating.Response.STATUS_NO_PUSH_REGION:
            print('note: no single push seats the part at this pose (STATUS_NO_PUSH_REGION); '
                  'the seating sets above are still valid')
        code = 0 if response.status in (PlanSeating.Response.STATUS_OK,
                                        PlanSeating.Response.STATUS_NO_PUSH_REGION) else 1
        if args.no_verified:
            return code
        print(f'\nverified plan of {args.verified_scenario.name} '
              f'(action /seating_planner/plan_verified):')
        goal = verified_goal(values, args.verified_scenario)
        outcome = run_verified(node, executor, goal, args.timeout)
        if outcome is None:
            return 3
        print_verified(*outcome)
        return code if outcome[0] == GoalStatus.STATUS_SUCCEEDED else 1
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    sys.exit(main())
