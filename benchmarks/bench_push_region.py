"""
Benchmark the pushing-region search (§5) against point sampling, and the whole plan.

The curved parts are the closed cubic B-spline egg of ``test/problems.py`` and
the shipped ``config/scenarios/curved_bspline.yaml`` (like the paper's Fig. 6),
each with three fixels.  At a resolution of 0.001 times the
perimeter it compares, in the same run:

* the recursive classification (:func:`compute_push_region`): wall time and
  number of piece-cone tests;
* the baseline, point sampling at the same arc-length spacing
  (:func:`sample_push_region`): wall time and number of point tests;
* the whole plan: seating set (with the stable sets) + region + ranking, at both
  pusher frictions.

Targets: at least 5x fewer tests than sampling and less time than the vectorised point
tests alone, at both pusher frictions; whole plan under 20 ms.  Run
with ``make bench`` or ``.venv/bin/python benchmarks/bench_push_region.py``
(``--profile`` adds a cProfile listing of the plan).
"""

import cProfile
import datetime
import importlib.util
import os
from pathlib import Path
import platform
import pstats
import sys
import time

import numpy as np
from seating_planner.pushing.push_region import compute_push_region, sample_push_region
from seating_planner.pushing.ranking import rank_push_points
from seating_planner.scenario import load_scenario
from seating_planner.sets.seating_set import compute_seating_set

ROOT = Path(__file__).resolve().parents[1]
REPEATS = 30


def load_problems():
    """Import ``test/problems.py`` (the shared scenarios) without touching ``sys.path``."""
    spec = importlib.util.spec_from_file_location('problems', ROOT / 'test' / 'problems.py')
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def median_time(func, repeats: int = REPEATS) -> float:
    """Return the median wall time of ``func()`` [s] (after one warm-up call)."""
    func()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        func()
        times.append(time.perf_counter() - start)
    return float(np.median(times))


def main() -> None:
    """Print the figures."""
    load = os.getloadavg()[0] if hasattr(os, 'getloadavg') else float('nan')
    print(f'# push region benchmark, {datetime.datetime.now().isoformat(timespec="seconds")}, '
          f'{platform.platform()}, {platform.machine()} {platform.processor() or ""} '
          f'{os.cpu_count()} cores (load {load:.2f}), Python {platform.python_version()}, '
          f'numpy {np.__version__}')
    problems = load_problems()
    ok = True
    for label, problem in (('egg of test/problems.py', problems.egg_fixel_problem()),
                           ('config/scenarios/curved_bspline.yaml', load_scenario(
                               ROOT / 'config' / 'scenarios' / 'curved_bspline.yaml').problem)):
        ok &= run(label, problem)
    print(f'# targets {"met" if ok else "NOT met"}')


def run(label: str, problem) -> bool:
    """Print the figures of one part; return whether the targets are met."""
    boundary, pose = problem.part.boundary, problem.part.pose
    perimeter = boundary.perimeter
    resolution = 0.001 * perimeter
    seating = compute_seating_set(problem)
    print(f'# {label}: closed cubic B-spline, {boundary.n_segments} segments, perimeter '
          f'{perimeter:.4f} m, resolution {resolution * 1e3:.3f} mm; median of {REPEATS}')
    print(f'{"pusher mu":>9} {"method":<22} {"tests":>6} {"time [ms]":>10} {"in [m]":>8} '
          f'{"partial [m]":>11}')
    ok = True
    for mu in (0.0, 0.1):
        target = seating.seating_set
        region = compute_push_region(boundary, pose, target, mu, resolution)
        t_region = median_time(lambda: compute_push_region(boundary, pose, target, mu,
                                                           resolution))
        sampled = sample_push_region(boundary, pose, target, mu, resolution)
        t_sample = median_time(lambda: sample_push_region(boundary, pose, target, mu,
                                                          resolution))
        ratio = sampled.tests / region.cone_tests
        print(f'{mu:9.2f} {"recursive (cones)":<22} {region.cone_tests:6d} '
              f'{t_region * 1e3:10.3f} {region.in_length:8.4f} {region.partial_length:11.4f}')
        # The region and the point tests interleaved, so that both see the same load.
        t_tests, t_region = [], []
        for _ in range(REPEATS):
            t_tests.append(sample_push_region(boundary, pose, target, mu, resolution)
                           .test_elapsed)
            start = time.perf_counter()
            compute_push_region(boundary, pose, target, mu, resolution)
            t_region.append(time.perf_counter() - start)
        t_tests, t_region = float(np.median(t_tests)), float(np.median(t_region))
        print(f'{mu:9.2f} {"point sampling":<22} {sampled.tests:6d} {t_sample * 1e3:10.3f} '
              f'{sampled.passing_length:8.4f} {"-":>11}')
        print(f'{mu:9.2f} {"  of which point tests":<22} {sampled.tests:6d} '
              f'{t_tests * 1e3:10.3f}')
        print(f'{"":9} {"tests ratio":<22} {ratio:6.2f}  (target >= 5; levels {region.levels})')
        speed = t_region / t_tests
        print(f'{"":9} {"time / point tests":<22} {speed:6.2f}  (interleaved, region '
              f'{t_region * 1e3:.3f} ms; target < 1: '
              f'{"met" if speed < 1 else "NOT met"})')
        ok &= ratio >= 5.0 and speed < 1.0

    def plan(mu=0.0):
        result = compute_seating_set(problem)
        region = compute_push_region(boundary, pose, result.seating_set, mu, resolution)
        return rank_push_points(boundary, pose, result.seating_set, region, mu, 10)

    t_set = median_time(lambda: compute_seating_set(problem))
    for mu in (0.0, 0.1):
        t_plan = median_time(lambda: plan(mu))
        region = compute_push_region(boundary, pose, seating.seating_set, mu, resolution)
        t_rank = median_time(lambda: rank_push_points(boundary, pose, seating.seating_set,
                                                      region, mu, 10))
        print(f'# whole plan (seating set + region + ranking, pusher mu {mu:g}): '
              f'{t_plan * 1e3:.3f} ms (target < 20 ms); seating set {t_set * 1e3:.3f} ms, '
              f'ranking {t_rank * 1e3:.3f} ms')
        ok &= t_plan < 0.020
    if '--profile' in sys.argv[1:]:
        profiler = cProfile.Profile()
        profiler.enable()
        for _ in range(20):
            plan()
        profiler.disable()
        pstats.Stats(profiler).sort_stats('cumulative').print_stats(20)
    return ok


if __name__ == '__main__':
    main()
