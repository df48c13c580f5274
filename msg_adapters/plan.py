"""
Plans: :class:`seating_planner.planner.PlanResult` and library errors <-> result messages.

``SeatingPlan`` and ``PlanSeating.Response`` share their result fields, so the
functions here fill either.  Status codes: a result with status ``'ok'`` is
``STATUS_OK``, ``'no_push_region'`` is ``STATUS_NO_PUSH_REGION`` (the impulse
sets are still filled), ``'no_robust_push'`` is ``STATUS_NO_ROBUST_PUSH`` (the
push points are still listed); errors map by type (:func:`status_for_error`).  On an
error every result field is reset: both sets empty, the least-effort impulse
NaN, no push points, no region.
"""

from dataclasses import dataclass
import math
from typing import Tuple

import numpy as np
from seating_planner.errors import (
    DegenerateFixtureError, InvalidInputError, NoPushRegionError, SeatingPlannerError)
from seating_planner.sets.polyhedra import ImpulseSet
from seating_planner_interfaces.msg import SeatingPlan

from .impulse_set import empty_impulse_set_msg, impulse_set_from_msg, impulse_set_to_msg
from .push import (
    push_point_from_msg, push_points_to_msgs, PushPointFields, region_from_msg, region_to_msg,
    RegionPiece)

STATUS_OK = SeatingPlan.STATUS_OK
STATUS_NO_INPUT = SeatingPlan.STATUS_NO_INPUT
STATUS_INVALID_INPUT = SeatingPlan.STATUS_INVALID_INPUT
STATUS_DEGENERATE_FIXTURE = SeatingPlan.STATUS_DEGENERATE_FIXTURE
STATUS_NO_PUSH_REGION = SeatingPlan.STATUS_NO_PUSH_REGION
STATUS_STALE_INPUT = SeatingPlan.STATUS_STALE_INPUT
STATUS_NO_ROBUST_PUSH = SeatingPlan.STATUS_NO_ROBUST_PUSH
STATUS_INTERNAL_ERROR = SeatingPlan.STATUS_INTERNAL_ERROR

#: PlanResult.status -> status code.
RESULT_STATUS = {'ok': STATUS_OK, 'no_push_region': STATUS_NO_PUSH_REGION,
                 'no_robust_push': STATUS_NO_ROBUST_PUSH}

STATUS_NAMES = {
    STATUS_OK: 'OK', STATUS_NO_INPUT: 'NO_INPUT', STATUS_INVALID_INPUT: 'INVALID_INPUT',
    STATUS_DEGENERATE_FIXTURE: 'DEGENERATE_FIXTURE', STATUS_NO_PUSH_REGION: 'NO_PUSH_REGION',
    STATUS_STALE_INPUT: 'STALE_INPUT', STATUS_NO_ROBUST_PUSH: 'NO_ROBUST_PUSH',
    STATUS_INTERNAL_ERROR: 'INTERNAL_ERROR',
}


@dataclass(frozen=True)
class PlanFields:
    """
    The result fields of a ``SeatingPlan`` or ``PlanSeating.Response`` in library types.

    Attributes
    ----------
    status : int
    message : str
    seating_set, stable_seating_set : seating_planner.sets.polyhedra.ImpulseSet
    min_effort_impulse : numpy.ndarray
        ``(3,)``.
    push_points : tuple of PushPointFields
        Best first.
    region : tuple of RegionPiece
    planning_time : float
        [s].
    time_budget_reached : bool
        The planning time budget ran out (the result is partial, see ``message``).
    verified : bool
        The push points were verified in time-resolved simulation.

    """

    status: int
    message: str
    seating_set: ImpulseSet
    stable_seating_set: ImpulseSet
    min_effort_impulse: np.ndarray
    push_points: Tuple[PushPointFields, ...]
    region: Tuple[RegionPiece, ...]
    planning_time: float
    time_budget_reached: bool = False
    verified: bool = False


def status_name(status: int) -> str:
    """Return the name of a status code (``'OK'``, ``'NO_INPUT'``, ...)."""
    return STATUS_NAMES.get(int(status), f'UNKNOWN({int(status)})')


def status_for_error(exc: BaseException) -> int:
    """
    Return the status code of an exception raised while planning.

    ``InvalidInputError`` (and its ``ScenarioError``, ``GeometryError``
    subclasses) is ``STATUS_INVALID_INPUT``, ``DegenerateFixtureError``
    ``STATUS_DEGENERATE_FIXTURE``, ``NoPushRegionError`` ``STATUS_NO_PUSH_REGION``;
    everything else (``SolverError``, unexpected exceptions) is
    ``STATUS_INTERNAL_ERROR``.
    """
    if isinstance(exc, InvalidInputError):
        return STATUS_INVALID_INPUT
    if isinstance(exc, DegenerateFixtureError):
        return STATUS_DEGENERATE_FIXTURE
    if isinstance(exc, NoPushRegionError):
        return STATUS_NO_PUSH_REGION
    return STATUS_INTERNAL_ERROR


def error_message(exc: BaseException) -> str:
    """Return the one-line message of an exception (``field: message`` for library errors)."""
    if isinstance(exc, SeatingPlannerError):
        return str(exc)
    return f'{type(exc).__name__}: {exc}'


def plan_to_msg(result, msg):
    """
    Fill the result fields of ``msg`` from a library plan.

    Parameters
    ----------
    result : seating_planner.planner.PlanResult
        The plan (``verified`` and ``verification_cancelled`` read too).
    msg : SeatingPlan or PlanSeating.Response
        Filled in place (``planning_time`` and the header are left alone).

    Returns
    -------
    The message.

    Raises
    ------
    InvalidInputError
        An unknown result status or region status, or a set that is not 3-D.

    """
    if result.status not in RESULT_STATUS:
        raise InvalidInputError(f'unknown plan status {result.status!r}', field='status')
    msg.status = RESULT_STATUS[result.status]
    reached = bool(result.time_budget_reached)
    msg.time_budget_reached = reached
    msg.verified = bool(result.verified)
    # A plan cut short (time budget, or a verification stopped early) says so, even when OK;
    # a verified plan says what the verification found.
    said = reached or msg.verified or bool(result.verification_cancelled)
    msg.message = '' if result.status == 'ok' and not said else str(result.message)
    impulse_set_to_msg(result.seating.seating_set, msg.seating_set)
    impulse_set_to_msg(result.seating.stable_seating_set, msg.stable_seating_set)
    msg.min_effort_impulse = np.array(result.min_effort.impulse, dtype=np.float64)
    msg.push_points = push_points_to_msgs(result.push_points or ())
    region_to_msg(result.push_region, msg)
    return msg


def error_to_msg(status: int, message: str, msg):
    """Fill ``msg`` with an error status and message, and reset every result field."""
    msg.status = int(status)
    msg.message = str(message)
    msg.time_budget_reached = False
    msg.verified = False
    empty_impulse_set_msg(msg.seating_set)
    empty_impulse_set_msg(msg.stable_seating_set)
    msg.min_effort_impulse = np.full(3, math.nan)
    msg.push_points = []
    region_to_msg(None, msg)
    return msg


def plan_from_msg(msg) -> PlanFields:
    """Return the result fields of a ``SeatingPlan`` or ``PlanSeating.Response``, library types."""
    impulse = np.array(msg.min_effort_impulse, dtype=np.float64)
    impulse.setflags(write=False)
    return PlanFields(
        status=int(msg.status), message=str(msg.message),
        seating_set=impulse_set_from_msg(msg.seating_set, 'seating_set'),
        stable_seating_set=impulse_set_from_msg(msg.stable_seating_set, 'stable_seating_set'),
        min_effort_impulse=impulse,
        push_points=tuple(push_point_from_msg(p) for p in msg.push_points),
        region=region_from_msg(msg), planning_time=float(msg.planning_time),
        time_budget_reached=bool(msg.time_budget_reached), verified=bool(msg.verified))
