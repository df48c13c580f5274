#!/usr/bin/env python3
"""
How often OSQP fails on the least-effort impulse, and what the exact NNLS fallback gives.

Random Example 2 rectangle fixtures (``test/problems.py``
``example2_fixel_problem``): the pose within 5 cm / 0.05 rad of (0.1, 0.05,
0.1) and the fixel friction log-uniform in [0.01, 100], seed 5.  For each
valid fixture the seating set's least-effort impulse is solved three ways:
a warm-started :class:`MinEffortSolver` (as the node does), OSQP alone
(a fresh solver that does not fall back), and the NNLS least-distance
solution (:func:`least_distance_impulse`).  Printed: the OSQP failures by
status, how many the fallback rescued, the largest difference between
the OSQP and NNLS impulses where both solved, and the time per solve of
both on the default fixture.  Run with
``.venv/bin/python benchmarks/study_qp_fallback.py [--fixtures 3000]``.
"""

import argparse
from collections import Counter
import datetime
import os
from pathlib import Path
import platform
import sys
import time

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / 'test'))

import numpy as np  # noqa: E402
from problems import example2_fixel_problem  # noqa: E402
from seating_planner.errors import SeatingPlannerError, SolverError  # noqa: E402
from seating_planner.sets.seating_set import (  # noqa: E402
    compute_seating_set, least_distance_impulse, MinEffortSolver)


def osqp_alone(impulse_set, mass_matrix) -> tuple:
    """Return ``(status, impulse or None)`` of a fresh OSQP solve without the fallback."""
    try:
        result = MinEffortSolver().solve(impulse_set, mass_matrix)
    except SolverError as exc:
        return str(exc), None
    if result.status.startswith('solved by NNLS'):
        return result.status.split('(', 1)[1].rstrip(')'), None
    return result.status, result.impulse


def main(argv=None) -> int:
    """Run the study and print the figures."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--fixtures', type=int, default=3000)
    args = parser.parse_args(argv)
    rng = np.random.default_rng(5)
    warm = MinEffortSolver()
    counts, failures = Counter(), Counter()
    largest = 0.0
    for _ in range(args.fixtures):
        pose = tuple(np.array([0.1, 0.05, 0.1]) + rng.uniform(-0.05, 0.05, 3))
        friction = float(10 ** rng.uniform(-2, 2))
        try:
            problem = example2_fixel_problem(pose=pose, friction=friction)
            seating = compute_seating_set(problem, stability=False)
        except SeatingPlannerError:
            counts['invalid fixture'] += 1
            continue
        counts['fixtures'] += 1
        s, mass = seating.seating_set, seating.model.M
        try:
            node_like = warm.solve(s, mass)
            counts['warm solver (with fallback) solved'] += 1
            if node_like.status.startswith('solved by NNLS'):
                counts['warm solver rescued by NNLS'] += 1
        except SolverError:
            counts['warm solver failed'] += 1
        status, alone = osqp_alone(s, mass)
        exact = least_distance_impulse(s.A, s.b, mass)
        if alone is None:
            failures[status] += 1
            counts['fresh OSQP alone failed'] += 1
            counts['of those, NNLS solved'] += exact is not None
        elif exact is not None:
            largest = max(largest, float(np.max(np.abs(alone - exact))
                                         / (1.0 + np.max(np.abs(exact)))))
    print('least-effort QP: OSQP and the NNLS fallback')
    print(f'  date     {datetime.datetime.now().astimezone().isoformat(timespec="seconds")}')
    print(f'  machine  {platform.platform()}, {os.cpu_count()} CPUs, '
          f'Python {platform.python_version()}')
    for key, value in counts.items():
        print(f'  {key:38s} {value}')
    for status, value in failures.most_common():
        print(f'    OSQP: {status}: {value}')
    print(f'  largest |OSQP - NNLS| / (1 + |NNLS|) where both solved: {largest:.3g}')
    # Time per solve on the default fixture, same run: warm OSQP against NNLS.
    seating = compute_seating_set(example2_fixel_problem(), stability=False)
    s, mass = seating.seating_set, seating.model.M
    solver = MinEffortSolver()
    solver.solve(s, mass)
    for name, solve in (('warm OSQP', lambda: solver.solve(s, mass)),
                        ('NNLS', lambda: least_distance_impulse(s.A, s.b, mass))):
        times = []
        for _ in range(2000):
            start = time.perf_counter()
            solve()
            times.append(time.perf_counter() - start)
        print(f'  {name:9s} per solve, default fixture: median {np.median(times) * 1e6:.1f} us')
    return 0


if __name__ == '__main__':
    sys.exit(main())
