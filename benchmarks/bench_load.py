#!/usr/bin/env python3
"""
Load benchmark: 8 client processes call ``~/plan`` while poses stream at 200 Hz (a script).

The node runs as ``seating_planner_node`` in a subprocess (config/seating_planner.yaml)
in its own ROS domain (localhost only).  At the same time:

* ``--clients`` client processes (default 8) each make ``--calls`` calls (default 1000)
  back to back, one outstanding at a time, waiting with a ``spin_once`` loop.  The
  ``PlanSeating`` response carries no stamp, so the calls use request inputs
  (``use_request_inputs: true``): each client cycles through its own ``--distinct``
  inputs (Example 2 at different poses, with one of two fixtures), whose library
  plans it computes before the start, and checks every answer against them
  (status, message, sets, least-effort impulse, push points, region).  A call not
  answered within ``--timeout`` is counted as timed out (and dropped).
* this process publishes ``part_pose`` at ``--pose-rate`` Hz (default 200, every pose
  stamped with its publication time and slightly different) and switches ``fixels``
  between the two fixtures every ``--fixels-period`` seconds (default 1), and records
  every ``~/plan_result``.  A ``SeatingPlan`` carries the stamp of the pose it used;
  after the run each one is checked against the library's plan of that pose with the
  fixture that was on the topic when the pose was published (or, around a switch,
  the other one: the plan does not say which fixture it used).

Prints throughput, latency p50/p99/max, lost and timed-out calls, wrong answers, the
topic-driven plans and their check, with the machine and the date.

Usage: ``.venv/bin/python benchmarks/bench_load.py [--clients 8] [--calls 1000]
[--pose-rate 200] [--fixels-period 1] [--distinct 100] [--timeout 10]``.
"""

import argparse
import datetime
import json
import os
from pathlib import Path
import platform
import select
import subprocess
import sys
import time

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / 'test'))

from builtin_interfaces.msg import Time as TimeMsg  # noqa: E402
from geometry_msgs.msg import PoseStamped  # noqa: E402
import msg_adapters as ma  # noqa: E402
import numpy as np  # noqa: E402
import rclpy  # noqa: E402
from rclpy.qos import QoSProfile  # noqa: E402
import ros_helpers as rh  # noqa: E402
from seating_planner_interfaces.msg import SeatingPlan  # noqa: E402
from seating_planner_interfaces.srv import PlanSeating  # noqa: E402
import test_fuzz as fz  # noqa: E402

#: The two fixtures the topic alternates between: Example 2 with fixel friction 0.1 and 0.2.
FIXTURES = tuple(tuple(f[:6] + (mu,) for f in fz.BASE_FIXELS) for mu in (0.1, 0.2))


def client_input(index: int, k: int):
    """Return ``(pose (x, y, theta), fixture number)`` of input ``k`` of client ``index``."""
    x, y, theta = rh.example2_pose()
    return ((x + 1e-4 * ((k * 7 + index) % 41 - 20), y + 1e-4 * ((k * 3 + index) % 37 - 18),
             theta + 1e-4 * ((k + 5 * index) % 31 - 15)), k % 2)


def run_client(args) -> int:
    """Client process: precompute the references, wait for 'go', call, print a JSON line."""
    inputs = [client_input(args.index, k) for k in range(args.distinct)]
    references = [fz.library_answer(fz.pose7(*pose), FIXTURES[version])
                  for pose, version in inputs]
    requests = []
    for pose, version in inputs:
        request = PlanSeating.Request(use_request_inputs=True,
                                      fixels=fz.fixel_msgs(FIXTURES[version]))
        ma.pose_to_msg(pose, request.part_pose)
        requests.append(request)
    with rh.ros_context(args.domain) as ctx:
        node = rclpy.create_node(f'load_client_{args.index}', context=ctx,
                                 start_parameter_services=False)
        client = node.create_client(PlanSeating, '/seating_planner/plan')
        with rh.executor_with(ctx, node) as executor:
            rh.wait_for_service(executor, client)
            rh.call(executor, client, requests[0])  # matched both ways (ros2/rmw_fastrtps#392)
            print('ready', flush=True)
            sys.stdin.readline()
            latencies, statuses, wrong, timeouts, first_wrong = [], {}, 0, 0, ''
            start = time.time()
            for i in range(args.calls):
                k = i % args.distinct
                t0 = time.perf_counter()
                future = client.call_async(requests[k])
                while not future.done() and time.perf_counter() - t0 < args.timeout:
                    executor.spin_once(timeout_sec=0.05)
                if not future.done():
                    timeouts += 1
                    client.remove_pending_request(future)
                    continue
                latencies.append(time.perf_counter() - t0)
                response = future.result()
                name = ma.status_name(response.status)
                statuses[name] = statuses.get(name, 0) + 1
                try:
                    fz.assert_same_answer(response, references[k])
                except AssertionError as exc:
                    wrong += 1
                    first_wrong = first_wrong or f'call {i}: {exc}'[:800]
            end = time.time()
    print(json.dumps({'index': args.index, 'latencies': latencies, 'statuses': statuses,
                      'wrong': wrong, 'timeouts': timeouts, 'first_wrong': first_wrong,
                      'start': start, 'end': end}), flush=True)
    return 0


def check_topic_plans(plans, poses, switches) -> dict:
    """Check every recorded SeatingPlan against the library (see the module docstring)."""
    cache, counts, first_wrong = {}, {'active': 0, 'other': 0, 'wrong': 0, 'unknown': 0}, ''
    switch_times = np.array([t for t, _ in switches])
    for plan in plans:
        stamp = plan.header.stamp.sec * 1_000_000_000 + plan.header.stamp.nanosec
        if stamp not in poses:
            counts['unknown'] += 1
            continue
        pose = poses[stamp]
        active = switches[max(int(np.searchsorted(switch_times, stamp, side='right')) - 1, 0)][1]
        for label, version in (('active', active), ('other', 1 - active)):
            key = (stamp, version)
            if key not in cache:
                cache[key] = fz.library_answer(fz.pose7(*pose), FIXTURES[version])
            try:
                fz.assert_same_answer(plan, cache[key])
                counts[label] += 1
                break
            except AssertionError as exc:
                error = str(exc)
        else:
            counts['wrong'] += 1
            first_wrong = first_wrong or error[:800]
    counts['first_wrong'] = first_wrong
    return counts


def stream(executor, node, clients, args) -> dict:
    """Start the clients, stream poses and fixtures until they are done; record the plans."""
    fixels_pub = node.create_publisher(rh.FixelArray, 'fixels', rh.LATCHED_QOS)
    pose_pub = node.create_publisher(PoseStamped, 'part_pose', QoSProfile(depth=10))
    plans = []
    sub = node.create_subscription(SeatingPlan, '/seating_planner/plan_result', plans.append,
                                   QoSProfile(depth=1000))
    rh.spin_until(executor, lambda: (pose_pub.get_subscription_count() > 0
                                     and fixels_pub.get_subscription_count() > 0
                                     and sub.get_publisher_count() > 0), what='matching')
    poses, switches = {}, []

    def publish_fixture(version: int) -> None:
        switches.append((time.time_ns(), version))
        msg = rh.FixelArray(fixels=fz.fixel_msgs(FIXTURES[version]))
        msg.header.frame_id = 'fixture'
        fixels_pub.publish(msg)
    publish_fixture(0)
    for proc in clients:
        proc.stdin.write(b'go\n')
        proc.stdin.flush()
    results, pending = {}, {proc.stdout: proc for proc in clients}
    x, y, theta = rh.example2_pose()
    period = 1.0 / args.pose_rate
    start = time.perf_counter()
    next_switch = start + args.fixels_period
    i = 0
    while pending:
        rh.spin_until_time(executor, start + i * period)
        if time.perf_counter() >= next_switch:
            publish_fixture(1 - switches[-1][1])
            next_switch += args.fixels_period
        stamp_ns = time.time_ns()
        pose = (x + 1e-5 * (i % 201 - 100), y + 1e-5 * (i % 97 - 48), theta)
        poses[stamp_ns] = pose
        pose_pub.publish(rh.pose_stamped(pose, TimeMsg(sec=stamp_ns // 1_000_000_000,
                                                       nanosec=stamp_ns % 1_000_000_000)))
        i += 1
        ready, _, _ = select.select(list(pending), [], [], 0)
        for pipe in ready:
            line = pipe.readline()
            proc = pending.pop(pipe)
            results[proc.pid] = json.loads(line) if line else None
    wall = time.perf_counter() - start
    end = time.perf_counter() + 1.0
    while time.perf_counter() < end:
        executor.spin_once(timeout_sec=0.05)
    node.destroy_subscription(sub)
    return {'results': list(results.values()), 'plans': plans, 'poses': poses,
            'switches': switches, 'published': i, 'wall': wall}


def figures(values) -> str:
    """Return ``p50 / p99 / max`` in ms."""
    values = np.asarray(values)
    return (f'p50 {np.percentile(values, 50) * 1e3:8.2f} ms, p99 '
            f'{np.percentile(values, 99) * 1e3:8.2f} ms, max {np.max(values) * 1e3:8.2f} ms')


def main(argv=None) -> int:
    """Run the benchmark and print the figures."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--clients', type=int, default=8)
    parser.add_argument('--calls', type=int, default=1000, help='calls of each client')
    parser.add_argument('--pose-rate', type=float, default=200.0, help='[Hz]')
    parser.add_argument('--fixels-period', type=float, default=1.0, help='[s]')
    parser.add_argument('--distinct', type=int, default=100,
                        help='distinct inputs of each client (checked against the library)')
    parser.add_argument('--timeout', type=float, default=10.0, help='per call [s]')
    parser.add_argument('--role', default='main', help=argparse.SUPPRESS)
    parser.add_argument('--index', type=int, default=0, help=argparse.SUPPRESS)
    parser.add_argument('--domain', type=int, default=0, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.role == 'client':
        return run_client(args)
    domain = rh.isolate_domain()
    env = rh.domain_env(domain)
    node_proc = rh.start_node(rh.PARAMS_FILE, domain, '--log-level', 'warn')
    clients = [subprocess.Popen(
        [sys.executable, __file__, '--role', 'client', '--index', str(k), '--domain',
         str(domain), '--calls', str(args.calls), '--distinct', str(args.distinct),
         '--timeout', str(args.timeout)], cwd=ROOT, env=env, stdin=subprocess.PIPE,
        stdout=subprocess.PIPE) for k in range(args.clients)]
    try:
        for proc in clients:  # references computed, service found
            line = proc.stdout.readline()
            assert line == b'ready\n', line
        with rh.ros_context(domain) as ctx:
            node = rclpy.create_node('load_streamer', context=ctx,
                                     start_parameter_services=False)
            with rh.executor_with(ctx, node) as executor:
                run = stream(executor, node, clients, args)
        client_codes = [proc.wait(timeout=60) for proc in clients]
    finally:
        for proc in clients:
            if proc.poll() is None:
                proc.kill()
        node_code = rh.terminate(node_proc)
    topic = check_topic_plans(run['plans'], run['poses'], run['switches'])

    results = [r for r in run['results'] if r is not None]
    latencies = np.concatenate([r['latencies'] for r in results])
    answered = len(latencies)
    expected = args.clients * args.calls
    timeouts = sum(r['timeouts'] for r in results)
    wrong = sum(r['wrong'] for r in results)
    statuses = {}
    for r in results:
        for name, count in r['statuses'].items():
            statuses[name] = statuses.get(name, 0) + count
    span = max(r['end'] for r in results) - min(r['start'] for r in results)
    print('seating_planner load benchmark')
    print(f'  date     {datetime.datetime.now().astimezone().isoformat(timespec="seconds")}')
    print(f'  machine  {platform.platform()}, {platform.processor() or platform.machine()}, '
          f'{os.cpu_count()} CPUs, Python {platform.python_version()}')
    print(f'  rmw      {rclpy.get_rmw_implementation_identifier()}, node SingleThreadedExecutor '
          f'in its own process, domain {domain} (localhost)')
    print(f'{args.clients} client processes x {args.calls} calls (request inputs, '
          f'{args.distinct} distinct each, one outstanding call per client), poses at '
          f'{args.pose_rate:g} Hz, fixels switched every {args.fixels_period:g} s:')
    print(f'  answered {answered} of {expected}; timed out (> {args.timeout:g} s) {timeouts}; '
          f'lost {expected - answered - timeouts}; wrong answers {wrong}; statuses {statuses}')
    if wrong:
        print(f'  first wrong answer: {next(r["first_wrong"] for r in results if r["wrong"])}')
    print(f'  throughput {answered / span:.1f} calls/s over {span:.1f} s')
    print(f'  latency    {figures(latencies)}')
    per_client = ', '.join(f'{np.percentile(r["latencies"], 50) * 1e3:.1f}' for r in results)
    print(f'  p50 per client [ms]: {per_client}')
    rate = run['published'] / run['wall']
    print(f'topics: {run["published"]} poses ({rate:.1f} Hz achieved), '
          f'{len(run["switches"])} fixture messages, {len(run["plans"])} plans on '
          f'~/plan_result')
    print(f'  plans equal to the library plan of their pose: {topic["active"]} with the '
          f'fixture on the topic at the pose time, {topic["other"]} with the other one '
          f'(a switch in between); wrong {topic["wrong"]}; unknown stamps {topic["unknown"]}')
    if topic['wrong']:
        print(f'  first wrong plan: {topic["first_wrong"]}')
    print(f'exit codes: node (SIGTERM) {node_code}, clients {sorted(set(client_codes))}')
    return 0 if not wrong and not timeouts and answered == expected and not topic['wrong'] \
        else 1


if __name__ == '__main__':
    sys.exit(main())
