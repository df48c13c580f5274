"""
Verified-plan speed with the robot's tip: where the time goes.

For each shipped verified scenario (config/scenarios/verified/: a round tip, a real
cell's errors, 32 rollouts per push): the verified plan's wall time (median of
``--repeats`` runs), a replan with the part moved by 1 % of its size, and where the
time goes -- the share of the wall time spent inside MuJoCo's rollouts, the MuJoCo
steps per plan, the rollouts per screened candidate -- and how long a plan takes to
stop once it is asked to (``should_stop`` turns true 1 s into the plan); the status and
top push of the plan and of the replan.

Usage: ``.venv/bin/python benchmarks/bench_verified_plan.py [--repeats N] [--only NAME]``;
the baseline: the same command with ``PYTHONPATH`` a checkout of the baseline commit
(about 5 minutes per repeat on the 2-core machine).  Figures depend on the machine and
its load: the machine, date and load average are printed.
"""

import argparse
import datetime
from pathlib import Path
import platform
import re
import statistics
import subprocess
import time

from mujoco import rollout
import seating_planner
from seating_planner.input.scenario import load_scenario
from seating_planner.planner import Planner
import yaml

ROOT = Path(__file__).resolve().parents[1]
NAMES = ('rectangle_fixels', 'l_bracket', 'curved_bspline')
#: What a verified plan's message says it did.
COUNTS = re.compile(r'verified (\d+) of (\d+) candidate pushes with (\d+) MuJoCo rollouts')
#: The stop request of the cancel measurement comes this long into the plan [s].
CANCEL_AFTER = 1.0


class _Meter:
    """Time and steps spent inside ``mujoco.rollout.Rollout.rollout``."""

    def __init__(self) -> None:
        self.seconds = 0.0
        self.steps = 0
        self._original = rollout.Rollout.rollout
        meter = self

        def timed(pool, model, data, initial_state, *args, **kwargs):
            start = time.perf_counter()
            try:
                return meter._original(pool, model, data, initial_state, *args, **kwargs)
            finally:
                meter.seconds += time.perf_counter() - start
                meter.steps += int(kwargs.get('nstep', 0)) * len(initial_state)
        rollout.Rollout.rollout = timed

    def reset(self) -> None:
        self.seconds, self.steps = 0.0, 0


def _moved(path: Path, share: float):
    doc = yaml.safe_load(path.read_text(encoding='utf-8'))
    size = max(abs(v) for p in doc['part']['boundary']['points'] for v in p)
    doc['part']['pose'][0] += share * size
    from seating_planner.input.scenario import scenario_from_dict
    return scenario_from_dict(doc)


def _plan(meter: _Meter, scenario, should_stop=None):
    meter.reset()
    start = time.perf_counter()
    result = Planner().plan(scenario, should_stop=should_stop)
    return time.perf_counter() - start, result


def _commit() -> str:
    """Return the git commit of the seating_planner imported (the baseline is another)."""
    folder = Path(seating_planner.__file__).resolve().parent
    try:
        return subprocess.run(['git', '-C', str(folder), 'rev-parse', '--short', 'HEAD'],
                              capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return str(folder)


def _top(result) -> str:
    top = result.push_points[0]
    x, y = top.position
    return (f'{result.status} {top.source} ({x:.3f}, {y:.3f}) {top.success_rate:.2f} '
            f'({top.rollouts})')


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--repeats', type=int, default=1, help='cold plans per scenario')
    parser.add_argument('--only', default='', help='one scenario by name')
    args = parser.parse_args()
    with open('/proc/loadavg', encoding='ascii') as handle:
        load = ' '.join(handle.read().split()[:3])
    print(f'bench_verified_plan: {platform.node()} {platform.machine()}, '
          f'Python {platform.python_version()}, '
          f'{datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC, '
          f'load average {load}; seating_planner at {_commit()}')
    meter = _Meter()
    print(f'{"scenario":<18} {"plan p50 [s]":>12} {"replan [s]":>10} {"MuJoCo/wall":>11} '
          f'{"steps":>10} {"rollouts":>8} {"screened":>8} {"per cand":>8} '
          f'{"stop [s]":>8}  top push (rollouts); the replan\'s')
    for name in NAMES:
        if args.only and name != args.only:
            continue
        path = ROOT / 'config' / 'scenarios' / 'verified' / f'{name}.yaml'
        scenario = load_scenario(path)
        times, share, steps = [], [], 0
        for _ in range(max(1, args.repeats)):
            wall, result = _plan(meter, scenario)
            times.append(wall)
            share.append(meter.seconds / wall)
            steps = meter.steps
        found = COUNTS.search(result.message)
        screened, done = (int(found.group(1)), int(found.group(3))) if found else (0, 0)
        replan, moved = _plan(meter, _moved(path, 0.01))
        asked = []
        start = time.perf_counter()

        def stop() -> bool:
            if time.perf_counter() - start < CANCEL_AFTER:
                return False
            asked.append(asked[0] if asked else time.perf_counter())
            return True
        _plan(meter, scenario, should_stop=stop)
        latency = time.perf_counter() - asked[0] if asked else float('nan')
        print(f'{name:<18} {statistics.median(times):>12.1f} {replan:>10.1f} '
              f'{statistics.median(share):>11.2f} {steps:>10d} {done:>8d} {screened:>8d} '
              f'{(done / screened if screened else float("nan")):>8.1f} {latency:>8.2f}  '
              f'{_top(result)}; replan {_top(moved)}')


if __name__ == '__main__':
    main()
