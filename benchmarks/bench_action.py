#!/usr/bin/env python3
"""
Benchmark: ``~/plan`` latency while a verified goal runs on ``~/plan_verified`` (a script).

The node runs as its console script (config/seating_planner.yaml, its own ROS
domain, localhost only).  This process calls ``/seating_planner/plan`` for the
paper's Example 2 with a pose walking by 1e-5 per call (as
benchmarks/bench_ros.py does) in three series: idle, while a verified goal of
the rectangle fixture runs (400 rollouts per candidate, far more than the
series lasts; calls answered after the goal ended are not counted), and idle
again.  Then the goal is canceled.  Prints p50 / p99 of the round trips, the
ratio of the running p50 to the idle p50 (target <= 2), and the rollouts the
goal did meanwhile.

Usage: ``.venv/bin/python benchmarks/bench_action.py [--calls 300]``.
"""

import argparse
import datetime
import os
from pathlib import Path
import platform
import sys
import time

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / 'test'))
sys.path.insert(0, str(ROOT / 'benchmarks'))

from action_msgs.msg import GoalStatus  # noqa: E402
from bench_ros import figures, plan_request, timed_call  # noqa: E402
import msg_adapters as ma  # noqa: E402
import numpy as np  # noqa: E402
import rclpy  # noqa: E402
from rclpy.action import ActionClient  # noqa: E402
import ros_helpers as rh  # noqa: E402
from seating_planner.scenario import load_scenario  # noqa: E402
from seating_planner_interfaces.action import PlanVerifiedPushes  # noqa: E402
from seating_planner_interfaces.srv import PlanSeating  # noqa: E402

SCENARIO = ROOT / 'config' / 'scenarios' / 'rectangle_fixels.yaml'


def verified_goal() -> PlanVerifiedPushes.Goal:
    """Return a long verified goal of the rectangle fixture (its pose and fixels)."""
    scenario = load_scenario(SCENARIO)
    goal = PlanVerifiedPushes.Goal(use_request_inputs=True, rollouts=400, candidates=10,
                                   time_budget=3600.0,
                                   fixels=[ma.fixel_to_msg(f) for f in scenario.fixels])
    ma.pose_to_msg(tuple(scenario.problem.part.pose), goal.part_pose)
    return goal


def series(executor, client, calls: int, start: int, running=None) -> np.ndarray:
    """Return the round trips of ``calls`` plan calls (while ``running()`` holds, if given)."""
    times = []
    for i in range(start, start + calls):
        elapsed, response = timed_call(executor, client, plan_request(i))
        if running is not None and not running():
            break
        assert response.status in (ma.STATUS_OK, ma.STATUS_NO_PUSH_REGION), response.message
        times.append(elapsed)
    return np.array(times)


def main(argv=None) -> int:
    """Run the benchmark and print the figures."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--calls', type=int, default=300, help='calls per series')
    parser.add_argument('--warmup', type=int, default=30)
    args = parser.parse_args(argv)
    domain = rh.isolate_domain()
    node_proc = rh.start_node(rh.PARAMS_FILE, domain, '--log-level', 'warn')
    feedback = []
    try:
        with rh.ros_context(domain) as ctx:
            node = rclpy.create_node('bench_action_client', context=ctx,
                                     start_parameter_services=False)
            with rh.executor_with(ctx, node) as executor:
                plan = node.create_client(PlanSeating, '/seating_planner/plan')
                action = ActionClient(node, PlanVerifiedPushes, '/seating_planner/plan_verified')
                rh.wait_for_service(executor, plan)
                rh.spin_until(executor, action.server_is_ready, what='the action server')
                rh.call(executor, plan, plan_request(0))
                series(executor, plan, args.warmup, 0)
                idle = series(executor, plan, args.calls, args.warmup)
                sent = action.send_goal_async(
                    verified_goal(), feedback_callback=lambda m: feedback.append(
                        (time.perf_counter(), m.feedback.rollouts_done)))
                rh.spin_until(executor, sent.done, what='the goal to be accepted')
                handle = sent.result()
                result = handle.get_result_async()
                rh.spin_until(executor, lambda: feedback, what='the first feedback')
                first = feedback[-1]
                busy = series(executor, plan, args.calls, args.warmup + args.calls,
                              running=lambda: not result.done())
                last = feedback[-1]
                still_running = not result.done()
                cancel = handle.cancel_goal_async()
                rh.spin_until(executor, result.done, what='the canceled goal')
                status = result.result().status
                after = series(executor, plan, args.calls, args.warmup + 2 * args.calls)
    finally:
        code = rh.terminate(node_proc)

    print('seating_planner ~/plan latency while a verified goal runs')
    print(f'  date     {datetime.datetime.now().astimezone().isoformat(timespec="seconds")}')
    print(f'  machine  {platform.platform()}, {platform.processor() or platform.machine()}, '
          f'{os.cpu_count()} CPUs, Python {platform.python_version()}, load average '
          f'{" ".join(f"{v:.2f}" for v in os.getloadavg())} (at the end)')
    print(f'  rmw      {rclpy.get_rmw_implementation_identifier()}, node on a '
          f'MultiThreadedExecutor, cross-process, domain {domain} (localhost)')
    print(f'~/plan round trips (Example 2, walking pose), {args.calls} calls per series:')
    print(f'  idle, before          {figures(idle)}')
    print(f'  verified goal running {figures(busy)} ({len(busy)} calls answered while it ran)')
    print(f'  idle, after           {figures(after)}')
    idle_p50 = np.percentile(np.concatenate([idle, after]), 50)
    ratio = np.percentile(busy, 50) / idle_p50 if len(busy) else float('nan')
    print(f'  running p50 / idle p50 = {ratio:.2f} (target <= 2)')
    rate = (last[1] - first[1]) / (last[0] - first[0]) if last[0] > first[0] else float('nan')
    print(f'  the goal meanwhile: {last[1] - first[1]} rollouts in {last[0] - first[0]:.1f} s '
          f'({rate:.0f} per s); still running at the end of the series: {still_running}; '
          f'canceled: {cancel.done() and status == GoalStatus.STATUS_CANCELED}')
    print(f'node exit code (SIGTERM): {code}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
