"""
Value checks and limits, one policy for the whole library: types at construction, ranges once.

``as_*`` convert and type-check a value as a dataclass is built (finite numbers,
shapes, unit normals); ``check_*`` refuse values outside the ranges the solvers
handle.  Every error names the field.  Whole parts and scenarios are checked by
:mod:`seating_planner.input.validation`.
"""

import math
from typing import Any, Mapping, Optional

import numpy as np

from seating_planner.errors import InvalidInputError, ScenarioError

#: Relative tolerance within which a normal counts as unit length.  Normals
#: further from unit length are rejected rather than silently normalised.
UNIT_TOLERANCE = 1e-6


def as_vector(value, size: int, name: str) -> np.ndarray:
    """
    Return ``value`` as a finite, read-only float vector of shape ``(size,)``.

    Parameters
    ----------
    value : array_like
        The input.
    size : int
        Required length.
    name : str
        Field name used in the error message.

    Returns
    -------
    numpy.ndarray
        Shape ``(size,)``, dtype float64, not writeable.

    Raises
    ------
    InvalidInputError
        Wrong shape or a non-finite entry.

    """
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f'expected {size} numbers, got {value!r}', field=name) from exc
    if arr.shape != (size,):
        raise InvalidInputError(
            f'expected {size} numbers, got shape {arr.shape}', field=name)
    if not np.isfinite(arr).all():
        raise InvalidInputError('must be finite (no NaN or inf)', field=name)
    arr.setflags(write=False)
    return arr


def as_scalar(value, name: str, *, minimum: Optional[float] = None,
              strict: bool = False) -> float:
    """
    Return ``value`` as a finite float, optionally bounded below.

    Parameters
    ----------
    value : float
        The input.
    name : str
        Field name used in the error message.
    minimum : float, optional
        Lower bound.
    strict : bool
        When true the bound is strict (``value > minimum``).

    Returns
    -------
    float

    Raises
    ------
    InvalidInputError
        Not a number, non-finite, or below the bound.

    """
    if isinstance(value, bool):
        raise InvalidInputError(f'expected a number, got {value!r}', field=name)
    try:
        number = float(value)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f'expected a number, got {value!r}', field=name) from exc
    if not math.isfinite(number):
        raise InvalidInputError('must be finite (no NaN or inf)', field=name)
    if minimum is not None:
        if strict and not number > minimum:
            raise InvalidInputError(f'must be > {minimum:g}, got {number:g}', field=name)
        if not strict and not number >= minimum:
            raise InvalidInputError(f'must be >= {minimum:g}, got {number:g}', field=name)
    return number


def as_unit_normal(value, name: str) -> np.ndarray:
    """
    Return ``value`` as a read-only unit 2-vector, renormalised within :data:`UNIT_TOLERANCE`.

    Raises
    ------
    InvalidInputError
        Wrong shape, non-finite, or a length further than the tolerance from 1
        (a wrong normal is more likely a mistake than a rounding error).

    """
    normal = np.array(as_vector(value, 2, name))
    length = float(np.hypot(normal[0], normal[1]))
    if abs(length - 1.0) > UNIT_TOLERANCE:
        raise InvalidInputError(f'must be a unit vector, got length {length:.6g}', field=name)
    normal /= length
    normal.setflags(write=False)
    return normal


def as_friction(value, name: str) -> float:
    """
    Return a Coulomb friction coefficient: a finite number >= 0 (range: :func:`check_limits`).

    The one check of a friction coefficient, used for the pusher's (``pusher.friction``)
    wherever a public function takes it.
    """
    return as_scalar(value, name, minimum=0.0)


#: Largest accepted magnitude of a coordinate, gap or speed [m, m/s, rad/s]: far beyond any
#: fixture, and small enough that the solvers' products stay finite (1e300 overflows them).
MAX_MAGNITUDE = 1e6
#: Largest accepted Coulomb friction coefficient [-].
MAX_FRICTION = 100.0
#: Accepted ranges (inclusive) of the mass [kg], the inertia [kg m^2] and the time step [s].
MASS_RANGE = (1e-9, 1e9)
INERTIA_RANGE = (1e-12, 1e12)
TIME_STEP_RANGE = (1e-9, 1e6)


def check_range(value: float, field: str, low: float, high: float) -> None:
    """
    Refuse a number outside ``[low, high]``.

    Raises
    ------
    InvalidInputError
        Naming ``field``.

    """
    if not low <= value <= high:
        raise InvalidInputError(f'must be from {low:g} to {high:g}, got {value:g}', field=field)


def as_count(value: Any, field: str, low: int, high: Optional[int] = None) -> int:
    """
    Return ``value`` as an int from ``low`` to ``high`` (no upper bound when None).

    Raises
    ------
    InvalidInputError
        Naming ``field``: not an integer (a bool is not one) or out of range.

    """
    ok = not isinstance(value, bool) and isinstance(value, (int, np.integer)) and \
        value >= low and (high is None or value <= high)
    if not ok:
        bound = f'>= {low}' if high is None else f'from {low} to {high}'
        raise InvalidInputError(f'must be an integer {bound}, got {value!r}', field=field)
    return int(value)


def check_magnitude(values: Any, field: str, limit: float = MAX_MAGNITUDE) -> None:
    """
    Refuse finite values of magnitude above ``limit`` (default :data:`MAX_MAGNITUDE`).

    Raises
    ------
    InvalidInputError
        Naming ``field`` and the largest value.

    """
    if isinstance(values, (float, int)):      # the common scalar case, without numpy
        largest = abs(float(values))
    else:
        arr = np.abs(np.asarray(values, dtype=float))
        largest = float(arr.max()) if arr.size else 0.0
    if largest > limit:
        raise InvalidInputError(f'must be within +-{limit:g}, got a value of magnitude '
                                f'{largest:.6g}', field=field)


def check_keys(data: Any, allowed: set, where: str) -> Mapping:
    """
    Return the mapping ``data`` after refusing a key that is not in ``allowed``.

    Raises
    ------
    ScenarioError
        Not a mapping (``where``), or an unknown key (``where.key``): a typing
        mistake does not silently fall back to a default.

    """
    if not isinstance(data, Mapping):
        raise ScenarioError(f'expected a mapping, got {type(data).__name__}', field=where or None)
    unknown = sorted(str(k) for k in data if k not in allowed)
    if unknown:
        prefix = f'{where}.' if where else ''
        raise ScenarioError(
            f'unknown key {unknown[0]!r} (allowed: {", ".join(sorted(allowed))})',
            field=f'{prefix}{unknown[0]}')
    return data
