#!/usr/bin/env python3
"""
Stress the node's exit on a signal during a verified goal; print the exit codes.

Each run starts the node (``python -m seating_planner.ros.node`` on
config/seating_planner.yaml, in a ROS domain of its own; under coverage.py
with ``--coverage``, as in CI), sends a goal of 400 rollouts x 10 candidates
for the rectangle fixture, waits for its first feedback and a seeded random
0-1.5 s more, sends the signal and waits for the exit.  A clean exit is code
0 with nothing but INFO lines on stderr; a crash prints the faulthandler's
headline (``PYTHONFAULTHANDLER`` is set for the node; the stacks are in its
stderr).  ``--busy N`` keeps N more processes spinning meanwhile: the crash
needs rclpy's signal thread to run late.  A run whose goal never ran (no
answer in 30 s: no signal sent) is counted apart.  ``--pythonpath`` runs
another checkout's code (a baseline): the node runs there, with that
``PYTHONPATH``.

    .venv/bin/python tools/stress_signal_exit.py --runs 40 --coverage --busy 2
"""

import argparse
from collections import Counter
from contextlib import ExitStack
import datetime
import os
from pathlib import Path
import platform
import random
import signal
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / 'test'))

import domain_coordinator  # noqa: E402
import ros_helpers as rh  # noqa: E402
from test_ros_action import a_goal_running  # noqa: E402


def one_run(domain: int, sig: int, delay: float, log_dir: Path, coverage: bool,
            pythonpath: str) -> tuple:
    """
    Return ``(exit code, seconds from the signal to the exit, stderr)`` of one run.

    The code is a message instead when the goal never ran (no signal sent:
    starts with "timed out") or the node did not exit (killed).
    """
    env = rh.domain_env(domain)
    if pythonpath:
        env['PYTHONPATH'] = pythonpath
    command = [sys.executable, '-m', 'seating_planner.ros.node', '--ros-args',
               '--params-file', str(rh.PARAMS_FILE)]
    if coverage:
        command[1:1] = ['-m', 'coverage', 'run', f'--data-file={log_dir / ".coverage"}']
    with open(log_dir / 'node.err', 'wb') as err:
        # -m puts the working directory first on sys.path: the checkout's package is run.
        process = subprocess.Popen([*rh.DIE_WITH_PARENT, *command], cwd=pythonpath or ROOT,
                                   env=env,
                                   stdout=subprocess.DEVNULL, stderr=err)
    try:
        with ExitStack() as stack:
            try:
                executor = stack.enter_context(a_goal_running(domain, 'stress_client'))
            except AssertionError as exc:  # no signal sent: not a run
                rh.kill(process)
                return str(exc), 0.0, (log_dir / 'node.err').read_text(errors='replace')
            rh.spin_until_time(executor, time.perf_counter() + delay)
            sent = time.monotonic()
            process.send_signal(sig)
            try:
                code = process.wait(timeout=rh.DEADLINE)
            except subprocess.TimeoutExpired:
                code = f'no exit in {rh.DEADLINE:g} s (killed)'
            took = time.monotonic() - sent
    finally:
        rh.kill(process)
    return code, took, (log_dir / 'node.err').read_text(errors='replace')


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--runs', type=int, default=20)
    parser.add_argument('--signal', choices=('INT', 'TERM'), default='INT')
    parser.add_argument('--seed', type=int, default=1)
    parser.add_argument('--coverage', action='store_true', help='run the node under coverage.py')
    parser.add_argument('--pythonpath', default='', help='PYTHONPATH of the node (a baseline)')
    parser.add_argument('--busy', type=int, default=0,
                        help='processes that keep a core busy meanwhile')
    args = parser.parse_args()
    busy = [subprocess.Popen([*rh.DIE_WITH_PARENT, sys.executable, '-c', 'while True: pass'])
            for _ in range(args.busy)]
    try:
        return run_all(args)
    finally:
        for process in busy:
            rh.kill(process)


def run_all(args) -> int:
    sig = getattr(signal, f'SIG{args.signal}')
    draws = random.Random(args.seed)
    commit = subprocess.run(['git', 'describe', '--always', '--dirty'],
                            cwd=args.pythonpath or ROOT, capture_output=True,
                            text=True).stdout.strip()
    print(f'# {datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC, '
          f'{platform.node()}, {os.cpu_count()} CPUs, Python {platform.python_version()}, '
          f'code of {commit or "?"}; SIG{args.signal} 0-1.5 s after the first feedback, '
          f'{"under coverage" if args.coverage else "plain"}, {args.busy} busy processes, '
          f'seed {args.seed}')
    codes, times = Counter(), []
    for run in range(args.runs):
        delay = draws.uniform(0.0, 1.5)
        with tempfile.TemporaryDirectory() as tmp:
            with domain_coordinator.domain_id() as domain:  # one per run, given back
                code, took, stderr = one_run(domain, sig, delay, Path(tmp), args.coverage,
                                             args.pythonpath)
        clean = code == 0 and all(line.startswith('[INFO]') for line in stderr.splitlines())
        if clean:
            key = 'clean'
        elif isinstance(code, str):
            key = 'not run' if code.startswith('timed out') else code
        else:
            key = f'code {code}' if code else 'code 0, warnings'
        codes[key] += 1
        if clean:
            times.append(took)
        elif key == 'not run':
            warnings = [line for line in stderr.splitlines() if not line.startswith('[INFO]')]
            print(f'run {run}: not run, {code}; node: {warnings[:2]}')
        else:
            fatal = [line for line in stderr.splitlines() if line.startswith('Fatal Python')]
            print(f'run {run}: code {code} after {took:.2f} s; {fatal or stderr[-300:]}')
    print(f'{args.runs} runs: {dict(codes)}')
    if times:
        print(f'clean exits {statistics.median(times):.2f} s median, {max(times):.2f} s max '
              'after the signal')
    return 0 if set(codes) <= {'clean', 'not run'} else 1


if __name__ == '__main__':
    sys.exit(main())
