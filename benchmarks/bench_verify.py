"""
Verification benchmark: MuJoCo rollouts of held pushes under uncertainty.

1. Verified plan time per shipped scenario for 10 candidates x 32 rollouts (the
   planner's ten ranked one-step pushes, no screening; the best four are then
   confirmed on 32 fresh draws), and how the verification time grows with the
   number of candidates and of rollouts.
2. Seat rates under uncertainty: today's top one-step push against the top verified
   push (config/scenarios/verified_small/: a force applied to the part), each rolled
   out 64 times on fresh draws.  The robot's tip: benchmarks/bench_tip.py.

Usage: ``.venv/bin/python benchmarks/bench_verify.py [--quick]``.  Figures depend on
the machine and its load: the machine, date and load average are printed.
"""

import argparse
import datetime
import os
from pathlib import Path
import platform
import time

import numpy as np
from seating_planner.execution.verification import verify_pushes
from seating_planner.execution.verified_plan import push_spec
from seating_planner.planner import Planner
from seating_planner.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
NAMES = ('rectangle_fixels', 'curved_bspline', 'l_bracket')


def _scenario(name):
    return load_scenario(ROOT / 'config' / 'scenarios' / 'verified_small' / f'{name}.yaml')


def _specs(scenario, points):
    return [push_spec(scenario, p) for p in points]


def _verify(scenario, specs, rollouts, seed=0):
    part, v = scenario.problem.part, scenario.verify
    tol = scenario.execution.seat_tolerance * part.boundary.scale
    start = time.perf_counter()
    run = verify_pushes(part, scenario.fixels, specs, rollouts, v.pose_uncertainty,
                        v.friction_uncertainty, scenario.execution.mode, tol,
                        keep=len(specs), seed=seed)
    return time.perf_counter() - start, run


def timing_table(quick: bool) -> None:
    print("\n1. Verification of the planner's ranked pushes (hold, no screening)")
    print(f'{"scenario":<18} {"cands":>5} {"N":>4} {"rollouts":>8} {"verify [s]":>10} '
          f'{"rollouts/s":>10} {"plan total [s]":>14}')
    grid = [(10, 32)] if quick else [(10, 32), (5, 32), (10, 16), (10, 64)]
    for name in NAMES:
        scenario = _scenario(name)
        start = time.perf_counter()
        plain = Planner().plan(load_scenario(ROOT / 'config' / 'scenarios' / f'{name}.yaml'))
        t_plan = time.perf_counter() - start
        for count, rollouts in grid:
            specs = _specs(scenario, plain.push_points[:count])
            elapsed, run = _verify(scenario, specs, rollouts)
            print(f'{name:<18} {len(specs):>5} {rollouts:>4} {run.rollouts_done:>8} '
                  f'{elapsed:>10.2f} {run.rollouts_done / elapsed:>10.0f} '
                  f'{t_plan + elapsed:>14.2f}')


def full_plans() -> None:
    print('\n2. Full verified plans (config/scenarios/verified: whole-boundary candidates, '
          'screening, refinement, 10 x 32, confirmation)')
    print(f'{"scenario":<18} {"rollouts of listed pushes":>25} {"plan [s]":>9} '
          f'{"verify [s]":>10}  status')
    for name in NAMES:
        scenario = _scenario(name)
        start = time.perf_counter()
        result = Planner().plan(scenario)
        total = time.perf_counter() - start
        n_roll = sum(p.rollouts for p in result.push_points)
        print(f'{name:<18} {n_roll:>25} {total:>9.2f} '
              f'{result.timings.get("verification", float("nan")):>10.2f}  {result.status}')
        print(f'  {result.message}')
        yield name, scenario, result


def seat_rates(plans) -> None:
    print("\n3. Seat rates under uncertainty, 64 fresh rollouts each (seed 99): today's "
          'top one-step push vs the top verified push')
    print(f'{"scenario":<18} {"today top":>10} {"verified top":>13} {"claimed":>8} '
          f'{"source":>8}  verified push (fixture frame)')
    for name, scenario, result in plans:
        plain = Planner().plan(load_scenario(ROOT / 'config' / 'scenarios' / f'{name}.yaml'))
        today = push_spec(scenario, plain.push_points[0])
        top = result.push_points[0]
        _, run = _verify(scenario, [today, push_spec(scenario, top)], 64, seed=99)
        rates = [t.stats.seated / t.stats.n for t in run.trials[:2]]
        print(f'{name:<18} {rates[0]:>10.2f} {rates[1]:>13.2f} {top.success_rate:>8.2f} '
              f'{top.source:>8}  at ({top.position[0]:.3f}, {top.position[1]:.3f}) along '
              f'({top.direction[0]:.3f}, {top.direction[1]:.3f}), '
              f'{np.linalg.norm(top.force):.3g} N for {top.hold_time:.2f} s')


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--quick', action='store_true', help='10 x 32 only')
    args = parser.parse_args()
    load = os.getloadavg()
    now = datetime.datetime.now(datetime.timezone.utc).strftime('%Y-%m-%d %H:%M')
    print(f'bench_verify: {platform.node()} {platform.machine()} {os.cpu_count()} cores, '
          f'Python {platform.python_version()}, {now} UTC, '
          f'load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}')
    timing_table(args.quick)
    seat_rates(list(full_plans()))


if __name__ == '__main__':
    main()
