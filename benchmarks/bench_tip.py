"""
Robot-tip benchmark: seat rates of the top verified push per scenario, tip and uncertainty.

For each shipped scenario (config/scenarios/verified/), each uncertainty (``small``:
verified_small's, pose +-0.003 x size and +-0.003 rad, fixel friction +-20 %;
``real``: pose +-1 % of the size and +-0.02 rad, fixel and pusher friction +-30 %) and
each tip (``applied_force``, the earlier model of a force fixed to the part; ``round``;
``flat``), the verified plan is made and timed; its top push's claimed rate is shown
beside the rate of 64 fresh rollouts (seed 99) with the same tip.  The applied-force
plan's top push is also run with the round tip and the plate: what a robot's tip does
with the push the earlier model chose.

Usage: ``.venv/bin/python benchmarks/bench_tip.py [--quick]`` (``--quick``: the real
uncertainty only).  Figures depend on the machine and its load: the machine, date and
load average are printed.
"""

import argparse
from dataclasses import replace
import datetime
import os
from pathlib import Path
import platform
import time

from seating_planner.execution.tip import TipConfig
from seating_planner.execution.verification import verify_pushes
from seating_planner.execution.verified_plan import push_spec, scenario_tip
from seating_planner.planner import Planner
from seating_planner.scenario import load_scenario, PusherConfig, VerifyConfig

ROOT = Path(__file__).resolve().parents[1]
NAMES = ('rectangle_fixels', 'curved_bspline', 'l_bracket')
TIPS = ('applied_force', 'round', 'flat')


def _scenario(name: str, tip: str, uncertainty: str):
    scenario = load_scenario(ROOT / 'config' / 'scenarios' / 'verified' / f'{name}.yaml')
    size = float(scenario.problem.part.boundary.scale)
    v = scenario.verify
    if uncertainty == 'small':
        v = VerifyConfig(rollouts=v.rollouts, pose_uncertainty=(0.003 * size, 0.003 * size,
                                                                0.003),
                         friction_uncertainty=0.2, candidates=v.candidates, seed=v.seed)
    pusher = PusherConfig(friction=scenario.pusher.friction, tip=TipConfig(tip))
    return replace(scenario, pusher=pusher, verify=v)


def _fresh_rate(scenario, push, rollouts: int = 64, seed: int = 99) -> float:
    """Return the seat rate of ``push`` on fresh draws, with the scenario's tip."""
    part, v = scenario.problem.part, scenario.verify
    tol = scenario.execution.seat_tolerance * float(part.boundary.scale)
    run = verify_pushes(part, scenario.fixels, [push_spec(scenario, push)], rollouts,
                        v.pose_uncertainty, v.friction_uncertainty, scenario.execution.mode,
                        tol, keep=1, seed=seed, tip=scenario_tip(scenario),
                        pusher_friction=scenario.pusher.friction,
                        pusher_uncertainty=v.pusher_friction_uncertainty)
    stats = run.trials[0].stats
    return stats.seated / stats.n


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--quick', action='store_true', help='the real uncertainty only')
    args = parser.parse_args()
    load = os.getloadavg()
    now = datetime.datetime.now(datetime.timezone.utc).strftime('%Y-%m-%d %H:%M')
    print(f'bench_tip: {platform.node()} {platform.machine()} {os.cpu_count()} cores, '
          f'Python {platform.python_version()}, {now} UTC, '
          f'load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}')
    print(f'{"scenario":<17} {"errors":<6} {"tip":<13} {"plan [s]":>8} {"status":<15} '
          f'{"claimed":>7} {"fresh 64":>8} {"as round":>8} {"as flat":>8}  top push')
    for uncertainty in ('real',) if args.quick else ('small', 'real'):
        for name in NAMES:
            for tip in TIPS:
                scenario = _scenario(name, tip, uncertainty)
                start = time.perf_counter()
                result = Planner().plan(scenario)
                elapsed = time.perf_counter() - start
                top = result.push_points[0]
                fresh = _fresh_rate(scenario, top)
                other = ''
                if tip == 'applied_force':   # the earlier model's push, done by a tip
                    rates = [_fresh_rate(_scenario(name, t, uncertainty), top)
                             for t in ('round', 'flat')]
                    other = f'{rates[0]:>8.2f} {rates[1]:>8.2f}'
                else:
                    other = f'{"":>8} {"":>8}'
                print(f'{name:<17} {uncertainty:<6} {tip:<13} {elapsed:>8.1f} '
                      f'{result.status:<15} {top.success_rate:>7.2f} {fresh:>8.2f} {other}  '
                      f'{top.source} ({top.position[0]:.3f}, {top.position[1]:.3f}) along '
                      f'({top.direction[0]:.3f}, {top.direction[1]:.3f})', flush=True)


if __name__ == '__main__':
    main()
