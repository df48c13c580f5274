r"""
The robot's pushing tip and the line it moves along: its shape, and where it first meets the part.

A sensorless push moves the tip along a line fixed in the fixture frame,
planned at the part's nominal start pose; the part meets the tip wherever it
really is.  This module holds the tip's settings (:class:`TipConfig`) and the
plane geometry of a line: the first contact of the swept tip with the part's
outline and with the fixels at the nominal pose (:func:`sweep`), whether the
line reaches the planned point unblocked, and where the tip starts
(:func:`plan_line`).  The physics is in :mod:`seating_planner.execution.mujoco_model`;
see ``doc/verification.md``.
"""

from dataclasses import dataclass
import math
from typing import Optional, Sequence

import numpy as np

from seating_planner.checks import as_scalar, check_range
from seating_planner.errors import InvalidInputError

#: Tip shapes: a disc (a finger, a peg, a ball-ended rod), a flat plate whose face is
#: normal to the push direction, and today's model of a force glued to a point of the part.
TIP_SHAPES = ('round', 'flat', 'applied_force')
#: Default round-tip radius and flat-plate width, times the part size.
DEFAULT_RADIUS_RTOL = 0.01
DEFAULT_WIDTH_RTOL = 0.25
#: Thickness of a flat plate along the push, times the part size.
PLATE_THICKNESS_RTOL = 0.01
#: Radius of a fixel (a disc in the sweep, a sphere in the MuJoCo model), times the part size.
FIXEL_RADIUS_RTOL = 1e-3
#: Default approach speed limit, times the part size per second.
DEFAULT_SPEED_RTOL = 0.25
#: The tip starts this far clear of the part at the nominal pose: CLEARANCE_FACTOR times
#: the farthest the pose uncertainty can move a point of the part, plus CLEARANCE_RTOL
#: times the part size.
CLEARANCE_FACTOR = 1.5
CLEARANCE_RTOL = 0.01
#: A line is the planned push when the tip first meets the part near the planned point:
#: a round tip within twice its radius plus REACH_RTOL times the part size; a plate
#: within half its width plus PLATE_REACH_RTOL times the part size (a plate may bridge a
#: shallow dent and touch on both sides of the point: a push with two contacts).
REACH_RTOL = 2e-3
PLATE_REACH_RTOL = 0.02


@dataclass(frozen=True)
class TipConfig:
    """
    The robot's tip (section ``pusher.tip:``).

    Parameters
    ----------
    shape : str
        ``'round'``: a disc of ``radius`` [m]; ``'flat'``: a plate of ``width`` [m]
        across the line, its face normal to the push direction; ``'applied_force'``:
        a force fixed to a point of the part, turning with it (a robot that knows the
        pose error; kept for comparison).
    radius, width : float or None
        [m] > 0; None: :data:`DEFAULT_RADIUS_RTOL` / :data:`DEFAULT_WIDTH_RTOL` times
        the part size.

    """

    shape: str = 'round'
    radius: Optional[float] = None
    width: Optional[float] = None

    def __post_init__(self) -> None:
        """Validate the fields."""
        if not isinstance(self.shape, str) or self.shape not in TIP_SHAPES:
            raise InvalidInputError(f'must be one of {", ".join(TIP_SHAPES)}, got '
                                    f'{self.shape!r}', field='pusher.tip.shape')
        for name, used in (('radius', 'round'), ('width', 'flat')):
            value = getattr(self, name)
            if value is None:
                continue
            if self.shape != used:
                raise InvalidInputError(f'only a {used} tip has a {name}',
                                        field=f'pusher.tip.{name}')
            value = as_scalar(value, f'pusher.tip.{name}', minimum=0.0, strict=True)
            check_range(value, f'pusher.tip.{name}', 0.0, 1e3)
            object.__setattr__(self, name, value)

    @property
    def physical(self) -> bool:
        """Return True for a tip that is a body of its own (round or flat)."""
        return self.shape != 'applied_force'

    def size_for(self, part_size: float) -> float:
        """Return the radius (round) or width (flat) [m] for a part of this size."""
        if self.shape == 'round':
            return self.radius if self.radius is not None else DEFAULT_RADIUS_RTOL * part_size
        if self.shape == 'flat':
            return self.width if self.width is not None else DEFAULT_WIDTH_RTOL * part_size
        return 0.0

    def describe(self, part_size: float) -> str:
        """Return the tip in words, e.g. ``'round tip, radius 15 mm'``."""
        if self.shape == 'round':
            return f'round tip, radius {self.size_for(part_size) * 1e3:.3g} mm'
        if self.shape == 'flat':
            return f'flat plate, width {self.size_for(part_size) * 1e3:.3g} mm'
        return 'force applied at a point of the part'


@dataclass(frozen=True)
class Line:
    """
    A push line at the nominal pose, fixture frame.

    Attributes
    ----------
    start : numpy.ndarray
        ``(2,)`` where the tip's reference point starts (a round tip: its centre; a
        plate: the centre of its front face) [m].
    direction : numpy.ndarray
        ``(2,)`` unit push direction, fixed in the fixture frame.
    contact : float
        Travel [m] from ``start`` to the first contact with the part at the nominal pose.
    blocked : str
        ``''`` when the tip reaches the planned point first; otherwise why not
        (``'fixel 2'``, ``'part'``: another part of the outline first, ``'misses'``).

    """

    start: np.ndarray
    direction: np.ndarray
    contact: float
    blocked: str


def _frame(direction: np.ndarray):
    d = np.asarray(direction, dtype=float)
    d = d / np.linalg.norm(d)
    return d, np.array([-d[1], d[0]])


def sweep(shape: str, size: float, point: np.ndarray, direction: np.ndarray,
          outline: np.ndarray, circles: Sequence = ()) -> tuple:
    r"""
    Return where a tip sweeping along a line first meets a polygon and each circle.

    The tip's reference point moves along :math:`p + t\hat d`, from
    :math:`t = -\infty`.  A round tip is a disc of radius ``size`` centred there;
    a flat plate is the segment of width ``size`` across the line through it
    (its front face).

    Parameters
    ----------
    shape : str
        ``'round'`` or ``'flat'``.
    size : float
        Radius or width [m].
    point, direction : numpy.ndarray
        ``(2,)`` the line (any point of it; direction need not be unit).
    outline : numpy.ndarray
        ``(n, 2)`` closed polygon (fixture frame).
    circles : sequence of (centre, radius)
        Obstacles (the fixels).

    Returns
    -------
    (float, numpy.ndarray, list of float)
        First contact travel t with the polygon (inf: never), the polygon point
        touched, and the first contact travel with each circle (inf: never).

    """
    d, e = _frame(direction)
    p = np.asarray(point, dtype=float)
    rel = np.asarray(outline, dtype=float) - p
    u, v = rel @ d, rel @ e
    best_t, best_q = math.inf, None
    n = len(rel)
    half = 0.5 * size
    for i in range(n):
        j = (i + 1) % n
        for t, q in _segment_hits(shape, size, half, u[i], v[i], u[j], v[j]):
            if t < best_t:
                best_t, best_q = t, q
    hit = None if best_q is None else p + best_q[0] * d + best_q[1] * e
    times = []
    for centre, radius in circles:
        cu, cv = (np.asarray(centre, dtype=float) - p) @ d, \
            (np.asarray(centre, dtype=float) - p) @ e
        if shape == 'round':
            reach = size + radius
            times.append(cu - math.sqrt(reach * reach - cv * cv) if abs(cv) <= reach
                         else math.inf)
        else:
            side = abs(cv) - half
            if side <= 0.0:
                times.append(cu - radius)
            elif side <= radius:
                times.append(cu - math.sqrt(radius * radius - side * side))
            else:
                times.append(math.inf)
    return best_t, hit, times


def _segment_hits(shape, size, half, ua, va, ub, vb):
    """Yield (t, (u, v) of the touched point) of a tip sweeping against segment a-b."""
    for uq, vq in ((ua, va), (ub, vb)):             # the end points
        if shape == 'round':
            if abs(vq) <= size:
                yield uq - math.sqrt(size * size - vq * vq), (uq, vq)
        elif abs(vq) <= half:
            yield uq, (uq, vq)
    du, dv = ub - ua, vb - va
    if shape == 'round':
        length = math.hypot(du, dv)
        if length == 0.0:
            return
        # the disc touches the segment's interior when its centre is `size` from the line
        nu, nv = -dv / length, du / length
        if nu > 0.0:
            nu, nv = -nu, -nv                        # the normal facing the approaching tip
        if nu == 0.0:
            return
        # centre (t, 0) on the tip's side of the segment's line, `size` from it:
        # (t - ua) nu + (0 - va) nv = size
        t = ua + (size + va * nv) / nu
        foot_u, foot_v = t - size * nu, -size * nv
        lam = ((foot_u - ua) * du + (foot_v - va) * dv) / (length * length)
        if 0.0 <= lam <= 1.0:
            yield t, (foot_u, foot_v)
    else:
        for corner in (-half, half):                 # the plate's corners
            if dv != 0.0:
                lam = (corner - va) / dv
                if 0.0 <= lam <= 1.0:
                    yield ua + lam * du, (ua + lam * du, corner)


@dataclass(frozen=True)
class TipExecution:
    """
    A tip resolved for one part and one uncertainty: what the simulation needs.

    Attributes
    ----------
    shape : str
        ``'round'`` or ``'flat'``.
    size : float
        Radius or width [m].
    approach_speed : float
        Speed limit along the line [m/s].
    lateral_stiffness : float or None
        [N/m] across the line (None: rigid).
    reach : float
        How far the pose uncertainty can move a point of the part [m] (:func:`pose_reach`).

    """

    shape: str
    size: float
    approach_speed: float
    lateral_stiffness: Optional[float]
    reach: float


def tip_execution(pusher, mode: str, part_size: float, outline_part_frame: np.ndarray,
                  pose_uncertainty: Sequence[float]) -> Optional[TipExecution]:
    """
    Return the tip of ``pusher`` (a :class:`seating_planner.input.scenario.PusherConfig`) resolved.

    None for ``applied_force`` (the push is a force fixed to the part).
    """
    tip = pusher.tip_for(mode)
    if not tip.physical:
        return None
    speed = pusher.approach_speed if pusher.approach_speed is not None else \
        DEFAULT_SPEED_RTOL * part_size
    return TipExecution(shape=tip.shape, size=tip.size_for(part_size), approach_speed=speed,
                        lateral_stiffness=pusher.lateral_stiffness,
                        reach=pose_reach(outline_part_frame, pose_uncertainty))


def plan_line(tip: TipExecution, part_size: float, point: np.ndarray, direction: np.ndarray,
              outline: np.ndarray, fixels: Sequence) -> Line:
    """
    Plan the tip's line through a planned push point, at the nominal pose.

    The line passes through ``point`` (the planned contact, fixture frame) along
    ``direction``.  The tip starts ``CLEARANCE_FACTOR * tip.reach + CLEARANCE_RTOL *
    part_size`` before its first contact with the part, ``tip.reach`` being how far
    the pose uncertainty can move a point of the part.  The line is blocked when a
    fixel is met before the part, or when the tip first meets the part away from
    the planned point (another edge is in the way).

    Parameters
    ----------
    tip : TipExecution
        Round or flat.
    part_size : float
        [m].
    point, direction : numpy.ndarray
        ``(2,)`` fixture frame.
    outline : numpy.ndarray
        ``(n, 2)`` the part's polygon at the nominal pose, fixture frame.
    fixels : sequence of Fixel
        Each a disc of :data:`FIXEL_RADIUS_RTOL` times the part size
        whose edge passes through the fixel point.

    Returns
    -------
    Line

    """
    d, _ = _frame(direction)
    size = tip.size
    if tip.shape == 'round':
        # the centre's line passes through the point pushed when the disc first touches it
        origin = np.asarray(point, dtype=float) - size * d
    else:
        origin = np.asarray(point, dtype=float)
    radius = FIXEL_RADIUS_RTOL * part_size
    circles = [(np.asarray(f.position) - radius * np.asarray(f.normal), radius) for f in fixels]
    t_part, hit, t_fixels = sweep(tip.shape, size, origin, d, outline, circles)
    clearance = CLEARANCE_FACTOR * tip.reach + CLEARANCE_RTOL * part_size
    start = origin + (t_part - clearance) * d if math.isfinite(t_part) else origin
    blocked = ''
    tol = REACH_RTOL * part_size + (2.0 * size if tip.shape == 'round' else 0.0)
    if not math.isfinite(t_part):
        blocked = 'misses'
    else:
        for k, t in enumerate(t_fixels):
            if t_part - clearance <= t <= t_part + tol:
                blocked = f'fixel {k + 1}'
                break
        if not blocked:
            far = float(np.linalg.norm(hit - np.asarray(point, dtype=float)))
            if tip.shape == 'flat':
                tol = 0.5 * size + PLATE_REACH_RTOL * part_size
            if far > tol:
                blocked = 'part'
    return Line(start=start, direction=d, contact=clearance, blocked=blocked)


def pose_reach(outline_part_frame: np.ndarray, pose_uncertainty: Sequence[float]) -> float:
    """Return how far the pose uncertainty can move a point of the part [m]."""
    radius = float(np.max(np.linalg.norm(np.asarray(outline_part_frame, dtype=float), axis=1)))
    du = np.asarray(pose_uncertainty, dtype=float)
    return float(math.hypot(du[0], du[1]) + radius * abs(du[2]))
