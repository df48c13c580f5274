#!/usr/bin/env python3
"""
Benchmark of the seating_planner node over ROS 2, cross-process (a script, not a timed test).

1. Service round trips, interleaved, from this process: ``std_srvs/Trigger``
   served by a minimal rclpy node in its own process (same RMW, same
   SingleThreadedExecutor as the planner node) as the baseline, and
   ``/seating_planner/plan`` for the paper's Example 2 with a new part pose on
   every call, in two series: a pose walking by 1e-5 m/rad per call (a pose
   estimate jittering around a part at rest: the planner re-certifies the
   previous push-region subdivision in one batch) and a pose jumping by
   centimetres every call (the subdivision runs from scratch every time),
   cycling through three offsets, and a third series jumping by offsets drawn
   anew for every call (seeded: nothing pose-dependent repeats).
   Answers are awaited with an ``executor.spin_once`` loop (not
   ``spin_until_future_complete``).  p50 and p99 of each.  Each plan round also
   sends the same request to the canned answer, and the ratio of the p50s is
   printed (targets: 2 walking, 2.5 jumping).
2. Pose-to-``~/plan_result`` latency under a 100 Hz ``part_pose`` stream:
   receipt time of each plan minus the stamp of the pose it was computed from
   (the plan's header stamp), p50/p99/max, and the backlog (how many poses
   the plan is behind the newest one published) in the first and last second.
   Meanwhile a subprocess that only sleeps 1 ms at a time counts its late
   wake-ups: the stalls of the machine itself (on the development VM, 20 to
   70 ms several times in 10 s), which bound what any latency tail can show.

Usage: ``.venv/bin/python benchmarks/bench_ros.py [--calls 1000] [--stream-seconds 10]
[--scenario config/scenarios/curved_bspline.yaml]``.  By default the node runs on
config/seating_planner.yaml with the Example 2 fixture of config/example2_fixture.yaml;
``--scenario`` plans a fixel scenario file instead (its part as node parameters, its
fixels and pose in the requests and on the topics).  The node and the Trigger
server run in their own ROS domain (localhost only).
"""

import argparse
import datetime
import os
from pathlib import Path
import platform
import subprocess
import sys
import tempfile
import time
from typing import Optional

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / 'test'))

from builtin_interfaces.msg import Time as TimeMsg  # noqa: E402
from geometry_msgs.msg import PoseStamped  # noqa: E402
import msg_adapters as ma  # noqa: E402
import numpy as np  # noqa: E402
import rclpy  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.qos import QoSProfile  # noqa: E402
import ros_helpers as rh  # noqa: E402
from seating_planner_interfaces.msg import SeatingPlan  # noqa: E402
from seating_planner_interfaces.srv import PlanSeating  # noqa: E402
from std_srvs.srv import Trigger  # noqa: E402
import yaml  # noqa: E402


def serve_trigger(params_file: Path, scenario: Optional[Path]) -> int:
    """
    Serve the baselines until SIGINT/SIGTERM, from a minimal node of their own.

    ``/bench_trigger`` (std_srvs/Trigger) is the empty call.
    ``/bench_canned_plan`` (PlanSeating) answers every request with one
    response computed at start-up by the library for the benchmark's input:
    the cost of carrying a plan's request and response through rclpy and the
    middleware, with no planning.
    """
    from rclpy.signals import SignalHandlerOptions
    from seating_planner.planner import Planner
    from seating_planner.ros.node import spin
    from seating_planner.ros.params import DEFAULTS, NodeConfig
    from seating_planner.ros.stop_signals import StopSignals
    if scenario is not None:
        use_scenario(scenario, params_file.parent)
    config = NodeConfig.from_values({**DEFAULTS, **rh.yaml_parameters(params_file)})
    fixels = ma.fixels_from_msgs(INPUT['fixels'], 'fixels', config.default_fixel_friction)
    canned = PlanSeating.Response()
    ma.plan_to_msg(Planner().plan(config.scenario(INPUT['pose'], fixels)), canned)
    with StopSignals() as signals:  # as the node's main: no rclpy handlers, no race at exit
        rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
        node = rclpy.create_node('bench_trigger_server')

        def answer(request, response):
            response.success = True
            return response
        node.create_service(Trigger, '/bench_trigger', answer)
        node.create_service(PlanSeating, '/bench_canned_plan', lambda request, response: canned)
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        try:
            spin(executor, node.context, signals.stop_requested)  # the node's own loop
        finally:
            executor.shutdown()
            node.destroy_node()
            rclpy.try_shutdown()
    return 0


def timed_call(executor, client, request) -> tuple:
    """Return ``(round trip [s], response)``, waiting with a spin_once loop."""
    start = time.perf_counter()
    future = client.call_async(request)
    while not future.done():
        executor.spin_once(timeout_sec=1.0)
    return time.perf_counter() - start, future.result()


#: The planned input: fixel messages and the base pose (Example 2 unless --scenario).
INPUT = {'fixels': rh.example2_fixels(), 'pose': rh.example2_pose(), 'name': 'Example 2'}


def use_scenario(path: Path, tmp: Path) -> Path:
    """Plan the fixel scenario at ``path``: write its node params file, set INPUT."""
    from seating_planner.scenario import load_scenario
    scenario = load_scenario(path)
    part = scenario.problem.part
    params = {
        'part': {'mass': part.mass, 'inertia': part.inertia,
                 'boundary': {'kind': part.boundary.kind,
                              'points': [float(v) for v in part.boundary.points.ravel()]}},
        'time_step': float(scenario.problem.time_step),
        'pusher': {'friction': float(scenario.pusher.friction)},
        'push_region': {'resolution': float(scenario.push_region.resolution),
                        'max_push_points': int(scenario.push_region.max_push_points),
                        'require_stability': bool(scenario.push_region.require_stability)},
    }
    out = tmp / 'bench_params.yaml'
    out.write_text(yaml.safe_dump({'seating_planner': {'ros__parameters': params}}),
                   encoding='utf-8')
    INPUT.update(fixels=[ma.fixel_to_msg(f) for f in scenario.fixels],
                 pose=tuple(float(v) for v in part.pose), name=scenario.name)
    return out


#: Offsets of the "jumping" poses from the base pose: consecutive requests differ by
#: centimetres and radians/10, so the planner cannot reuse the previous subdivision
#: (for Example 2: each of them has another push-region partition).
JUMPS = ((0.0, 0.0, 0.0), (0.03, 0.02, -0.04), (-0.02, 0.1, 0.03))
#: Offsets within the ranges of JUMPS, drawn anew for every call of the fresh jumping series
#: (seeded): the three of JUMPS repeat, and the ranking's memo of pose-free candidates
#: (keyed by the push region's partition) then hits on every call.
FRESH_JUMPS = np.random.default_rng(12).uniform(np.min(JUMPS, axis=0), np.max(JUMPS, axis=0),
                                                (4096, 3))


def plan_request(i: int, jump=False) -> PlanSeating.Request:
    """
    Return a request with a pose that differs on every call.

    By default the pose walks by 1e-5 (m, rad) per call, like a pose estimate
    jittering around a part at rest; with ``jump`` it also cycles through
    :data:`JUMPS` (a warm start of the push region never applies), with
    ``jump='fresh'`` it jumps by :data:`FRESH_JUMPS` (nothing pose-dependent repeats).
    """
    x, y, theta = INPUT['pose']
    if jump:
        dx, dy, dt = FRESH_JUMPS[i % len(FRESH_JUMPS)] if jump == 'fresh' else \
            JUMPS[i % len(JUMPS)]
        x, y, theta = x + dx, y + dy, theta + dt
    pose = (x + 1e-5 * (i % 201 - 100), y + 1e-5 * (i % 97 - 48), theta + 1e-5 * (i % 53 - 26))
    request = PlanSeating.Request(use_request_inputs=True, fixels=INPUT['fixels'])
    ma.pose_to_msg(pose, request.part_pose)
    return request


def bench_services(executor, node, calls: int, warmup: int = 50, jump: bool = False,
                   service: str = '/seating_planner/plan',
                   reference: Optional[str] = None) -> dict:
    """
    Interleave Trigger and plan calls; return the round trips and planning times.

    Each round is an empty call and a plan whose pose differs from the one
    before (:func:`plan_request`: a 1e-5 walk, or with ``jump`` a pose that
    also jumps by centimetres every call, so the push region is never
    warm-started), sent to ``service``; with ``reference`` (the canned answer)
    each round also sends the same request there, so that the plan and the
    transport floor are measured under the same load.
    """
    trigger = node.create_client(Trigger, '/bench_trigger')
    plan = node.create_client(PlanSeating, service)
    rh.wait_for_service(executor, trigger)
    rh.wait_for_service(executor, plan)
    # One answered call each first (resent if its answer is lost to the discovery race
    # of ros2/rmw_fastrtps#392): once answered, the endpoints are matched both ways.
    rh.call(executor, trigger, Trigger.Request())
    rh.call(executor, plan, plan_request(0, jump))
    canned = None
    if reference is not None:
        canned = node.create_client(PlanSeating, reference)
        rh.wait_for_service(executor, canned)
        rh.call(executor, canned, plan_request(0, jump))
    empty, planned, planning, statuses, push_points, floor = [], [], [], set(), [], []
    for i in range(warmup + calls):
        t_empty, _ = timed_call(executor, trigger, Trigger.Request())
        request = plan_request(i, jump)
        if canned is not None:
            t_floor, _ = timed_call(executor, canned, request)
        t_plan, response = timed_call(executor, plan, request)
        if i >= warmup:
            if canned is not None:
                floor.append(t_floor)
            empty.append(t_empty)
            planned.append(t_plan)
            planning.append(response.planning_time)
            statuses.add(ma.status_name(response.status))
            push_points.append(len(response.push_points))
    node.destroy_client(trigger)
    node.destroy_client(plan)
    if canned is not None:
        node.destroy_client(canned)
    return {'empty': np.array(empty), 'plan': np.array(planned), 'canned': np.array(floor),
            'planning_time': np.array(planning), 'statuses': sorted(statuses),
            'push_points': int(np.median(push_points)),
            'region_pieces': len(response.region_status)}


def bench_stream(executor, node, seconds: float, rate: float = 100.0) -> dict:
    """Publish poses at ``rate`` Hz for ``seconds``; measure pose-to-plan_result latency."""
    fixels_pub = node.create_publisher(rh.FixelArray, 'fixels', rh.LATCHED_QOS)
    pose_pub = node.create_publisher(PoseStamped, 'part_pose', QoSProfile(depth=10))
    published = {}  # stamp (ns) -> index
    latest = [-1]
    received = []  # (index of the pose, latency [s], backlog [poses], receipt time)

    def on_plan(msg: SeatingPlan) -> None:
        now = time.time_ns()
        stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        if stamp in published:
            index = published[stamp]
            received.append((index, (now - stamp) * 1e-9, latest[0] - index, now))
    sub = node.create_subscription(SeatingPlan, '/seating_planner/plan_result', on_plan,
                                   QoSProfile(depth=100))
    rh.spin_until(executor, lambda: (pose_pub.get_subscription_count() > 0
                                     and sub.get_publisher_count() > 0), what='matching')
    fixels_pub.publish(rh.fixel_array(fixels=ma.fixels_from_msgs(INPUT['fixels'])))
    period = 1.0 / rate
    count = int(seconds * rate)
    x, y, theta = INPUT['pose']
    start = time.perf_counter()
    for i in range(count):
        rh.spin_until_time(executor, start + i * period)
        stamp_ns = time.time_ns()
        stamp = TimeMsg(sec=stamp_ns // 1_000_000_000, nanosec=stamp_ns % 1_000_000_000)
        msg = rh.pose_stamped((x + 1e-5 * (i % 201 - 100), y, theta), stamp)
        published[stamp_ns] = i
        latest[0] = i
        pose_pub.publish(msg)
    end = time.perf_counter() + 2.0
    while time.perf_counter() < end and (not received or received[-1][0] < count - 1):
        executor.spin_once(timeout_sec=0.05)
    wall = time.perf_counter() - start
    node.destroy_subscription(sub)
    return {'received': received, 'published': count, 'wall': wall}


def stall_probe(seconds: float) -> int:
    """
    Print the scheduling stalls this process sees while it sleeps (run as a subprocess).

    The loop sleeps 1 ms at a time (it needs almost no CPU) and records every
    wake-up later than 5 ms after the previous one: stalls that any process
    on the machine suffers (virtual CPU not scheduled, host contention),
    whatever the node does.  Prints ``ready`` once started, then one line
    ``stalls N20 N10 MAX_MS``.
    """
    print('ready', flush=True)
    gaps = []
    end = time.perf_counter() + seconds
    last = time.perf_counter()
    while last < end:
        time.sleep(0.001)
        now = time.perf_counter()
        if now - last > 0.005:
            gaps.append(now - last)
        last = now
    gaps = np.array(gaps)
    print(f'stalls {int(np.sum(gaps > 0.020))} {int(np.sum(gaps > 0.010))} '
          f'{1e3 * float(np.max(gaps, initial=0.0)):.1f}', flush=True)
    return 0


def wake_penalty(params_file: Path, plans: int = 300, pause: float = 0.003) -> tuple:
    """
    Return the median in-process plan time [s] back to back, after sleeping and after spinning.

    The node's walking plan (its configuration, the message adapters, one warm
    :class:`~seating_planner.planner.Planner`), in this process without ROS:
    back to back; after ``pause`` s of sleep before each plan, as the node idles
    between requests; and after ``pause`` s of a busy-wait (the same gap with the
    CPU kept awake).  On the development VM a plan after the sleep took 1.06 to
    1.9 times as long as back to back, from one run to the next (doc/benchmarks.md):
    these figures say how much of the node's planning time this process sees too.
    Returns ``(back to back, after sleep, after busy-wait, pause)``.
    """
    from seating_planner.planner import Planner
    from seating_planner.ros.params import DEFAULTS, NodeConfig
    config = NodeConfig.from_values({**DEFAULTS, **rh.yaml_parameters(params_file)})
    planner = Planner(frictional_stability=False)

    def spin(seconds: float) -> None:
        end = time.perf_counter() + seconds
        while time.perf_counter() < end:
            pass
    gaps = (None, time.sleep, spin)
    medians = {gap: [] for gap in gaps}
    for gap in gaps * 2:
        times = []
        for i in range(plans):
            request = plan_request(i)
            if gap is not None:
                gap(pause)
            start = time.perf_counter()
            pose = ma.pose_from_msg(request.part_pose, 'part_pose')
            fixels = ma.fixels_from_msgs(request.fixels, 'fixels',
                                         config.default_fixel_friction)
            ma.plan_to_msg(planner.plan(config.scenario(pose, fixels)),
                           PlanSeating.Response())
            times.append(time.perf_counter() - start)
        medians[gap].append(float(np.median(times[plans // 10:])))
    return tuple(min(medians[gap]) for gap in gaps) + (pause,)


def figures(values: np.ndarray) -> str:
    """Return ``p50 / p99 / max`` in ms."""
    return (f'p50 {np.percentile(values, 50) * 1e3:7.3f} ms, '
            f'p99 {np.percentile(values, 99) * 1e3:7.3f} ms, max {np.max(values) * 1e3:7.3f} ms')


def main(argv=None) -> int:
    """Run the benchmark and print the figures."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--calls', type=int, default=1000, help='calls of each service')
    parser.add_argument('--stream-seconds', type=float, default=10.0)
    parser.add_argument('--scenario', type=Path, help='a fixel scenario YAML to plan instead')
    parser.add_argument('--serve-trigger', action='store_true', help=argparse.SUPPRESS)
    parser.add_argument('--stall-probe', type=float, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.stall_probe:
        return stall_probe(args.stall_probe)
    tmp = Path(tempfile.mkdtemp(prefix='bench_ros_'))
    params_file = rh.PARAMS_FILE if args.scenario is None else use_scenario(args.scenario, tmp)
    if args.serve_trigger:
        return serve_trigger(params_file, args.scenario)

    domain = rh.isolate_domain()
    env = rh.domain_env(domain)
    node_proc = rh.start_node(params_file, domain, '--log-level', 'warn')
    trigger_proc = subprocess.Popen(
        [sys.executable, __file__, '--serve-trigger']
        + ([] if args.scenario is None else ['--scenario', str(args.scenario)]), cwd=ROOT,
        env=env)
    try:
        with rh.ros_context(domain) as ctx:
            node = rclpy.create_node('bench_client', context=ctx, start_parameter_services=False)
            with rh.executor_with(ctx, node) as executor:
                canned = bench_services(executor, node, args.calls,
                                        service='/bench_canned_plan')
                services = bench_services(executor, node, args.calls,
                                          reference='/bench_canned_plan')
                jumping = bench_services(executor, node, args.calls, jump=True,
                                         reference='/bench_canned_plan')
                fresh = bench_services(executor, node, args.calls, jump='fresh',
                                       reference='/bench_canned_plan')
                probe = subprocess.Popen(
                    [sys.executable, __file__, '--stall-probe', str(args.stream_seconds)],
                    stdout=subprocess.PIPE, text=True)
                # Its start (an interpreter and this script's imports, most of a second of
                # CPU) once competed with the first 40 poses of the stream: every backlog
                # of those runs was there.  The stream starts when the probe is ready.
                probe.stdout.readline()
                stream = bench_stream(executor, node, args.stream_seconds)
                stalls = probe.communicate(timeout=60)[0].split()
        wake = wake_penalty(params_file)
    finally:
        codes = [rh.terminate(proc) for proc in (node_proc, trigger_proc)]

    print('seating_planner ROS benchmark')
    print(f'  date     {datetime.datetime.now().astimezone().isoformat(timespec="seconds")}')
    print(f'  machine  {platform.platform()}, {platform.processor() or platform.machine()}, '
          f'{os.cpu_count()} CPUs, Python {platform.python_version()}')
    print(f'  rmw      {rclpy.get_rmw_implementation_identifier()}, client on a '
          f'SingleThreadedExecutor, node (topics, ~/plan) on a SingleThreadedExecutor, '
          f'canned answer and Trigger on one of their own, cross-process, '
          f'domain {domain} (localhost)')
    for label, series in (('canned answer (no planning: the transport floor)', canned),
                          ('walking pose (1e-5 per call)', services),
                          ('jumping pose (no warm start)', jumping),
                          ('jumping pose, fresh (no pose repeats)', fresh)):
        empty, planned = series['empty'], series['plan']
        print(f'service round trips, {len(planned)} calls each, interleaved, spin_once loop, '
              f'{label}:')
        print(f'  std_srvs/Trigger (empty)   {figures(empty)}')
        name = 'canned PlanSeating' if series is canned else f'~/plan ({INPUT["name"]})'
        print(f'  {name}'.ljust(29) + figures(planned))
        if series is not canned:
            print(f'    of which planning        {figures(series["planning_time"])}')
        ratio = np.percentile(planned, 50) / np.percentile(empty, 50)
        print(f'  p50 / empty p50 = {ratio:.2f}; statuses '
              f'{series["statuses"]}; push points per answer {series["push_points"]}; '
              f'region pieces {series["region_pieces"]}')
        if series is not canned:
            target = 2.0 if series is services else 2.5
            print(f'  canned PlanSeating, same rounds {figures(series["canned"])}')
            ratio = np.percentile(planned, 50) / np.percentile(series['canned'], 50)
            print(f'  p50 / canned p50 of the same rounds = {ratio:.2f} (target <= {target:g})')
    received = stream['received']
    latency = np.array([r[1] for r in received])
    backlog = np.array([r[2] for r in received])
    times = np.array([r[3] for r in received])
    print(f'pose stream at 100 Hz for {args.stream_seconds:g} s: {stream["published"]} poses, '
          f'{len(received)} plans on ~/plan_result')
    if len(received):
        half = times <= times[0] + (times[-1] - times[0]) / 2
        print(f'  pose -> plan_result latency  {figures(latency)} (target p99 < 20 ms)')
        for label, part in (('first half', half), ('second half', ~half)):
            print(f'  {label:11s}: latency p99 {np.percentile(latency[part], 99) * 1e3:7.3f} ms; '
                  f'backlog [poses behind the newest] mean {backlog[part].mean():.2f}, '
                  f'max {backlog[part].max()}')
        print(f'  last plan on pose {received[-1][0]} of {stream["published"] - 1}')
        behind = [r[0] for r in received if r[2] > 0]
        print(f'  plans behind the newest pose: {len(behind)}, on poses {behind[:20]}')
    if len(stalls) == 4:
        print(f'  meanwhile a process sleeping 1 ms at a time woke up late {stalls[2]} times by '
              f'more than 10 ms, {stalls[1]} of them by more than 20 ms (longest '
              f'{stalls[3]} ms): stalls of the machine, not of the node')
    back, idle, busy, pause = wake
    print(f'the walking plan in this process, no ROS: back to back {back * 1e3:.3f} ms, after '
          f'{pause * 1e3:g} ms of sleep {idle * 1e3:.3f} ms (x{idle / back:.2f}), after '
          f'{pause * 1e3:g} ms of busy-wait {busy * 1e3:.3f} ms (x{busy / back:.2f})')
    print(f'subprocess exit codes (SIGTERM): node {codes[0]}, trigger server {codes[1]}')
    print_table(canned, (services, jumping, fresh), stream, wake)
    return 0


def print_table(canned: dict, plans: tuple, stream: dict, wake: tuple) -> None:
    """Print the figures as the README's table (markdown): p50s, ratios, targets."""
    def ms(values) -> str:
        return f'{np.percentile(values, 50) * 1e3:.2f} ms'
    print()
    print('| p50 of one run | round trip | planning inside the node | '
          '÷ canned of the same rounds | target |')
    print('|---|---|---|---|---|')
    print(f'| `std_srvs/Trigger` (empty call) | {ms(canned["empty"])} | – | – | |')
    print(f'| canned `PlanSeating` answer (transport floor) | {ms(canned["plan"])} | – | 1 | |')
    for label, series, target in zip(('walking pose', 'jumping pose',
                                      'jumping pose, fresh'), plans, (2.0, 2.5, 2.5)):
        ratio = np.percentile(series['plan'], 50) / np.percentile(series['canned'], 50)
        verdict = 'met' if ratio <= target else 'not met'
        print(f'| `~/plan`, {INPUT["name"]}, {label} | {ms(series["plan"])} | '
              f'{ms(series["planning_time"])} | {ratio:.2f} | ≤ {target:g}: {verdict} |')
    received = stream['received']
    if received:
        backlog = np.array([r[2] for r in received])
        latency = np.array([r[1] for r in received])
        print(f'| pose → `~/plan_result`, 100 Hz | {ms(latency)} (p99 '
              f'{np.percentile(latency, 99) * 1e3:.1f} ms) | {len(received)} plans of '
              f'{stream["published"]} poses | backlog mean {backlog.mean():.2f}, max '
              f'{backlog.max()} | backlog 0 |')
    back, idle, busy, pause = wake
    print(f'| the walking plan in-process, no ROS: back to back / after {pause * 1e3:g} ms of '
          f'sleep / of busy-wait | – | {back * 1e3:.2f} / {idle * 1e3:.2f} / {busy * 1e3:.2f} ms '
          f'| ×{idle / back:.2f} / ×{busy / back:.2f} | |')


if __name__ == '__main__':
    sys.exit(main())
