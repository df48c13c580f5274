"""
Input validation, one policy for the whole library: types at construction, ranges once.

``as_*`` convert and type-check a value as a dataclass is built (finite numbers,
shapes, unit normals); ``check_*`` refuse values outside the ranges the solvers
handle, once per plan (:func:`check_limits`). Every error names the field.
"""

import functools
import math
from typing import Any, Optional, Sequence, TYPE_CHECKING

import numpy as np

from seating_planner.errors import InvalidInputError

if TYPE_CHECKING:  # pragma: no cover
    from seating_planner.model import Fixel, Part
    from seating_planner.scenario import Scenario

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


def check_fixels(part: 'Part', fixels: Sequence['Fixel'], field: str = 'fixels') -> None:
    """
    Refuse fixels that cannot make a problem for ``part``, before their rays are cast.

    Casting the normal rays costs time in the number of fixels times the
    number of boundary segments, so the count is checked first.

    Raises
    ------
    InvalidInputError
        Not exactly one fixel per degree of freedom (``field``), or a position
        or friction out of range (``fixels[i].position``, ``fixels[i].friction``).

    """
    count, dof = len(fixels), part.dof
    if count != dof:
        raise InvalidInputError(
            f'a {part.kind} part has {dof} degrees of freedom and needs exactly {dof} fixels '
            f'(one for each of its {dof} contacts), got {count}', field=field)
    _check_fixel_values(fixels)


def _within(arrays: Sequence[np.ndarray], limit: float) -> bool:
    """
    Return whether every entry of the small float ``arrays`` has magnitude <= ``limit``.

    The common case of :func:`check_magnitude` over a few 2-vectors in plain floats;
    False for a NaN, so that the callers' per-field checks then decide and name the field.
    """
    return all(abs(v) <= limit for arr in arrays for v in arr.tolist())


def _check_fixel_values(fixels: Sequence['Fixel']) -> None:
    if _within([f.position for f in fixels], MAX_MAGNITUDE) and \
            all(abs(f.friction) <= MAX_FRICTION for f in fixels):
        return
    for fixel in fixels:
        check_magnitude(fixel.position, f'{fixel.name}.position')
        check_magnitude(fixel.friction, f'{fixel.name}.friction', MAX_FRICTION)


def check_part(part: 'Part') -> None:
    """
    Refuse a part whose numbers are out of the ranges the solvers handle.

    Raises
    ------
    InvalidInputError
        ``part.mass``, ``part.inertia`` outside :data:`MASS_RANGE`,
        :data:`INERTIA_RANGE`; ``part.velocity``, ``part.pose`` (position) or
        ``part.boundary.points`` above :data:`MAX_MAGNITUDE`.

    """
    check_range(part.mass, 'part.mass', *MASS_RANGE)
    if part.kind == 'body':
        check_range(part.inertia, 'part.inertia', *INERTIA_RANGE)
    if not _within([part.velocity, part.pose[:2]], MAX_MAGNITUDE):
        check_magnitude(part.velocity, 'part.velocity')
        check_magnitude(part.pose[:2], 'part.pose')
    if part.boundary is not None:
        _check_boundary(part.boundary)


@functools.lru_cache(maxsize=64)
def _check_boundary(boundary: Any) -> None:
    """
    Refuse boundary points above :data:`MAX_MAGNITUDE` (``part.boundary.points``).

    Memoised on the boundary (it hashes its points), which does not depend on the
    pose: a node replanning every new pose checks its points once.  A refused
    boundary raises every time (an exception is not memoised).
    """
    check_magnitude(boundary.points, 'part.boundary.points')


def check_limits(scenario: 'Scenario') -> None:
    """
    Refuse a scenario whose numbers are out of the ranges the solvers handle.

    Called by :meth:`seating_planner.planner.Planner.plan`; every value of a
    validated scenario is finite, but values like 1e300 overflow the solvers.

    Raises
    ------
    InvalidInputError
        Naming the field: the part (:func:`check_part`), the time step
        (:data:`TIME_STEP_RANGE`), a contact's point, gap or friction, a
        fixel, or the pusher friction (:data:`MAX_FRICTION`).

    """
    problem = scenario.problem
    check_part(problem.part)
    check_range(problem.time_step, 'time_step', *TIME_STEP_RANGE)
    contacts = problem.contacts
    if not (_within([c.point for c in contacts], MAX_MAGNITUDE) and all(
            abs(c.gap) <= MAX_MAGNITUDE and abs(c.friction) <= MAX_FRICTION for c in contacts)):
        for contact in contacts:
            check_magnitude(contact.point, f'{contact.name}.point')
            check_magnitude(contact.gap, f'{contact.name}.gap')
            check_magnitude(contact.friction, f'{contact.name}.friction', MAX_FRICTION)
    _check_fixel_values(scenario.fixels)
    check_magnitude(scenario.pusher.friction, 'pusher.friction', MAX_FRICTION)
