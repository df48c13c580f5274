"""
Benchmark the seating-set stage: seating set, LCP step and least-effort QP.

Prints figures with the machine and date.  Run with ``make bench`` or
``.venv/bin/python benchmarks/bench_seating_set.py``.
"""

import datetime
import os
import platform
import timeit

import numpy as np
from seating_planner.dynamics.model import build_model, Contact, Part, Problem
from seating_planner.dynamics.one_step import simulate_step
from seating_planner.sets.seating_set import compute_seating_set, MinEffortSolver


def example2(gaps=(0.10, 0.05, 0.20)) -> Problem:
    """Return the paper's Example 2."""
    points = ((-1.0, 0.0), (0.0, -1.0), (1.0, -1.0))
    normals = ((1.0, 0.0), (0.0, 1.0), (0.0, 1.0))
    contacts = [Contact(r, n, g, 0.1) for r, n, g in zip(points, normals, gaps)]
    return Problem(Part(1.0, 1.0), contacts, 1.0)


def per_call(func, number: int) -> float:
    """Return the best-of-5 time per call [s]."""
    return min(timeit.repeat(func, number=number, repeat=5)) / number


def main() -> None:
    """Print the figures."""
    print(f'# seating set benchmark, {datetime.date.today().isoformat()}, '
          f'{platform.machine()} {platform.processor() or ""} {os.cpu_count()} cores, '
          f'Python {platform.python_version()}, numpy {np.__version__}')
    problem = example2()
    model = build_model(problem)
    rows = []
    rows.append(('build_model (eqs 5, 10-18)', per_call(lambda: build_model(problem), 2000)))
    rows.append(('seating set only (model given)', per_call(
        lambda: compute_seating_set(problem, model, stability=False), 2000)))
    rows.append(('seating set + both stable sets', per_call(
        lambda: compute_seating_set(problem, model), 500)))
    rows.append(('one LCP step (Lemke, 12x12)', per_call(
        lambda: simulate_step(problem, (-1.0, -1.0, -1.0), model=model), 500)))
    s = compute_seating_set(problem, model).seating_set
    rows.append(('least-effort QP, cold (new OSQP setup)', per_call(
        lambda: MinEffortSolver().solve(s, model.M), 200)))
    warm = MinEffortSolver()
    rng = np.random.default_rng(0)
    sets = [compute_seating_set(example2(tuple(0.1 + 0.02 * rng.random(3))), stability=False)
            .seating_set for _ in range(50)]
    warm.solve(sets[0], model.M)
    index = [0]

    def warm_call():
        index[0] = (index[0] + 1) % len(sets)
        warm.solve(sets[index[0]], model.M)

    rows.append(('least-effort QP, warm (perturbed gaps)', per_call(warm_call, 200)))
    width = max(len(r[0]) for r in rows)
    for name, seconds in rows:
        print(f'{name:<{width}}  {seconds * 1e3:8.4f} ms')


if __name__ == '__main__':
    main()
