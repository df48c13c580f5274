"""
Print a bit-for-bit fingerprint of the plan of every shipped scenario.

One line per scenario file: the SHA-256 of the plan's whole result (every push
point field, the status, the message, the impulse-set arrays; floats by their
``repr``, arrays by dtype, shape and bytes), its status and the number of pushes.
Wall times (``timings``, ``elapsed``, ``solve_time``) are left out, and the
time budgets are lifted (set to None), so that the result does not depend on
the machine's load.  Two runs of the same code
print the same lines; compare them before and after a refactoring::

    .venv/bin/python tools/plan_fingerprint.py > /tmp/before.txt
    .venv/bin/python tools/plan_fingerprint.py --only-fast   # skip MuJoCo scenarios

The ``verified/`` scenarios run MuJoCo rollouts and take 10-70 s each.
"""

import argparse
import dataclasses
import enum
import hashlib
from pathlib import Path
import sys
import time

import numpy as np
from seating_planner import load_scenario, Planner

ROOT = Path(__file__).resolve().parents[1]
#: The shipped scenario files, in a fixed order.
GLOBS = ('config/scenarios/*.yaml', 'config/scenarios/verified/*.yaml',
         'config/scenarios/verified_small/*.yaml', 'config/parts/*.yaml')
#: Result fields that measure wall time or repeat the input: not part of the plan.
SKIP = frozenset({'timings', 'elapsed', 'solve_time', 'scenario'})


def _encode(value, out: list, seen: set) -> None:
    """Append a canonical text of ``value`` to ``out`` (recursing into its fields)."""
    if value is None or isinstance(value, (bool, str, int, enum.Enum)):
        out.append(f'{type(value).__name__}:{value!r}')
    elif isinstance(value, (float, np.floating)):
        out.append(f'float:{float(value)!r}')
    elif isinstance(value, np.ndarray):
        if value.dtype == object:
            out.append(f'objarray{value.shape}[')
            for item in value.ravel():
                _encode(item, out, seen)
            out.append(']')
        else:
            arr = np.ascontiguousarray(value)
            out.append(f'array:{arr.dtype.str}{arr.shape}:{arr.tobytes().hex()}')
    elif isinstance(value, (np.integer, np.bool_)):
        out.append(f'{type(value).__name__}:{value.item()!r}')
    elif isinstance(value, (tuple, list)):
        out.append(f'{type(value).__name__}[')
        for item in value:
            _encode(item, out, seen)
        out.append(']')
    elif isinstance(value, dict):
        out.append('dict{')
        for key in sorted(value, key=repr):
            out.append(repr(key))
            _encode(value[key], out, seen)
        out.append('}')
    elif callable(value) and not dataclasses.is_dataclass(value):
        out.append('callable')
    else:
        if id(value) in seen:
            out.append('seen')
            return
        seen.add(id(value))
        if dataclasses.is_dataclass(value):
            names = [f.name for f in dataclasses.fields(value)]
        else:
            names = sorted(set(getattr(value, '__dict__', {})) |
                           set(getattr(type(value), '__slots__', ())))
        out.append(f'{type(value).__name__}{{')
        for name in names:
            if name in SKIP or name.startswith('__'):
                continue
            out.append(name)
            _encode(getattr(value, name, None), out, seen)
        out.append('}')


def canonical(result) -> str:
    """Return the canonical text of ``result``, one value per line."""
    out: list = []
    _encode(result, out, set())
    return '\n'.join(out)


def fingerprint(result) -> str:
    """Return the SHA-256 of ``result``'s canonical text."""
    return hashlib.sha256(canonical(result).encode()).hexdigest()


def unbudgeted(scenario):
    """Return ``scenario`` with its planning and verification time budgets lifted."""
    region = dataclasses.replace(scenario.push_region, time_budget=None)
    verify = dataclasses.replace(scenario.verify, time_budget=None)
    return dataclasses.replace(scenario, push_region=region, verify=verify)


def main(argv=None) -> int:
    """Plan every shipped scenario and print its fingerprint line."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--only-fast', action='store_true',
                        help='skip the scenarios that run MuJoCo verification')
    parser.add_argument('--dump', metavar='DIR', type=Path,
                        help='also write each canonical text to DIR (to diff two runs)')
    args = parser.parse_args(argv)
    paths = [p for g in GLOBS for p in sorted(ROOT.glob(g))]
    for path in paths:
        scenario = unbudgeted(load_scenario(path))
        if args.only_fast and scenario.verify.rollouts > 0:
            continue
        start = time.perf_counter()
        result = Planner().plan(scenario)
        wall = time.perf_counter() - start
        if args.dump is not None:
            args.dump.mkdir(parents=True, exist_ok=True)
            name = str(path.relative_to(ROOT)).replace('/', '_')
            (args.dump / name).write_text(canonical(result))
        print(f'{path.relative_to(ROOT)} {fingerprint(result)} {result.status} '
              f'{len(result.push_points)}', flush=True)
        print(f'  {path.name}: {wall:.1f} s', file=sys.stderr, flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
