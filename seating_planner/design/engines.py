"""
Where the search's tasks run: in this process, a local process pool, or Ray.

Every engine has ``map(function, tasks) -> list`` that returns the results in the order
of the tasks, whatever order they finish in.  The tasks are pure
(:mod:`seating_planner.design.tasks`), so the results, and the design built from them,
are identical on every engine for a seed.

- ``serial``: one process (the reference, and what the tests compare against).
- ``process``: :class:`concurrent.futures.ProcessPoolExecutor` with ``spawn`` workers
  (``workers``, default the CPU count), each with single-threaded BLAS and OpenMP (as Ray
  sets its one-CPU workers): two workers of multi-threaded BLAS on two cores fight, and
  the one-step stage ran slower on 2 processes than on 1.
- ``ray``: Ray tasks of one CPU each.  ``ray.init()`` starts a local Ray with ``workers``
  CPUs (default: all), or connects to a cluster at ``address`` (``ray://head:10001`` or
  ``auto``); on a cluster the package is shipped to the workers as a ``py_modules``
  runtime environment, so only Ray and the pinned requirements need to be installed there.
- ``auto`` (the default): Ray when it can be imported, else the process pool.
"""

import concurrent.futures
import logging
import multiprocessing
import os
from pathlib import Path
from typing import Any, Callable, List, Optional, Sequence

from seating_planner import InvalidInputError

ENGINES = ('auto', 'ray', 'process', 'serial')

#: Set in every process-pool worker before numpy loads (as Ray does for its workers).
THREAD_VARIABLES = ('OMP_NUM_THREADS', 'OPENBLAS_NUM_THREADS', 'MKL_NUM_THREADS')


def _single_threaded() -> None:
    """Make a fresh worker's BLAS and OpenMP single-threaded (unless the user set them)."""
    for name in THREAD_VARIABLES:
        os.environ.setdefault(name, '1')


class SerialEngine:
    """Run the tasks one after the other in this process."""

    name = 'serial'
    workers = 1

    def map(self, function: Callable, tasks: Sequence[Any]) -> List[Any]:
        """Return ``[function(t) for t in tasks]``."""
        return [function(t) for t in tasks]

    def close(self) -> None:
        """Release nothing."""


class ProcessEngine:
    """Run the tasks on a local pool of ``spawn`` processes."""

    name = 'process'

    def __init__(self, workers: Optional[int] = None) -> None:
        """Create the pool lazily, with ``workers`` processes (default: CPU count)."""
        self.workers = int(workers or os.cpu_count() or 1)
        self._pool = None

    def map(self, function: Callable, tasks: Sequence[Any]) -> List[Any]:
        """Return the results in task order."""
        tasks = list(tasks)
        if not tasks:
            return []
        if self._pool is None:
            self._pool = concurrent.futures.ProcessPoolExecutor(
                max_workers=self.workers, mp_context=multiprocessing.get_context('spawn'),
                initializer=_single_threaded)
        return list(self._pool.map(function, tasks))

    def close(self) -> None:
        """Shut the pool down."""
        if self._pool is not None:
            self._pool.shutdown()
            self._pool = None


class RayEngine:
    """Run the tasks as Ray tasks of one CPU each (local Ray, or a cluster)."""

    name = 'ray'

    def __init__(self, workers: Optional[int] = None, address: Optional[str] = None) -> None:
        """Start (or connect to) Ray on first use."""
        self.workers = workers
        self.address = address
        self._ray = None
        self._started = False
        self._remote = {}

    def _init(self):
        import ray
        if not ray.is_initialized():
            kwargs = {'include_dashboard': False, 'log_to_driver': False,
                      'ignore_reinit_error': True, 'logging_level': logging.WARNING}
            if self.address:
                package = Path(__file__).resolve().parents[1]
                kwargs.update(address=self.address, runtime_env={'py_modules': [str(package)]})
            else:
                kwargs['num_cpus'] = self.workers or os.cpu_count() or 1
            ray.init(**kwargs)
            self._started = True
        if self.workers is None:
            self.workers = int(ray.cluster_resources().get('CPU', 1))
        self._ray = ray
        return ray

    def map(self, function: Callable, tasks: Sequence[Any]) -> List[Any]:
        """Return the results in task order."""
        tasks = list(tasks)
        if not tasks:
            return []
        ray = self._ray or self._init()
        remote = self._remote.get(function)
        if remote is None:
            remote = self._remote[function] = ray.remote(num_cpus=1)(function)
        return ray.get([remote.remote(t) for t in tasks])

    def close(self) -> None:
        """Shut down the Ray this engine started."""
        if self._ray is not None and self._started:
            self._ray.shutdown()
        self._ray = None
        self._started = False


def ray_available() -> bool:
    """Return whether Ray can be imported."""
    try:
        import ray  # noqa: F401
    except ImportError:
        return False
    return True


def make_engine(engine: str = 'auto', workers: Optional[int] = None,
                address: Optional[str] = None):
    """
    Return an engine by name (module docstring).

    Raises
    ------
    InvalidInputError
        An unknown name, ``ray`` without Ray installed, or a Ray address with another
        engine (field ``engine``).

    """
    if engine not in ENGINES:
        raise InvalidInputError(f'must be one of {", ".join(ENGINES)}, got {engine!r}',
                                field='engine')
    if workers is not None and int(workers) < 1:
        raise InvalidInputError(f'must be >= 1, got {workers!r}', field='workers')
    if engine == 'auto':
        engine = 'ray' if ray_available() else 'process'
    if address and engine != 'ray':
        raise InvalidInputError(f'--ray-address needs the ray engine, not {engine}',
                                field='engine')
    if engine == 'ray':
        if not ray_available():
            raise InvalidInputError('Ray is not installed (pip install ray==2.61.0); use '
                                    '--engine process', field='engine')
        return RayEngine(workers, address)
    if engine == 'process':
        return ProcessEngine(workers)
    return SerialEngine()
