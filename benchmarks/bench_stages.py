#!/usr/bin/env python3
"""
Per-stage time of the node's ``~/plan`` path, in this process, without ROS (a script).

The same steps as the node's service callback for the Example 2 request of
``benchmarks/bench_ros.py`` (its configuration, the message adapters, one warm
:class:`~seating_planner.planner.Planner` without the frictional stable set),
back to back: the request's messages to library values and the scenario, the
planner's own stage timings (``PlanResult.timings``: limits, model and sets;
the least-effort QP; the target cone and push region; the ranking), and the
answer's messages.  Three series of poses:

* walking: the pose moves by 1e-5 m/rad per call (the push region re-certifies
  the previous subdivision);
* jumping: ``bench_ros.py``'s series, cycling through three offsets of
  centimetres (the subdivision runs from scratch, but the ranking's memo of
  pose-free candidates sees only three partitions);
* jumping, fresh: ``bench_ros.py``'s offsets of the same size drawn anew for
  every call (seeded), so that nothing pose-dependent repeats.

Medians per stage of ``--plans`` plans after a warm-up, the lower of
``--rounds`` rounds; prints the machine, the date and a markdown table.

Usage: ``.venv/bin/python benchmarks/bench_stages.py [--plans 500] [--rounds 2]``.
"""

import argparse
import datetime
import os
from pathlib import Path
import platform
import sys
import time

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / 'benchmarks'))

import bench_ros as br  # noqa: E402  (also puts the repository on sys.path)
import msg_adapters as ma  # noqa: E402
import numpy as np  # noqa: E402
import ros_helpers as rh  # noqa: E402
from seating_planner.planner import Planner  # noqa: E402
from seating_planner.ros.params import DEFAULTS, NodeConfig  # noqa: E402
from seating_planner_interfaces.srv import PlanSeating  # noqa: E402

STAGES = ('messages in', 'limits, model, sets', 'least-effort QP',
          'target cone, push region', 'ranking', 'messages out', 'total')
PLANNER_STAGES = {'seating_set': 'limits, model, sets', 'min_effort': 'least-effort QP',
                  'push_region': 'target cone, push region', 'ranking': 'ranking'}


def request(i: int, series: str) -> PlanSeating.Request:
    """Return the request of call ``i`` of a series (:func:`bench_ros.plan_request`)."""
    return br.plan_request(i, jump={'walking': False, 'jumping': True,
                                    'jumping, fresh': 'fresh'}[series])


def run(series: str, plans: int, warmup: int, config: NodeConfig) -> dict:
    """Return the per-stage times [s] of ``plans`` plans of a series (after ``warmup``)."""
    requests = [request(i, series) for i in range(plans + warmup)]
    planner = Planner(frictional_stability=False)
    times = {stage: [] for stage in STAGES}
    for i, req in enumerate(requests):
        start = time.perf_counter()
        pose = ma.pose_from_msg(req.part_pose, 'part_pose')
        fixels = ma.fixels_from_msgs(req.fixels, 'fixels', config.default_fixel_friction)
        scenario = config.scenario(pose, fixels)
        t_in = time.perf_counter()
        result = planner.plan(scenario)
        t_plan = time.perf_counter()
        ma.plan_to_msg(result, PlanSeating.Response())
        end = time.perf_counter()
        if i < warmup:
            continue
        times['messages in'].append(t_in - start)
        for key, stage in PLANNER_STAGES.items():
            times[stage].append(result.timings[key])
        times['messages out'].append(end - t_plan)
        times['total'].append(end - start)
    return {stage: float(np.median(values)) for stage, values in times.items()}


def main(argv=None) -> int:
    """Print the per-stage table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--plans', type=int, default=500, help='plans of each series')
    parser.add_argument('--rounds', type=int, default=2, help='rounds (the lower median)')
    args = parser.parse_args(argv)
    config = NodeConfig.from_values({**DEFAULTS, **rh.yaml_parameters(rh.PARAMS_FILE)})
    series = ('walking', 'jumping', 'jumping, fresh')
    best = {name: None for name in series}
    for _ in range(args.rounds):
        for name in series:
            got = run(name, args.plans, 100, config)
            best[name] = got if best[name] is None else \
                {stage: min(best[name][stage], got[stage]) for stage in STAGES}
    now = datetime.datetime.now(datetime.timezone.utc).strftime('%Y-%m-%d %H:%M')
    print(f'# stages of ~/plan in-process, {now} UTC, {platform.machine()} '
          f'{os.cpu_count()} cores, Python '
          f'{platform.python_version()}, numpy {np.__version__}, load '
          f'{os.getloadavg()[0]:.2f}; medians of {args.plans} plans, lower of '
          f'{args.rounds} rounds')
    print('\n| stage | ' + ' | '.join(series) + ' |')
    print('|---' * (len(series) + 1) + '|')
    for stage in STAGES:
        cells = [f'{best[name][stage] * 1e3:.3f} ms' for name in series]
        print(f'| {stage} | ' + ' | '.join(cells) + ' |')
    print('\n(the stages are medians each: they need not add up to the median total)')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
