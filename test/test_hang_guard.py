"""
The hang guard of the suite: pytest-timeout, configured in setup.cfg, ends a hung run.

A test that never returns must not hold ``make test`` or ``colcon test`` until
CI's time limit: after ``faulthandler_timeout`` seconds pytest's faulthandler
dumps every thread's stack (from C, without the GIL), and after ``timeout``
seconds pytest-timeout dumps them again and ends the run with a non-zero exit
code.  The check runs a test that blocks forever in a lock (a C-level wait, as
the main thread was in the one hang seen in CI) under this repository's own
pytest configuration, with only the timeouts shortened.
"""

from pathlib import Path
import subprocess
import sys

ROOT = Path(__file__).resolve().parents[1]

HANGING_TEST = """
import threading


def test_waits_forever():
    lock = threading.Lock()
    lock.acquire()
    holder = threading.Thread(target=lock.acquire, name='second_waiter', daemon=True)
    holder.start()
    lock.acquire()  # never released


def test_after_the_hang():
    pass
"""


def test_a_hung_test_ends_the_run_with_every_threads_stack(tmp_path):
    (tmp_path / 'test_hangs.py').write_text(HANGING_TEST)
    run = subprocess.run(
        [sys.executable, '-m', 'pytest', '-c', str(ROOT / 'setup.cfg'), '--rootdir',
         str(tmp_path), '-o', 'faulthandler_timeout=1', '-o', 'timeout=3',
         str(tmp_path / 'test_hangs.py')],
        cwd=tmp_path, capture_output=True, text=True, timeout=120)
    out = run.stdout + run.stderr
    assert run.returncode != 0, out
    assert 'Timeout (0:00:01)!' in out, out  # faulthandler's dump
    assert '+ Timeout +' in out, out  # pytest-timeout's
    assert 'test_waits_forever' in out and 'second_waiter' in out, out  # both threads' stacks
    assert 'test_after_the_hang PASSED' not in out and ' 2 passed' not in out, out


def test_the_guard_is_on_for_the_suite():
    """The suite's effective settings, as pytest-timeout reports them in pytest's header."""
    run = subprocess.run(
        [sys.executable, '-m', 'pytest', '--collect-only', str(ROOT / 'test' / 'test_lcp.py')],
        cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stdout + run.stderr
    assert 'timeout: 300.0s' in run.stdout, run.stdout
    assert 'timeout method: thread' in run.stdout, run.stdout
