"""
Whole-part and whole-scenario range checks, once per plan (:func:`check_limits`).

The per-value conversions and the limits they use are :mod:`seating_planner.checks`.
"""

import functools
from typing import Any, Sequence, TYPE_CHECKING

import numpy as np
from seating_planner.checks import (
    check_magnitude, check_range, INERTIA_RANGE, MASS_RANGE, MAX_FRICTION, MAX_MAGNITUDE,
    TIME_STEP_RANGE)
from seating_planner.errors import InvalidInputError

if TYPE_CHECKING:  # pragma: no cover
    from seating_planner.dynamics.model import Fixel, Part
    from seating_planner.input.scenario import Scenario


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
