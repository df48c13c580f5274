r"""
The one-step prediction resolved in time: N Stewart–Trinkle sub-steps with live contacts.

The planner's model (§2) takes one time step of length h: the impulse
:math:`p_{ext}` changes the velocity at :math:`t_\ell` and the part then moves
with :math:`\nu^{\ell+1}` for the whole step, contact impulses included.
:func:`simulate_multistep` checks that prediction with N sub-steps of
:math:`\delta = h / N`, each the same Stewart–Trinkle LCP (eqs 10–18), with
the contacts recomputed from the part's boundary and the fixels at every
sub-step (the fixel rays are cast against the moving boundary): gaps, contact
points, :math:`W_n` and :math:`W_t`.  A fixel whose ray misses the part at a
sub-step contributes no contact in that sub-step; a fixel that has entered
the part (the LCP keeps only the linearised gap non-negative) contributes a
negative gap, which the next LCP closes.

Two profiles of the external wrench are available:

* ``'constant'`` (the default): the wrench :math:`p_{ext} / h` acts during
  the whole step, so every sub-step receives :math:`p_{ext} / N`.  A part at
  rest then travels :math:`h M^{-1} p_{ext} (N + 1) / (2 N)` without
  contact, about half of what the one-step model assumes
  (:math:`h M^{-1} p_{ext}`, reached for N = 1 only): impulses near the apex of
  the seating set, which close the gaps just in time in one step, leave them
  open under a constant force.
* ``'impulse'``: all of :math:`p_{ext}` in the first sub-step (the one-step
  model's own assumption, a blow at :math:`t_\ell`); what remains is the
  difference made by resolving the contacts in time and by the true geometry.

The velocity and the pose are integrated as in eq (11),
:math:`q \leftarrow q + \delta\,\nu` (x, y and theta; the
orientation is a plain angle, no rotation composition).
"""

from dataclasses import dataclass
import time
from typing import Optional, Sequence, Tuple

import numpy as np

from seating_planner.dynamics.lcp import solve_lcp
from seating_planner.dynamics.lcp_solutions import all_lcp_solutions
from seating_planner.dynamics.model import (
    as_scalar, as_vector, contact_jacobians, Fixel, Part, Problem)
from seating_planner.errors import GeometryError, InvalidInputError, SolverError
from seating_planner.geometry import fixel_contacts, ray_hit, to_part

#: Seating tolerance of the gaps at time h, times the part size (``Boundary.scale``).
SEAT_RTOL = 1e-4

#: Back-off of the fixel rays, times the part size (see :func:`fixel_state`).
BACKOFF = 1e-2

#: Wrench profiles of :func:`simulate_multistep`.
PROFILES = ('constant', 'impulse')

#: Contact normals of :func:`simulate_multistep`: the fixel's, or the part surface's.
CONTACT_NORMALS = ('fixel', 'surface')


@dataclass(frozen=True)
class FixelState:
    """
    The fixels against the part at one pose.

    Attributes
    ----------
    gaps : numpy.ndarray
        ``(k,)`` distance along each fixel's normal to the boundary [m];
        negative when the fixel is inside the part (penetration), NaN when the
        ray misses.
    r : numpy.ndarray
        ``(k, 2)`` contact points from the centre of mass, fixture frame (NaN
        where the ray misses).
    hit : numpy.ndarray
        ``(k,)`` bool: the fixel's ray meets the part.
    surface_normals : numpy.ndarray or None
        ``(k, 2)`` the part's unit inward surface normal at each contact point,
        fixture frame (NaN where the ray misses); None when not computed.

    """

    gaps: np.ndarray
    r: np.ndarray
    hit: np.ndarray
    surface_normals: Optional[np.ndarray] = None


def _surface_normals(boundary, pose: np.ndarray, segments: np.ndarray, taus: np.ndarray,
                     hit: np.ndarray) -> np.ndarray:
    """Return the inward surface normals at (segment, tau), fixture frame; NaN where not hit."""
    out = np.full((len(hit), 2), np.nan)
    if np.any(hit):
        c, s = np.cos(pose[2]), np.sin(pose[2])
        rot = np.array([[c, -s], [s, c]])
        out[hit] = boundary.inward_normal(segments[hit].astype(int), taus[hit]) @ rot.T
    return out


def fixel_state(boundary, pose, fixels: Sequence[Fixel]) -> FixelState:
    r"""
    Return the gaps and contact points of the fixels against the boundary placed at ``pose``.

    The rays are cast with :func:`seating_planner.geometry.fixel_contacts`
    from the fixels moved back by :math:`\delta` = :data:`BACKOFF` times the
    part size along their normals, so that a fixel that has slightly entered
    the part (by less than :math:`\delta`) still gets its contact point, the
    boundary point just behind it, and the negative gap (penetration depth);
    a negative gap is accepted only when the fixel is inside the part
    (:meth:`~seating_planner.geometry.Boundary.contains`).  Whatever that
    cannot settle (a ray that misses, a deeper penetration, a boundary between
    the moved and the true fixel) is cast again fixel by fixel: a miss gives
    ``hit = False``, a penetration the negative depth along the normal and
    the boundary point behind the fixel.

    Parameters
    ----------
    boundary : seating_planner.geometry.Boundary
        Part boundary, part frame.
    pose : array_like
        ``(3,)`` pose (x, y, theta).
    fixels : sequence of Fixel
        The fixels.

    Returns
    -------
    FixelState
        With the part's surface normals at the contact points.

    """
    positions = np.array([f.position for f in fixels], dtype=float).reshape(-1, 2)
    normals = np.array([f.normal for f in fixels], dtype=float).reshape(-1, 2)
    pose = np.asarray(pose, dtype=float)
    k = len(positions)
    delta = BACKOFF * float(boundary.scale)
    try:
        geo = fixel_contacts(boundary, pose, positions - delta * normals, normals)
    except GeometryError:
        geo = None
    if geo is not None:
        gaps = geo.gaps - delta
        r = np.array(geo.r)
        hit = np.ones(k, dtype=bool)
        suspect = gaps < 0.0
        if not np.any(suspect) or all(
                boundary.contains(p) for p in to_part(pose, positions[suspect])):
            return FixelState(gaps=gaps, r=r, hit=hit, surface_normals=_surface_normals(
                boundary, pose, geo.segments, geo.taus, hit))
    gaps = np.full(k, np.nan)
    r = np.full((k, 2), np.nan)
    hit = np.zeros(k, dtype=bool)
    segments = np.zeros(k, dtype=int)
    taus = np.zeros(k)
    for i in range(k):
        try:
            geo = fixel_contacts(boundary, pose, positions[i:i + 1], normals[i:i + 1])
            gaps[i], r[i], hit[i] = geo.gaps[0], geo.r[0], True
            segments[i], taus[i] = geo.segments[0], geo.taus[0]
            continue
        except GeometryError:
            pass
        forward = ray_hit(boundary, pose, positions[i], normals[i])
        if forward is None or forward.crossings % 2 == 0:
            continue
        back = ray_hit(boundary, pose, positions[i], -normals[i])
        if back is None:
            continue
        gaps[i], r[i], hit[i] = -back.distance, back.point - pose[:2], True
        segments[i], taus[i] = back.segment, back.tau
    return FixelState(gaps=gaps, r=r, hit=hit,
                      surface_normals=_surface_normals(boundary, pose, segments, taus, hit))


def lcp_matrices(mass_matrix: np.ndarray, points: np.ndarray, normals: np.ndarray,
                 mu: np.ndarray, psi: np.ndarray, nu: np.ndarray, h: float,
                 p_ext: np.ndarray) -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    r"""
    Build the LCP of eq (16) for any number of contacts (also none).

    The same formulas as :func:`seating_planner.dynamics.model.build_model`, without
    its requirement of exactly ``dof`` contacts and non-negative gaps:

    .. math::

        B = \begin{bmatrix}
            W_n^T M^{-1} W_n & W_n^T M^{-1} W_f & 0\\
            W_f^T M^{-1} W_n & W_f^T M^{-1} W_f & E\\
            U & -E^T & 0\end{bmatrix},\qquad
        b = \begin{bmatrix} W_n^T M^{-1} p_{ext} + W_n^T \nu + \Psi / h\\
                            W_f^T M^{-1} p_{ext} + W_f^T \nu\\ 0\end{bmatrix}.

    Parameters
    ----------
    mass_matrix : numpy.ndarray
        ``(3, 3)`` diagonal M.
    points : numpy.ndarray
        ``(n_c, 2)`` contact points from the centre of mass.
    normals : numpy.ndarray
        ``(n_c, 2)`` unit normals into the part.
    mu : numpy.ndarray
        ``(n_c,)`` friction coefficients.
    psi : numpy.ndarray
        ``(n_c,)`` gaps (may be negative).
    nu : numpy.ndarray
        ``(3,)`` velocity at the start of the step.
    h : float
        Step length.
    p_ext : numpy.ndarray
        ``(3,)`` external impulse over the step.

    Returns
    -------
    B : numpy.ndarray
        ``(4 n_c, 4 n_c)``.
    b : numpy.ndarray
        ``(4 n_c,)``.
    W_n : numpy.ndarray
        ``(3, n_c)``.
    W_f : numpy.ndarray
        ``(3, 2 n_c)``.

    """
    nc = len(psi)
    w_n, w_t = contact_jacobians(points.reshape(nc, 2), normals.reshape(nc, 2), 3)
    w_f = np.empty((3, 2 * nc))
    w_f[:, 0::2] = w_t
    w_f[:, 1::2] = -w_t
    e_mat = np.kron(np.eye(nc), np.ones((2, 1)))
    m_inv = np.diag(1.0 / np.diag(mass_matrix))
    zero_nn = np.zeros((nc, nc))
    b_mat = np.block([
        [w_n.T @ m_inv @ w_n, w_n.T @ m_inv @ w_f, zero_nn],
        [w_f.T @ m_inv @ w_n, w_f.T @ m_inv @ w_f, e_mat],
        [np.diag(mu), -e_mat.T, zero_nn],
    ])
    p_mat = np.vstack([w_n.T @ m_inv, w_f.T @ m_inv, np.zeros((nc, 3))])
    a_vec = np.concatenate([w_n.T @ nu + psi / h, w_f.T @ nu, np.zeros(nc)])
    return b_mat, p_mat @ p_ext + a_vec, w_n, w_f


@dataclass(frozen=True)
class MultiStepResult:
    """
    Outcome of :func:`simulate_multistep`.

    Attributes
    ----------
    poses : numpy.ndarray
        ``(N + 1, 3)`` pose at the start and after each sub-step.
    velocities : numpy.ndarray
        ``(N + 1, 3)`` velocity at the same instants.
    gaps : numpy.ndarray
        ``(N + 1, k)`` geometric gap of each fixel at the same instants
        (negative: penetration; NaN: the ray misses the part).
    normal_impulses : numpy.ndarray
        ``(N, k)`` normal contact impulse of each fixel in each sub-step (0
        for a fixel without contact).
    final_gaps : numpy.ndarray
        ``(k,)`` ``gaps[-1]``.
    seated : bool
        Every fixel's ray meets the part at time h and every gap is at most
        ``tol``.
    tol : float
        The seating tolerance [m].
    profile : str
        The wrench profile.
    lcp_fallbacks : int
        Sub-steps where Lemke's method failed and the enumeration of
        :mod:`seating_planner.dynamics.lcp_solutions` supplied the solution.
    elapsed : float
        Wall time [s].

    """

    poses: np.ndarray
    velocities: np.ndarray
    gaps: np.ndarray
    normal_impulses: np.ndarray
    final_gaps: np.ndarray
    seated: bool
    tol: float
    profile: str
    lcp_fallbacks: int
    elapsed: float

    @property
    def final_pose(self) -> np.ndarray:
        """Return the pose at time h, ``(3,)``."""
        return self.poses[-1]

    @property
    def max_penetration(self) -> float:
        """Return the deepest penetration over the trajectory [m] (0 if none)."""
        finite = self.gaps[np.isfinite(self.gaps)]
        return float(max(0.0, -finite.min(initial=0.0)))


def seating_tolerance(part: Part, tol: Optional[float] = None) -> float:
    """Return ``tol``, or the default ``SEAT_RTOL * part.boundary.scale``."""
    if tol is not None:
        return as_scalar(tol, 'tol', minimum=0.0)
    return SEAT_RTOL * float(part.boundary.scale)


def _check_body(part: Part) -> None:
    """Raise unless ``part`` is a planar body with a boundary."""
    if not isinstance(part, Part) or part.kind != 'body':
        raise InvalidInputError('a planar body with a boundary is needed', field='part')
    if part.boundary is None:
        raise GeometryError('the part needs a boundary', field='part.boundary')


def _check_part(part: Part, fixels: Sequence[Fixel]) -> Tuple[Fixel, ...]:
    """Validate the part and the fixels; return the fixels as a tuple."""
    _check_body(part)
    fixels = tuple(fixels)
    if not fixels or not all(isinstance(f, Fixel) for f in fixels):
        raise InvalidInputError('expected a non-empty sequence of Fixel', field='fixels')
    return fixels


def _solve_step(B: np.ndarray, b: np.ndarray) -> Tuple[np.ndarray, bool]:
    r"""
    Solve one sub-step's LCP: Lemke, else Lemke with another covering, else enumeration.

    When :math:`b \ge -10^{-9} \max(1, \max|b|)`, z = 0 is taken at once: a
    part at rest in contact gives b with entries of the size of the previous
    sub-steps' solver residuals (like -1e-10), on which Lemke's method can end
    on a secondary ray although z = 0 solves the LCP to that accuracy.  The
    flag is True when the enumeration of :mod:`seating_planner.sets.nonuniqueness`
    supplied the solution.
    """
    if np.all(b >= -1e-9 * max(1.0, float(np.abs(b).max()))):
        return np.zeros(len(b)), False
    result = solve_lcp(B, b)
    if result.ok:
        return result.z, False
    result = solve_lcp(B, b, covering=np.arange(1.0, len(b) + 1.0))
    if result.ok:
        return result.z, False
    if B.shape[0] <= 12:
        sols = all_lcp_solutions(B, b)
        if not sols.empty:
            return np.array(sols.solutions[0]), True
    raise SolverError(f'no solution of the sub-step LCP ({result.status}): {result.message}')


def simulate_multistep(part: Part, fixels: Sequence[Fixel], p_ext, h: float,
                       n_substeps: int, tol: Optional[float] = None,
                       profile: str = 'constant',
                       contact_normal: str = 'fixel') -> MultiStepResult:
    r"""
    Simulate the step of length h as N Stewart–Trinkle sub-steps with recomputed contacts.

    Sub-step j (length :math:`\delta = h/N`) casts every fixel's ray against
    the boundary at the current pose (:func:`fixel_state`), keeps the fixels
    whose ray meets the part as contacts (gap :math:`\Psi_i`, point
    :math:`r_i`, the fixel's normal), builds the LCP of eq (16) for them with
    the time step :math:`\delta` and the external impulse of the sub-step
    (:func:`lcp_matrices`), solves it with Lemke's method and updates

    .. math::

        \nu \leftarrow \nu + M^{-1}(W_n p_n + W_f p_f + p_j),\qquad
        q \leftarrow q + \delta\,\nu,

    with :math:`p_j = p_{ext}/N` (``'constant'``: the wrench
    :math:`p_{ext}/h`) or :math:`p_0 = p_{ext}`, :math:`p_{j>0} = 0`
    (``'impulse'``).  With N = 1 and ``'constant'`` or ``'impulse'`` this is
    exactly :func:`seating_planner.dynamics.one_step.simulate_step` for
    :func:`seating_planner.dynamics.model.problem_from_fixels` (same matrices, same
    solver).

    Parameters
    ----------
    part : Part
        A body with a boundary, its pose and velocity at the start.
    fixels : sequence of Fixel
        Any number (>= 1).
    p_ext : array_like
        ``(3,)`` external impulse over the step [N s, N s, N m s].
    h : float
        Step length [s], > 0.
    n_substeps : int
        N >= 1.
    tol : float, optional
        Seating tolerance on the gaps at time h [m]; default
        ``1e-4 * part.boundary.scale``.
    profile : str
        ``'constant'`` or ``'impulse'`` (see the module docstring).
    contact_normal : str
        ``'fixel'`` (the paper's model: each contact's normal is its fixel's)
        or ``'surface'``: the part's inward surface normal :math:`\hat s_i` at
        the contact point, as a rigid-body engine takes it for a small sphere
        touching the part (MuJoCo); the gap is then the distance of the fixel
        from the tangent plane there, :math:`\Psi_i\, \hat n_i \cdot \hat s_i`
        with :math:`\Psi_i` the gap along the fixel's ray, exact for a flat face.

    Returns
    -------
    MultiStepResult

    Raises
    ------
    InvalidInputError
        Bad arguments (a point part, no boundary, N < 1, unknown profile).
    SolverError
        A sub-step LCP has no solution.

    """
    start = time.perf_counter()
    fixels = _check_part(part, fixels)
    p = np.array(as_vector(p_ext, 3, 'p_ext'))
    h = as_scalar(h, 'h', minimum=0.0, strict=True)
    if isinstance(n_substeps, bool) or int(n_substeps) != n_substeps or n_substeps < 1:
        raise InvalidInputError(f'must be an integer >= 1, got {n_substeps!r}',
                                field='n_substeps')
    n_substeps = int(n_substeps)
    if profile not in PROFILES:
        raise InvalidInputError(f'must be one of {", ".join(PROFILES)}, got {profile!r}',
                                field='profile')
    if contact_normal not in CONTACT_NORMALS:
        raise InvalidInputError(f'must be one of {", ".join(CONTACT_NORMALS)}, got '
                                f'{contact_normal!r}', field='contact_normal')
    surface = contact_normal == 'surface'
    tol = seating_tolerance(part, tol)
    dt = h / n_substeps
    mass = part.mass_matrix
    m_inv = np.diag(1.0 / np.diag(mass))
    normals = np.array([f.normal for f in fixels])
    mu = np.array([f.friction for f in fixels])
    k = len(fixels)
    q = np.array(part.pose, dtype=float)
    nu = np.array(part.velocity, dtype=float)
    poses, velocities = [q.copy()], [nu.copy()]
    state = fixel_state(part.boundary, q, fixels)
    gaps = [state.gaps.copy()]
    impulses = np.zeros((n_substeps, k))
    fallbacks = 0
    for j in range(n_substeps):
        p_j = p / n_substeps if profile == 'constant' else (p if j == 0 else np.zeros(3))
        active = np.flatnonzero(state.hit)
        nc = len(active)
        if nc:
            n_c, psi = normals[active], state.gaps[active]
            if surface:
                s_c = state.surface_normals[active]
                psi = psi * np.sum(n_c * s_c, axis=1)
                n_c = s_c
            B, b, w_n, w_f = lcp_matrices(mass, state.r[active], n_c, mu[active],
                                          psi, nu, dt, p_j)
            z, fell_back = _solve_step(B, b)
            fallbacks += int(fell_back)
            p_n, p_f = z[:nc], z[nc:3 * nc]
            nu = nu + m_inv @ (w_n @ p_n + w_f @ p_f + p_j)
            impulses[j, active] = p_n
        else:
            nu = nu + m_inv @ p_j
        q = q + dt * nu
        state = fixel_state(part.boundary, q, fixels)
        poses.append(q.copy())
        velocities.append(nu.copy())
        gaps.append(state.gaps.copy())
    final = state.gaps.copy()
    seated = bool(np.all(state.hit) and np.all(final <= tol))
    out = [np.array(poses), np.array(velocities), np.array(gaps), impulses, final]
    for arr in out:
        arr.setflags(write=False)
    return MultiStepResult(poses=out[0], velocities=out[1], gaps=out[2],
                           normal_impulses=out[3], final_gaps=out[4], seated=seated, tol=tol,
                           profile=profile, lcp_fallbacks=fallbacks,
                           elapsed=time.perf_counter() - start)


def fixels_from_problem(problem: Problem) -> Tuple[Fixel, ...]:
    r"""
    Return fixels consistent with a problem stated by its contacts (as the paper does).

    Contact i with point :math:`r_i`, normal :math:`\hat n_i` and gap
    :math:`\Psi_i` at the part's pose :math:`(x, y, \theta)` comes from the
    fixel at :math:`(x, y) + r_i - \Psi_i \hat n_i` with the same normal and
    friction.  For the paper's Example 2 and its rectangle this places the
    fixels at (-1.1, 0), (0, -1.05) and (1, -1.2).

    Parameters
    ----------
    problem : Problem
        A body problem whose part has a boundary.

    Returns
    -------
    tuple of Fixel

    Raises
    ------
    GeometryError
        The part has no boundary, or the fixels so placed do not reproduce
        the stated gaps (to ``1e-6`` of the part size) with the boundary at
        the part's pose.

    """
    part = problem.part
    _check_body(part)
    centre = np.asarray(part.pose[:2], dtype=float)
    fixels = tuple(
        Fixel(centre + np.asarray(c.point) - c.gap * np.asarray(c.normal), c.normal,
              c.friction, name=f'fixels[{i}]')
        for i, c in enumerate(problem.contacts))
    state = fixel_state(part.boundary, part.pose, fixels)
    want = np.array([c.gap for c in problem.contacts])
    if not np.all(state.hit) or np.max(np.abs(state.gaps - want)) > 1e-6 * part.boundary.scale:
        raise GeometryError(
            f'the contacts do not match the boundary at the pose: gaps {want.tolist()} '
            f'stated, {state.gaps.tolist()} from the geometry', field='contacts')
    return fixels


def simulate_pushes(part: Part, fixels: Sequence[Fixel], points: Sequence, h: float,
                    n_substeps: int = 100, factors: Sequence[float] = (1.0, 2.0, 4.0),
                    profile: str = 'constant') -> Tuple:
    r"""
    Check ranked pushes in the multi-step simulator; pushes that seat come first.

    The one-step model lets an impulse act at once; a finger pushes with a
    force over time.  For each push the magnitudes ``f * t`` are tried, with
    ``t`` the push's recommended magnitude and f in ``factors`` (in order,
    skipping those above ``max_impulse``): under a constant force a free part
    travels only about half as far as the one-step model assumes (see the
    module docstring), so a larger magnitude inside the push's interval often
    seats where the recommended one falls short.  The first magnitude that
    seats (every gap within :data:`SEAT_RTOL` of the part size at time h)
    becomes the push's ``simulated_impulse``.

    Parameters
    ----------
    part : Part
        A body with a boundary and its pose.
    fixels : sequence of Fixel
        The fixture.
    points : sequence of PushPoint
        Ranked pushes (:mod:`seating_planner.pushing.ranking`).
    h : float
        Step length [s].
    n_substeps : int
        Sub-steps of h / N.
    factors : sequence of float
        Magnitude factors to try, each > 0.
    profile : str
        ``'constant'`` (a force p/h over h) or ``'impulse'``.

    Returns
    -------
    tuple of PushPoint
        With ``simulated`` (``'seats'`` or ``'fails'``) and
        ``simulated_impulse`` (``(3,)``, NaN when it fails) set; the pushes
        that seat first, each group in its previous order.

    """
    from dataclasses import replace
    checked = []
    for point in points:
        base = np.asarray(point.impulse, dtype=float)
        magnitude = float(np.linalg.norm(base[:2]))
        found = None
        for factor in factors:
            if factor * magnitude > point.max_impulse * (1.0 + 1e-12):
                continue
            motion = simulate_multistep(part, fixels, factor * base, h, n_substeps,
                                        profile=profile)
            if motion.seated:
                found = factor * base
                break
        impulse = np.full(3, np.nan) if found is None else found
        impulse.setflags(write=False)
        checked.append(replace(point, simulated='fails' if found is None else 'seats',
                               simulated_impulse=impulse))
    return tuple(sorted(checked, key=lambda p: p.simulated != 'seats'))
