"""
Sweep of the oracle check of test/test_oracles.py over many random fixtures.

Every fixture is planned (``scenario_from_dict``, ``Planner.plan``) and its
seating set, stable seating set and frictional stable seating set are
compared on sampled impulses with the independent construction of
test/independent.py (samples within 1e-6 relative of a face excluded).
Two populations: the test's mixed one (bodies and points, friction up to 5,
rest and moving, sticking contacts), and the issue's (three fixels, one
friction coefficient from [0, 1] for all).  Prints how many fixtures were
tried, how many were in force closure, degenerate (by the independent
criterion), too close to call, planned ``ok``, and the agreement rate, with
the machine and the date.  Run with ``.venv/bin/python
benchmarks/study_oracles.py [--fixtures 1000] [--samples 48] [--seed 0]``.
"""

import argparse
from collections import Counter
import datetime
import os
from pathlib import Path
import platform
import sys
import time

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / 'test'))

import test_oracles as to  # noqa: E402


def machine() -> str:
    """Return a one-line description of the machine."""
    return (f'{platform.platform()}, {platform.processor() or platform.machine()}, '
            f'{os.cpu_count()} CPUs, Python {platform.python_version()}')


def sweep(name: str, make, count: int, samples: int, seed: int) -> Counter:
    """Check ``count`` fixtures from ``make(rng)``; print and return the figures."""
    rng = np.random.default_rng(seed)
    figures = Counter()
    failures = []
    start = time.perf_counter()
    for k in range(count):
        data = make(rng)
        try:
            to.check_fixture(data, rng, figures, samples=samples)
        except AssertionError as exc:
            figures['failed'] += 1
            failures.append((k, str(exc).splitlines()[0], data))
    elapsed = time.perf_counter() - start
    rate = figures['agreed'] / max(figures['compared'], 1)
    print(f'{name}: {figures["fixtures"]} fixtures tried in {elapsed:.0f} s; '
          f'{figures["ok"]} planned ok, {figures["force_closure"]} of them in force closure, '
          f'{figures["seating_whole_space"]} with the whole space as seating set, '
          f'{figures["sticking"]} with a sticking contact, {figures["point"]} point parts; '
          f'{figures["degenerate"]} degenerate (library and independent criterion agree), '
          f'{figures["gray"]} too close to call; {figures["failed"]} failed')
    print(f'  agreement {figures["agreed"]} of {figures["compared"]} compared samples '
          f'({rate:.4%}); excluded near a face: '
          + ', '.join(f'{w} {figures[w + "_excluded"]}'
                      for w in ('seating', 'stable', 'frictional'))
          + '; members / non-members: '
          + ', '.join(f'{w} {figures[w + "_in"]} / {figures[w + "_out"]}'
                      for w in ('seating', 'stable', 'frictional')), flush=True)
    for k, message, data in failures[:5]:
        print(f'  FAILED fixture {k}: {message}\n    {data}')
    return figures


def main(argv=None) -> int:
    """Run both sweeps; return 1 when a fixture failed."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--fixtures', type=int, default=1000, help='fixtures per population')
    parser.add_argument('--samples', type=int, default=to.SAMPLES,
                        help='impulses sampled per fixture')
    parser.add_argument('--seed', type=int, default=0)
    args = parser.parse_args(argv)
    print('seating_planner oracle sweep (test/independent.py against the library)')
    print(f'  date     {datetime.datetime.now().astimezone().isoformat(timespec="seconds")}')
    print(f'  machine  {machine()} (shared: times measured under load)')
    print(f'  {args.fixtures} fixtures per population, {args.samples} impulses each, '
          f'seed {args.seed}', flush=True)
    mixed = sweep('mixed (friction 0-5, bodies and points)',
                  lambda rng: to.random_fixture(rng, 5.0), args.fixtures, args.samples,
                  args.seed)
    issue = sweep('three fixels, one friction from [0, 1]', to.three_fixels_one_friction,
                  args.fixtures,
                  args.samples, args.seed + 1)
    return 1 if mixed['failed'] or issue['failed'] else 0


if __name__ == '__main__':
    sys.exit(main())
