r"""
A static jamming test for held pushes: fewer contacts than all that hold the push.

A held push (a constant wrench, see :mod:`seating_planner.pushing.candidates`) jams
when the part comes to rest on some of the intended contacts with another
gap still open.  :func:`jamming_subset` asks the static question at given
contacts: does a proper subset of them balance the held wrench with forces
inside their friction cones?  It is an LP per subset (scipy's HiGHS), decided by NNLS
first wherever that settles it.
"""

import itertools
import math
from typing import Optional, Sequence, Tuple

import numpy as np
import numpy.typing as npt
from scipy.optimize import linprog, nnls

from seating_planner.dynamics.model import contact_jacobians, Fixel
from seating_planner.errors import InvalidInputError, SolverError
from seating_planner.geometry import Boundary, cross2, fixel_contacts, pose_matrix

#: A subset balances the wrench when the L1 residual of the best balance is at
#: most this (the wrench scaled to unit length, the moment divided by the
#: largest lever arm).  HiGHS works to a feasibility tolerance of 1e-7 and
#: drops matrix entries below 1e-9, so a tighter value would not be honoured.
BALANCE_TOLERANCE = 1e-7

#: Most contacts accepted (the test enumerates the 2^n subsets).
MAX_CONTACTS = 12

#: Contact-normal choices of :func:`predict_jam`.
NORMAL_CHOICES = ('fixel', 'surface')


def _as_array(value, shape_tail, name: str) -> np.ndarray:
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidInputError('must be an array of numbers', field=name) from None
    if arr.ndim != 1 + len(shape_tail) or arr.shape[1:] != shape_tail:
        raise InvalidInputError(f'must have shape (n{"".join(f", {s}" for s in shape_tail)}), '
                                f'got {arr.shape}', field=name)
    if not np.all(np.isfinite(arr)):
        raise InvalidInputError('must be finite', field=name)
    return arr


def friction_cone_generators(points: np.ndarray, normals: np.ndarray,
                             friction: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    r"""
    Return the wrench-space edges of the contacts' friction cones.

    Contact ``i`` with point :math:`r_i`, inward normal :math:`\hat n_i`, tangent
    :math:`\hat t_i = R(+90^\circ)\hat n_i` and friction :math:`\mu_i` can apply
    the wrenches :math:`\mathrm{cone}(W_{n,i} + \mu_i W_{t,i},\; W_{n,i} - \mu_i W_{t,i})`
    with :math:`W_{n,i} = (\hat n_i, r_i \times \hat n_i)`,
    :math:`W_{t,i} = (\hat t_i, r_i \times \hat t_i)`
    (:func:`seating_planner.dynamics.model.contact_jacobians`); a frictionless contact
    has the one edge :math:`W_{n,i}`.

    Returns
    -------
    generators : numpy.ndarray
        ``(3, g)``, columns grouped by contact.
    owner : numpy.ndarray
        ``(g,)`` the contact of each column.

    """
    w_n, w_t = contact_jacobians(points, normals, 3)
    columns, owner = [], []
    for i, mu in enumerate(friction):
        if mu == 0.0:
            columns.append(w_n[:, i])
            owner.append(i)
        else:
            columns.extend([w_n[:, i] + mu * w_t[:, i], w_n[:, i] - mu * w_t[:, i]])
            owner.extend([i, i])
    return np.array(columns).T.reshape(3, -1), np.array(owner, dtype=int)


def _balances(generators: np.ndarray, target: np.ndarray) -> bool:
    r"""
    Return whether ``target`` lies in the cone of the columns of ``generators``.

    The answer is the LP's: :math:`r_1^* = \min \mathbf{1}^T (s^+ + s^-)` subject
    to :math:`G \lambda + s^+ - s^- = w`, :math:`\lambda, s^\pm \ge 0` (always
    feasible), compared with :data:`BALANCE_TOLERANCE`.  It is decided first by
    the NNLS minimiser :math:`\lambda_2` of :math:`\|G \lambda - w\|_2` (about
    100 times faster than the LP, which the candidate order of a verified plan
    solves hundreds of times): :math:`\|G\lambda_2 - w\|_1 \ge r_1^* \ge
    \|G\lambda_2 - w\|_2`, so an L1 residual of :math:`\lambda_2` within the
    tolerance means inside, an L2 residual beyond it outside, and only in between
    (a target within about 1e-7 of the cone's surface) is the LP solved.  There the
    LP's answer is HiGHS's, to its own feasibility tolerance of 1e-7.  No columns: the
    LP (scipy's NNLS would not return on an empty matrix).
    """
    if generators.shape[1] == 0:
        return _balances_lp(generators, target)
    try:
        lam, l2 = nnls(generators, target)
    except RuntimeError:            # no convergence: the LP decides
        lam, l2 = None, 0.0
    if lam is not None:
        if float(np.sum(np.abs(generators @ lam - target))) <= BALANCE_TOLERANCE:
            return True
        if l2 > BALANCE_TOLERANCE:
            return False
    return _balances_lp(generators, target)


def _balances_lp(generators: np.ndarray, target: np.ndarray) -> bool:
    """Return the LP answer of :func:`_balances`."""
    g = generators.shape[1]
    a_eq = np.hstack([generators, np.eye(3), -np.eye(3)])
    cost = np.concatenate([np.zeros(g), np.ones(6)])
    res = linprog(cost, A_eq=a_eq, b_eq=target, bounds=(0, None), method='highs')
    if res.status != 0:
        raise SolverError(f'jamming LP failed ({res.status}): {res.message}')
    return bool(res.fun <= BALANCE_TOLERANCE)


def _prepare(points, normals, friction, wrench) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Validate the contacts and the wrench; return the scaled generators, owners, target."""
    pts = _as_array(points, (2,), 'points')
    nrm = _as_array(normals, (2,), 'normals')
    n = pts.shape[0]
    if nrm.shape[0] != n:
        raise InvalidInputError(f'must have {n} rows like points, got {nrm.shape[0]}',
                                field='normals')
    if n > MAX_CONTACTS:
        raise InvalidInputError(f'at most {MAX_CONTACTS} contacts, got {n}', field='points')
    length = np.linalg.norm(nrm, axis=1)
    if np.any(length == 0.0):
        raise InvalidInputError(f'normal {int(np.argmin(length))} is zero', field='normals')
    nrm = nrm / length[:, None]
    try:
        mu = np.broadcast_to(np.asarray(friction, dtype=float), (n,)).copy()
    except (TypeError, ValueError):
        raise InvalidInputError(f'must be a number or {n} numbers', field='friction') from None
    if not np.all(np.isfinite(mu) & (mu >= 0.0)):
        raise InvalidInputError('must be finite and >= 0', field='friction')
    try:
        w = np.array(wrench, dtype=float)
    except (TypeError, ValueError):
        raise InvalidInputError('must be three numbers', field='wrench') from None
    if w.shape != (3,) or not np.all(np.isfinite(w)):
        raise InvalidInputError('must be three finite numbers (Fx, Fy, moment)',
                                field='wrench')
    lever = float(np.max(np.linalg.norm(pts, axis=1))) if n else 0.0
    scale = np.array([1.0, 1.0, 1.0 / lever if lever > 0.0 else 1.0])
    target = -w * scale
    size = float(np.linalg.norm(target))
    if size == 0.0:
        raise InvalidInputError('must be nonzero', field='wrench')
    generators, owner = friction_cone_generators(pts, nrm, mu)
    return generators * scale[:, None], owner, target / size


def can_hold(points: npt.ArrayLike, normals: npt.ArrayLike, friction: npt.ArrayLike,
             wrench: npt.ArrayLike, subset: Optional[Sequence[int]] = None) -> bool:
    r"""
    Return whether the contacts of ``subset`` (default: all) can balance a wrench.

    True when :math:`-w \in \mathrm{cone}\{W_{n,i} \pm \mu_i W_{t,i} : i \in S\}`;
    the arguments are those of :func:`jamming_subset`.  With ``subset`` all
    the contacts, False means the held push cannot come to rest on them at
    all (the part leaves or keeps sliding).
    """
    generators, owner, target = _prepare(points, normals, friction, wrench)
    n = len(np.asarray(points))
    chosen = range(n) if subset is None else subset
    try:
        chosen = sorted({int(i) for i in chosen})
    except (TypeError, ValueError):
        raise InvalidInputError('must be contact indices', field='subset') from None
    if any(i < 0 or i >= n for i in chosen):
        raise InvalidInputError(f'indices must be in [0, {n})', field='subset')
    cols = np.isin(owner, chosen)
    return bool(np.any(cols)) and _balances(generators[:, cols], target)


def jamming_subset(points: npt.ArrayLike, normals: npt.ArrayLike, friction: npt.ArrayLike,
                   wrench: npt.ArrayLike) -> Optional[Tuple[int, ...]]:
    r"""
    Return the smallest proper subset of the contacts that can hold a wrench, or None.

    The held wrench :math:`w` (on the part) is balanced by contact forces of the
    subset :math:`S` when

    .. math::

        -w \in \mathrm{cone}\{W_{n,i} \pm \mu_i W_{t,i} : i \in S\}

    (:func:`friction_cone_generators`): the part can then stay at rest with
    only the contacts of :math:`S` loaded, so a held push that reaches them
    first may stop there (jam) with the other gaps open.  Subsets are tried by
    size, then in lexicographic order; the first that balances is returned.
    ``None`` means no proper nonempty subset can: the push can come to rest
    only on all the contacts, or not at all (:func:`can_hold` tells which).
    Membership is an LP per subset (:func:`_balances`) on rows
    :math:`(F_x, F_y, M / L)`, :math:`L` the largest :math:`|r_i|`, with the
    wrench scaled to unit length (row and wrench scalings do not change
    membership).

    Parameters
    ----------
    points : array_like
        ``(n, 2)`` contact points relative to the centre of mass, fixture frame [m].
    normals : array_like
        ``(n, 2)`` normals into the part (renormalised; rejected if zero).
    friction : array_like
        ``(n,)`` or a scalar: Coulomb coefficients, >= 0.
    wrench : array_like
        ``(3,)`` held wrench :math:`(F_x, F_y, r \times F)` [N, N, N m], nonzero.

    Returns
    -------
    tuple of int or None
        Sorted contact indices.

    Raises
    ------
    InvalidInputError
        Bad shapes or values (the field is named), more than
        :data:`MAX_CONTACTS` contacts, a zero wrench.

    """
    generators, owner, target = _prepare(points, normals, friction, wrench)
    n = len(np.asarray(points))
    for k in range(1, n):
        for subset in itertools.combinations(range(n), k):
            cols = np.isin(owner, subset)
            if _balances(generators[:, cols], target):
                return tuple(int(i) for i in subset)
    return None


def jam_friction_share(points: npt.ArrayLike, normals: npt.ArrayLike,
                       friction: npt.ArrayLike, wrench: npt.ArrayLike,
                       tol: float = 1e-6) -> Optional[float]:
    r"""
    Return the least share of the friction with which a proper subset holds a wrench.

    .. math::

        s^* = \min \{ s \in [0, 1] : \text{jamming\_subset}(\ldots, s\,\mu, w)
              \ne \text{None} \}

    found by bisection to ``tol`` (the subsets' cones grow with :math:`s`, so
    the set of such :math:`s` is an interval up to 1).  0 means the jam needs
    no friction (a geometric jam); a value near 1 means it needs nearly all
    of it, so a part still sliding when it reaches those contacts may not
    stop there.  None when no proper subset holds the wrench at full friction.
    Arguments as :func:`jamming_subset`.  On the shipped scenarios it does not
    separate seating from jamming pushes (``benchmarks/study_jamming.py``).
    """
    _prepare(points, normals, friction, wrench)         # validates
    mu = np.broadcast_to(np.asarray(friction, dtype=float), (len(np.asarray(points)),))
    if jamming_subset(points, normals, mu, wrench) is None:
        return None
    if jamming_subset(points, normals, 0.0 * mu, wrench) is not None:
        return 0.0
    lo, hi = 0.0, 1.0
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if jamming_subset(points, normals, mid * mu, wrench) is None:
            lo = mid
        else:
            hi = mid
    return hi


def held_wrench(candidate, pose: npt.ArrayLike = (0.0, 0.0, 0.0),
                force: float = 1.0) -> np.ndarray:
    r"""
    Return the wrench of a held push on the part at a pose, fixture frame.

    .. math::

        F = f\,R(\theta)\,\hat d, \qquad r = R(\theta)\,p, \qquad
        w = (F_x, F_y, r \times F)

    with :math:`p`, :math:`\hat d` the candidate's point and direction (part
    frame) and :math:`r` measured from the centre of mass.

    Parameters
    ----------
    candidate : Candidate
        Anything with ``position`` and ``direction`` (part frame).
    pose : array_like
        ``(3,)``.
    force : float
        :math:`f > 0` [N].

    Returns
    -------
    numpy.ndarray
        ``(3,)`` [N, N, N m].

    """
    rot, _ = pose_matrix(pose)
    f = float(force)
    if not (math.isfinite(f) and f > 0.0):
        raise InvalidInputError(f'must be finite and > 0, got {force!r}', field='force')
    r = rot @ np.asarray(candidate.position, dtype=float)
    push = f * (rot @ np.asarray(candidate.direction, dtype=float))
    return np.array([push[0], push[1], float(cross2(r, push))])


def contacts_at(boundary: Boundary, fixels: Sequence[Fixel],
                pose: npt.ArrayLike = (0.0, 0.0, 0.0),
                normal: str = 'fixel') -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    r"""
    Return the fixels' contact points, normals and friction against the part at a pose.

    The points are where the fixels' normal rays meet the boundary
    (:func:`seating_planner.geometry.fixel_contacts`), from the centre of mass,
    fixture frame; ``normal='fixel'`` takes each fixel's normal,
    ``'surface'`` the part's inward surface normal at the hit point (rotated
    into the fixture frame), as a contact of a sphere with the part has.

    Returns
    -------
    points, normals : numpy.ndarray
        ``(k, 2)``.
    friction : numpy.ndarray
        ``(k,)``.

    """
    if normal not in NORMAL_CHOICES:
        raise InvalidInputError(f'must be one of {", ".join(NORMAL_CHOICES)}, got '
                                f'{normal!r}', field='normal')
    positions = np.array([f.position for f in fixels], dtype=float).reshape(-1, 2)
    normals = np.array([f.normal for f in fixels], dtype=float).reshape(-1, 2)
    geo = fixel_contacts(boundary, pose, positions, normals)
    if normal == 'surface':
        rot, _ = pose_matrix(pose)
        normals = boundary.inward_normal(geo.segments, geo.taus) @ rot.T
    return np.array(geo.r), normals, np.array([f.friction for f in fixels], dtype=float)


def predict_jam(boundary: Boundary, fixels: Sequence[Fixel], candidate,
                pose: npt.ArrayLike = (0.0, 0.0, 0.0), normal: str = 'fixel',
                wrench_pose: Optional[npt.ArrayLike] = None) -> Optional[Tuple[int, ...]]:
    """
    Return :func:`jamming_subset` for a candidate at the fixels' contacts at ``pose``.

    ``pose`` defaults to the seated pose; the contacts and the choice of
    normal are those of :func:`contacts_at`, the wrench :func:`held_wrench`
    at ``wrench_pose`` (default ``pose``).  A push held fixed in the fixture
    frame from the start pose (as the MuJoCo and multistep rollouts apply it)
    is ``wrench_pose=start``.
    """
    points, normals, friction = contacts_at(boundary, fixels, pose, normal)
    at = pose if wrench_pose is None else wrench_pose
    return jamming_subset(points, normals, friction, held_wrench(candidate, at))
