"""
Push points and the push region: library results <-> ``PushPoint`` and the region arrays.

The library's push points (``seating_planner`` ranking) and region pieces
(``PushRegionResult.pieces``) are read by attribute, so any object with the
documented fields converts.  The way back gives :class:`PushPointFields` and
:class:`RegionPiece`: exactly the fields a message carries (the library's
push point also holds its 3-D impulse, which the message does not).  The
verification fields (execution, force, hold_time, success figures, outcome,
source) convert both ways; a 2-D force travels as a ``Vector3`` with z = 0.
"""

from dataclasses import dataclass
from typing import Any, Iterable, Optional, Sequence, Tuple

import numpy as np
from seating_planner.errors import InvalidInputError
from seating_planner_interfaces.msg import PushPoint as PushPointMsg
from seating_planner_interfaces.msg import SeatingPlan

from ._arrays import from_array, to_double_array, to_uint32_array, to_uint8_array

#: Region status of the library -> message constant.
REGION_CODES = {
    'out': SeatingPlan.REGION_OUT,
    'in': SeatingPlan.REGION_IN,
    'partial': SeatingPlan.REGION_PARTIAL,
}
REGION_NAMES = {code: name for name, code in REGION_CODES.items()}

SCALAR_FIELDS = ('tau', 'min_impulse', 'max_impulse', 'angular_margin', 'magnitude_tolerance',
                 'position_tolerance', 'score', 'certain_min_impulse', 'certain_max_impulse')
#: Float fields of the verification (NaN when unverified).
VERIFY_FIELDS = ('hold_time', 'success_rate', 'success_lower')
#: String fields of the verification.
TEXT_FIELDS = ('execution', 'outcome', 'source')


@dataclass(frozen=True)
class PushPointFields:
    """
    The content of a ``PushPoint`` message in library units (fixture frame).

    Attributes
    ----------
    position, direction : numpy.ndarray
        ``(2,)`` point [m] and unit push direction.
    segment : int
    tau, min_impulse, max_impulse, angular_margin, magnitude_tolerance,
    position_tolerance, score : float
        As documented in ``PushPoint.msg`` (``max_impulse`` inf when unbounded).
    impulse : numpy.ndarray
        ``(3,)`` recommended impulse.
    certainty : str
        ``'unchecked'``, ``'certain'``, ``'ambiguous'`` or ``'fails'``.
    certain_min_impulse, certain_max_impulse : float
        NaN when unchecked or never certain.
    execution : str
        ``'hold'`` or ``'strike'``.
    force : numpy.ndarray
        ``(2,)`` force to hold [N], fixture frame; NaN for a strike push.
    hold_time, success_rate, success_lower : float
        [s], [-], [-]; NaN when unverified.
    rollouts : int
        Rollouts of the verification (0: unverified).
    outcome, source : str
        As documented in ``PushPoint.msg``.

    """

    position: np.ndarray
    direction: np.ndarray
    segment: int
    tau: float
    min_impulse: float
    max_impulse: float
    angular_margin: float
    magnitude_tolerance: float
    position_tolerance: float
    score: float
    impulse: np.ndarray
    certainty: str
    certain_min_impulse: float
    certain_max_impulse: float
    execution: str
    force: np.ndarray
    hold_time: float
    success_rate: float
    success_lower: float
    rollouts: int
    outcome: str
    source: str


@dataclass(frozen=True)
class RegionPiece:
    """One piece of the push region: segment, ``[tau0, tau1]``, status ('in', 'out', 'partial')."""

    segment: int
    tau0: float
    tau1: float
    status: str


def push_point_to_msg(point: Any, msg: Optional[PushPointMsg] = None) -> PushPointMsg:
    """
    Return (or fill) a ``PushPoint`` message for a library push point.

    Parameters
    ----------
    point : object
        With ``position`` and ``direction`` ``(2,)``, ``segment``, ``tau``,
        ``min_impulse``, ``max_impulse`` (inf: unbounded), ``angular_margin``,
        ``magnitude_tolerance``, ``position_tolerance``, ``score``, ``impulse``
        ``(3,)``, ``certainty``, ``certain_min_impulse``, ``certain_max_impulse``,
        and the verification fields ``execution``, ``force`` ``(2,)`` [N],
        ``hold_time``, ``success_rate``, ``success_lower``, ``rollouts``,
        ``outcome`` and ``source`` (:class:`seating_planner.pushing.ranking.PushPoint`).
    msg : seating_planner_interfaces.msg.PushPoint, optional
        Filled in place when given.

    Returns
    -------
    seating_planner_interfaces.msg.PushPoint

    """
    fields = _push_point_fields(point)
    if msg is None:
        msg = PushPointMsg(**fields)        # each field set once, by the generated constructor
    else:
        for name, value in fields.items():
            setattr(msg, name, value)
    # Field by field into the nested messages (cheaper than new Point/Vector3 objects).
    pos, direction, force = point.position, point.direction, point.force
    vector = msg.position
    vector.x, vector.y, vector.z = float(pos[0]), float(pos[1]), 0.0
    vector = msg.direction
    vector.x, vector.y, vector.z = float(direction[0]), float(direction[1]), 0.0
    vector = msg.force
    vector.x, vector.y, vector.z = float(force[0]), float(force[1]), 0.0
    return msg


def _push_point_fields(point: Any) -> dict:
    """Return the ``PushPoint`` message fields of a library push point but the nested ones."""
    return dict(
        segment=int(point.segment), tau=float(point.tau), min_impulse=float(point.min_impulse),
        max_impulse=float(point.max_impulse), angular_margin=float(point.angular_margin),
        magnitude_tolerance=float(point.magnitude_tolerance),
        position_tolerance=float(point.position_tolerance), score=float(point.score),
        impulse=np.asarray(point.impulse, dtype=np.float64), certainty=str(point.certainty),
        certain_min_impulse=float(point.certain_min_impulse),
        certain_max_impulse=float(point.certain_max_impulse), execution=str(point.execution),
        hold_time=float(point.hold_time), success_rate=float(point.success_rate),
        success_lower=float(point.success_lower), rollouts=int(point.rollouts),
        outcome=str(point.outcome), source=str(point.source))


def push_point_from_msg(msg: PushPointMsg) -> PushPointFields:
    """Return the fields of a ``PushPoint`` message (position and direction as ``(2,)`` arrays)."""
    position = np.array([msg.position.x, msg.position.y])
    direction = np.array([msg.direction.x, msg.direction.y])
    impulse = np.array(msg.impulse, dtype=float)
    force = np.array([msg.force.x, msg.force.y])
    for arr in (position, direction, impulse, force):
        arr.setflags(write=False)
    return PushPointFields(position=position, direction=direction, segment=int(msg.segment),
                           impulse=impulse, certainty=str(msg.certainty), force=force,
                           rollouts=int(msg.rollouts),
                           **{name: float(getattr(msg, name))
                              for name in SCALAR_FIELDS + VERIFY_FIELDS},
                           **{name: str(getattr(msg, name)) for name in TEXT_FIELDS})


def push_points_to_msgs(points: Iterable[Any]) -> list:
    """Return ``PushPoint`` messages for library push points, in the same (ranked) order."""
    return [push_point_to_msg(p) for p in points]


def region_to_msg(push_region: Any, msg) -> Any:
    """
    Fill the region arrays of a ``SeatingPlan`` or ``PlanSeating.Response``.

    Parameters
    ----------
    push_region : object or None
        With ``pieces``: each with ``segment``, ``tau0``, ``tau1`` and
        ``status`` in {'in', 'out', 'partial'}; None gives empty arrays.
    msg : SeatingPlan or PlanSeating.Response
        Filled in place.

    Returns
    -------
    The message.

    Raises
    ------
    InvalidInputError
        An unknown piece status.

    """
    pieces: Sequence[Any] = () if push_region is None else tuple(push_region.pieces)
    try:
        codes = [REGION_CODES[str(p.status)] for p in pieces]
    except KeyError as exc:
        raise InvalidInputError(f'unknown region status {exc.args[0]!r}',
                                field='push_region.pieces') from None
    msg.region_segment = to_uint32_array([int(p.segment) for p in pieces])
    msg.region_tau0 = to_double_array([float(p.tau0) for p in pieces])
    msg.region_tau1 = to_double_array([float(p.tau1) for p in pieces])
    msg.region_status = to_uint8_array(codes)
    return msg


def region_from_msg(msg) -> Tuple[RegionPiece, ...]:
    """
    Return the pieces of the region arrays of a ``SeatingPlan`` or ``PlanSeating.Response``.

    Raises
    ------
    InvalidInputError
        Arrays of different lengths or an unknown status code.

    """
    segment = from_array(msg.region_segment, np.uint32, 'region_segment')
    tau0 = from_array(msg.region_tau0, np.float64, 'region_tau0')
    tau1 = from_array(msg.region_tau1, np.float64, 'region_tau1')
    status = from_array(msg.region_status, np.uint8, 'region_status')
    if not len(segment) == len(tau0) == len(tau1) == len(status):
        raise InvalidInputError(
            f'region arrays of different lengths ({len(segment)}, {len(tau0)}, {len(tau1)}, '
            f'{len(status)})', field='region_segment')
    unknown = [int(s) for s in status if int(s) not in REGION_NAMES]
    if unknown:
        raise InvalidInputError(f'unknown region status code {unknown[0]}',
                                field='region_status')
    return tuple(RegionPiece(int(s), float(t0), float(t1), REGION_NAMES[int(c)])
                 for s, t0, t1, c in zip(segment, tau0, tau1, status))
