#!/usr/bin/env python3
"""
The long fuzz run before a release (``make fuzz``): the strategies of test/test_fuzz.py, longer.

A live in-process node gets ``--requests`` generated ``PlanSeating`` requests
(default 100,000), and, in proportion, topic cases (1 per 20 requests),
parameter sets (1 per 50) and library scenarios (``scenario_from_dict`` and
``Planner.plan``, 1 per 10).  Every case is checked exactly as in the test
(right status, the refused field named, the library's plan otherwise, the next
valid call checked after every refused case, a DEGENERATE_FIXTURE answer only
where the independent criterion of test/independent.py agrees: counted as
``degenerate_confirmed``, or ``degenerate_too_close_to_call`` within a factor
100 of its threshold).  Hypothesis draws from
``--seed`` (so a run is reproducible) and shrinks a failure to a minimal case,
which is printed; the exit code is then 1.

Usage: ``.venv/bin/python tools/fuzz.py [--requests 100000] [--seed 0]`` (or
``make fuzz FUZZ_ARGS='--requests 10000'``).  Prints the counts, the time of
each part, the machine and the date.
"""

import argparse
from collections import Counter
from contextlib import contextmanager
import datetime
import os
from pathlib import Path
import platform
import sys
import time
import traceback

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / 'test'))

from hypothesis import given, seed, settings  # noqa: E402
import test_fuzz as fz  # noqa: E402


def run_part(name: str, strategy, check, examples: int, rng_seed: int) -> dict:
    """Run ``check(case, seen)`` on ``examples`` cases of ``strategy``; return the figures."""
    seen = Counter()
    options = dict(fz.FUZZ_SETTINGS, derandomize=False)
    start = time.perf_counter()
    last = [start]

    @seed(rng_seed)
    @settings(max_examples=examples, **options)
    @given(case=strategy)
    def run(case):
        check(case, seen)
        seen['examples'] += 1
        if time.perf_counter() - last[0] > 60.0:
            last[0] = time.perf_counter()
            print(f'  {name}: {seen["examples"]} cases, {last[0] - start:.0f} s', flush=True)

    failure = None
    try:
        run()
    except Exception:
        failure = traceback.format_exc()
    elapsed = time.perf_counter() - start
    counts = {k: v for k, v in sorted(seen.items()) if k != 'examples'}
    print(f'{name}: {seen["examples"]} cases in {elapsed:.1f} s '
          f'({elapsed / max(seen["examples"], 1) * 1e3:.2f} ms a case); {counts}', flush=True)
    if failure:
        print(f'{name}: FAILED\n{failure}', flush=True)
    return {'cases': seen['examples'], 'seconds': elapsed, 'failed': failure is not None}


def main(argv=None) -> int:
    """Run the long fuzz; return 0 when every case passed."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--requests', type=int, default=100_000,
                        help='generated PlanSeating requests (default 100000)')
    parser.add_argument('--seed', type=int, default=0, help='hypothesis seed (default 0)')
    args = parser.parse_args(argv)
    n = args.requests
    print('seating_planner long fuzz')
    print(f'  date     {datetime.datetime.now().astimezone().isoformat(timespec="seconds")}')
    print(f'  machine  {platform.platform()}, {platform.processor() or platform.machine()}, '
          f'{os.cpu_count()} CPUs, Python {platform.python_version()}')
    print(f'  seed {args.seed}; {n} requests, {n // 20} topic cases, {n // 50} parameter sets, '
          f'{n // 10} library scenarios; node in-process, ROS domain {fz.DOMAIN}', flush=True)
    results = []
    start = time.perf_counter()
    live_node = contextmanager(fz.live_node)
    with live_node('/fuzz_requests') as live:
        results.append(run_part('requests', fz.request_cases(),
                                lambda case, seen: fz.check_request_case(live, case, seen),
                                n, args.seed))
        print(f'  valid calls checked after refused requests: {live.counts["valid_checks"]}')
    with live_node('/fuzz_topics') as live:
        results.append(run_part('topics', fz.topic_cases(),
                                lambda case, seen: fz.check_topic_case(live, case, seen),
                                max(n // 20, 1), args.seed))
    with live_node('/fuzz_parameters') as live:
        results.append(run_part('parameters', fz.parameter_cases(),
                                lambda case, seen: fz.check_parameter_case(live, case, seen),
                                max(n // 50, 1), args.seed))
    results.append(run_part('library', fz.scenario_cases(), fz.check_library_case,
                            max(n // 10, 1), args.seed))
    total = time.perf_counter() - start
    requests = sum(r['cases'] for r in results[:2])
    print(f'total: {requests} requests to the live node, {sum(r["cases"] for r in results)} '
          f'cases in {total:.0f} s ({total / 60:.1f} min); '
          f'{"FAILED" if any(r["failed"] for r in results) else "all passed"}')
    return 1 if any(r['failed'] for r in results) else 0


if __name__ == '__main__':
    sys.exit(main())
