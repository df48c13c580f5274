r"""
The pymunk cross-check: a push replayed in an independent rigid-body engine.

pymunk (Chipmunk2D, optional: ``pip install .[verify]``) is imported inside
:func:`simulate_pymunk` only. How its contact model differs from the paper's: doc/theory.md
(verify_engine).
"""

from dataclasses import dataclass
import time
from typing import List, Optional, Sequence

import numpy as np

from seating_planner.errors import InvalidInputError
from seating_planner.model import as_scalar, as_vector, Fixel, Part
from seating_planner.multistep import _check_part, fixel_state, PROFILES, seating_tolerance

#: Fixel circle radius, times the part size.
FIXEL_RADIUS_RTOL = 1e-3

#: Samples per B-spline segment of the polyline given to pymunk.
BSPLINE_SAMPLES = 16


@dataclass(frozen=True)
class EngineResult:
    """
    Outcome of :func:`simulate_pymunk`.

    Attributes
    ----------
    pose : numpy.ndarray
        ``(3,)`` pose at time h.
    velocity : numpy.ndarray
        ``(3,)`` velocity at time h.
    poses : numpy.ndarray
        ``(steps + 1, 3)`` pose after each engine step.
    gaps : numpy.ndarray
        ``(k,)`` gap of each fixel at time h (our geometry; negative:
        penetration, NaN: the ray misses).
    seated : bool
        Every fixel meets the part and every gap is at most ``tol``.
    tol : float
        Seating tolerance [m].
    steps : int
        Engine steps.
    elapsed : float
        Wall time [s].

    """

    pose: np.ndarray
    velocity: np.ndarray
    poses: np.ndarray
    gaps: np.ndarray
    seated: bool
    tol: float
    steps: int
    elapsed: float


def _is_convex(points: np.ndarray) -> bool:
    """Whether a counter-clockwise polygon is convex (every turn left or straight)."""
    d1 = np.roll(points, -1, axis=0) - points
    d2 = np.roll(points, -2, axis=0) - np.roll(points, -1, axis=0)
    turn = d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]
    return bool(np.all(turn >= -1e-12 * float(np.abs(points).max()) ** 2))


def convex_pieces(boundary, tolerance: Optional[float] = None) -> List[np.ndarray]:
    """
    Split the boundary into convex polygons for pymunk (part frame).

    A convex polygon is kept whole; a non-convex polygon, or the polyline of a
    B-spline boundary (:data:`BSPLINE_SAMPLES` points per segment), is split by
    ``pymunk.autogeometry.convex_decomposition``.

    Parameters
    ----------
    boundary : seating_planner.geometry.Boundary
        The part boundary.
    tolerance : float, optional
        Decomposition tolerance [m]; default ``1e-4 * boundary.scale``.

    Returns
    -------
    list of numpy.ndarray
        Each ``(m, 2)``, counter-clockwise.

    """
    if boundary.kind == 'polygon':
        ring = np.asarray(boundary.points, dtype=float)
    else:
        ring = boundary.polyline(BSPLINE_SAMPLES)[:-1]
    if _is_convex(ring):
        return [ring]
    from pymunk.autogeometry import convex_decomposition

    tol = 1e-4 * boundary.scale if tolerance is None else float(tolerance)
    closed = [tuple(map(float, p)) for p in ring] + [tuple(map(float, ring[0]))]
    hulls = convex_decomposition(closed, tol)
    return [np.array([(v.x, v.y) for v in hull], dtype=float) for hull in hulls]


def simulate_pymunk(part: Part, fixels: Sequence[Fixel], p_ext, h: float, steps: int = 2000,
                    tol: Optional[float] = None, profile: str = 'constant',
                    iterations: int = 50, fixel_radius: Optional[float] = None,
                    slop: Optional[float] = None) -> EngineResult:
    r"""
    Simulate the push in pymunk and say whether the part is seated at time h.

    The part is a dynamic body with the part's mass and inertia at its pose
    and velocity, its shape the convex pieces of the boundary
    (:func:`convex_pieces`), elasticity 0, friction 1.  Fixel i is a static
    circle of radius :math:`\rho` centred at :math:`f_i - \rho \hat n_i`
    (its surface touches the fixel point), elasticity 0, friction
    :math:`\mu_i`.  No gravity, no damping.  With the ``'constant'`` profile
    the force and moment :math:`p_{ext} / h` act during every one of the
    ``steps`` steps of :math:`h / \text{steps}`; with ``'impulse'`` the
    velocity jumps by :math:`M^{-1} p_{ext}` at the start (as in
    :func:`seating_planner.multistep.simulate_multistep`).

    Parameters
    ----------
    part : Part
        A body with a boundary.
    fixels : sequence of Fixel
        The fixels.
    p_ext : array_like
        ``(3,)`` impulse over the step [N s, N s, N m s].
    h : float
        Duration [s].
    steps : int
        Engine steps (>= 1).
    tol : float, optional
        Seating tolerance [m]; default ``1e-4 * part.boundary.scale``.
    profile : str
        ``'constant'`` or ``'impulse'``.
    iterations : int
        Chipmunk solver iterations per step.
    fixel_radius : float, optional
        Default ``1e-3 * part.boundary.scale``.
    slop : float, optional
        ``collision_slop`` [m]; default ``tol / 10``.

    Returns
    -------
    EngineResult

    Raises
    ------
    InvalidInputError
        Bad arguments.
    ImportError
        pymunk is not installed.

    """
    import pymunk

    start = time.perf_counter()
    fixels = _check_part(part, fixels)
    p = np.array(as_vector(p_ext, 3, 'p_ext'))
    h = as_scalar(h, 'h', minimum=0.0, strict=True)
    if isinstance(steps, bool) or int(steps) != steps or steps < 1:
        raise InvalidInputError(f'must be an integer >= 1, got {steps!r}', field='steps')
    if profile not in PROFILES:
        raise InvalidInputError(f'must be one of {", ".join(PROFILES)}, got {profile!r}',
                                field='profile')
    steps = int(steps)
    tol = seating_tolerance(part, tol)
    scale = float(part.boundary.scale)
    radius = FIXEL_RADIUS_RTOL * scale if fixel_radius is None else float(fixel_radius)

    space = pymunk.Space()
    space.gravity = (0.0, 0.0)
    space.iterations = int(iterations)
    space.collision_slop = tol / 10.0 if slop is None else float(slop)
    body = pymunk.Body(float(part.mass), float(part.inertia))
    body.position = (float(part.pose[0]), float(part.pose[1]))
    body.angle = float(part.pose[2])
    body.velocity = (float(part.velocity[0]), float(part.velocity[1]))
    body.angular_velocity = float(part.velocity[2])
    shapes = []
    for piece in convex_pieces(part.boundary):
        shape = pymunk.Poly(body, [tuple(map(float, v)) for v in piece], radius=0.0)
        shape.elasticity = 0.0
        shape.friction = 1.0
        shapes.append(shape)
    space.add(body, *shapes)
    for f in fixels:
        centre = np.asarray(f.position) - radius * np.asarray(f.normal)
        circle = pymunk.Circle(space.static_body, radius, offset=tuple(map(float, centre)))
        circle.elasticity = 0.0
        circle.friction = float(f.friction)
        space.add(circle)

    dt = h / steps
    force, torque = p[:2] / h, float(p[2]) / h
    if profile == 'impulse':
        body.velocity = (body.velocity.x + p[0] / part.mass, body.velocity.y + p[1] / part.mass)
        body.angular_velocity = body.angular_velocity + p[2] / part.inertia
    poses = [np.array(part.pose, dtype=float)]
    for _ in range(steps):
        if profile == 'constant':
            body.force = (float(force[0]), float(force[1]))
            body.torque = torque
        space.step(dt)
        poses.append(np.array([body.position.x, body.position.y, body.angle]))
    pose = poses[-1]
    velocity = np.array([body.velocity.x, body.velocity.y, body.angular_velocity])
    state = fixel_state(part.boundary, pose, fixels)
    seated = bool(np.all(state.hit) and np.all(state.gaps <= tol))
    poses = np.array(poses)
    for arr in (pose, velocity, poses, state.gaps):
        arr.setflags(write=False)
    return EngineResult(pose=pose, velocity=velocity, poses=poses, gaps=state.gaps,
                        seated=seated, tol=tol, steps=steps,
                        elapsed=time.perf_counter() - start)
