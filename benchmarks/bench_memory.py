#!/usr/bin/env python3
"""
Memory benchmark: resident memory of the node after 1,000 calls and after ``--calls`` (a script).

The node runs as ``seating_planner_node`` in a subprocess (config/seating_planner.yaml,
its own ROS domain on localhost).  This process calls ``~/plan`` ``--calls`` times
(default 100,000), one call at a time, with request inputs (Example 2 at a pose that
differs on every call, the fixel friction alternating between 0.1 and 0.2), and
publishes a new ``part_pose`` every 10th call, so that the topic-driven replanning and
the ``~/plan_result`` and ``~/markers`` publishers run as well.  Every 1,000th answer
is checked against the library.  The node's VmRSS (``/proc/<pid>/status``) is read
after the first 1,000 calls and at every checkpoint; the figure is the growth from
1,000 calls to the end (target: below 10 MB after 10^5 calls).

Usage: ``.venv/bin/python benchmarks/bench_memory.py [--calls 100000] [--checkpoints 10]``
(10^5 calls take about half an hour here).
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

from geometry_msgs.msg import PoseStamped  # noqa: E402
import msg_adapters as ma  # noqa: E402
import rclpy  # noqa: E402
from rclpy.qos import QoSProfile  # noqa: E402
import ros_helpers as rh  # noqa: E402
from seating_planner_interfaces.srv import PlanSeating  # noqa: E402
import test_fuzz as fz  # noqa: E402

#: Calls after which the reference resident memory is read.
WARMUP = 1000


def status_kib(pid: int, key: str) -> int:
    """Return a ``/proc/<pid>/status`` entry in KiB (``VmRSS``, ``VmHWM``)."""
    with open(f'/proc/{pid}/status', encoding='ascii') as status:
        for line in status:
            if line.startswith(f'{key}:'):
                return int(line.split()[1])
    raise KeyError(key)


def inputs(i: int):
    """Return ``(pose, 7-number fixels)`` of call ``i`` (a new pose every call)."""
    x, y, theta = rh.example2_pose()
    pose = (x + 1e-5 * (i % 1009 - 504), y + 1e-5 * (i % 997 - 498), theta + 1e-5 * (i % 53))
    friction = 0.1 if i % 2 == 0 else 0.2
    return pose, tuple(f[:6] + (friction,) for f in fz.BASE_FIXELS)


def main(argv=None) -> int:
    """Run the benchmark and print the figures."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--calls', type=int, default=100_000)
    parser.add_argument('--checkpoints', type=int, default=10,
                        help='resident-memory readings after the first 1,000 calls')
    args = parser.parse_args(argv)
    assert args.calls > WARMUP, f'--calls must exceed {WARMUP}'
    domain = rh.isolate_domain()
    node_proc = rh.start_node(rh.PARAMS_FILE, domain, '-p', f'max_input_age:={rh.LARGE_AGE}',
                              '--log-level', 'warn')
    every = max((args.calls - WARMUP) // args.checkpoints, 1)
    readings, statuses, wrong, checked = [], {}, 0, 0
    try:
        with rh.ros_context(domain) as ctx:
            node = rclpy.create_node('memory_client', context=ctx,
                                     start_parameter_services=False)
            plan = node.create_client(PlanSeating, '/seating_planner/plan')
            fixels_pub = node.create_publisher(rh.FixelArray, 'fixels', rh.LATCHED_QOS)
            pose_pub = node.create_publisher(PoseStamped, 'part_pose', QoSProfile(depth=1))
            with rh.executor_with(ctx, node) as executor:
                rh.wait_for_service(executor, plan)
                rh.spin_until(executor, lambda: fixels_pub.get_subscription_count() > 0,
                              what='the node to subscribe')
                fixels_pub.publish(rh.fixel_array())
                start = time.perf_counter()
                for i in range(args.calls):
                    pose, fixels = inputs(i)
                    request = PlanSeating.Request(use_request_inputs=True,
                                                  fixels=fz.fixel_msgs(fixels))
                    ma.pose_to_msg(pose, request.part_pose)
                    if i % 10 == 0:
                        pose_pub.publish(rh.pose_stamped(pose, node.get_clock().now().to_msg()))
                    response = rh.call(executor, plan, request)
                    name = ma.status_name(response.status)
                    statuses[name] = statuses.get(name, 0) + 1
                    if i % 1000 == 0:
                        checked += 1
                        try:
                            fz.assert_same_answer(response, fz.library_answer(
                                fz.pose7(*pose), fixels))
                        except AssertionError:
                            wrong += 1
                    done = i + 1
                    if done == WARMUP or (done > WARMUP and (done - WARMUP) % every == 0) \
                            or done == args.calls:
                        readings.append((done, status_kib(node_proc.pid, 'VmRSS'),
                                         time.perf_counter() - start))
                        print(f'  {done:7d} calls: node VmRSS {readings[-1][1] / 1024:8.2f} MiB '
                              f'after {readings[-1][2]:7.1f} s', flush=True)
                peak = status_kib(node_proc.pid, 'VmHWM')
    finally:
        code = rh.terminate(node_proc)
    base = dict((n, r) for n, r, _ in readings)[WARMUP]
    final_calls, final, elapsed = readings[-1]
    growth = (final - base) / 1024
    print('seating_planner memory benchmark')
    print(f'  date     {datetime.datetime.now().astimezone().isoformat(timespec="seconds")}')
    print(f'  machine  {platform.platform()}, {platform.processor() or platform.machine()}, '
          f'{os.cpu_count()} CPUs, Python {platform.python_version()}')
    print(f'{final_calls} calls to ~/plan in {elapsed:.0f} s '
          f'({final_calls / elapsed:.1f} calls/s), a part_pose every 10 calls; statuses '
          f'{statuses}; {checked} answers checked against the library, {wrong} wrong')
    print(f'  node VmRSS after {WARMUP} calls {base / 1024:.2f} MiB, after {final_calls} calls '
          f'{final / 1024:.2f} MiB: growth {growth:+.2f} MiB (target < 10 MB); peak (VmHWM) '
          f'{peak / 1024:.2f} MiB')
    print(f'node exit code (SIGTERM) {code}')
    return 0 if growth < 10 * 1e6 / 2 ** 20 and not wrong and code == 0 else 1


if __name__ == '__main__':
    sys.exit(main())
