"""
An independent construction of the seating sets, for the oracle tests (shares no library code).

Built from the contact points and normals alone with numpy and scipy
(:func:`scipy.optimize.nnls`, :func:`scipy.optimize.linprog`), never importing
``seating_planner``: the wrench matrices of eq (5), the seating set from the
Newton equation (apex + cone of the contact impulse generators), the two
stability cones of §3.3 at the seated contacts, membership with a distance
to the boundary, and the criteria for a degenerate fixture.  Conventions
(checked in ../shared/notes/paper-notes.md): W_n columns (n_i, r_i x n_i),
t_i = n_i rotated +90 degrees, g_i = -(W_n,i - sign(v_t,i) mu_i W_t,i), both
edges when v_t,i = 0.
"""

from dataclasses import dataclass
import itertools
from typing import Optional, Tuple

import numpy as np
from scipy.optimize import linprog, nnls

#: A contact slides when |v_t| exceeds this times (1 + max gap / h); between
#: STICK_GRAY and SLIDE_GRAY times that the case is too close to call.
SLIDE_TOL = 1e-9
SLIDE_GRAY = (1e-11, 1e-7)

#: W_n (or the generators) is singular below this ratio of extreme singular
#: values, regular above COND_GRAY[1]; in between the case is too close to call.
COND_TOL = 1e-9
COND_GRAY = (1e-11, 1e-7)

#: Relative distance to a face within which a sample is not compared.
FACE_EXCLUSION = 1e-6

#: HiGHS tolerances well below FACE_EXCLUSION (the problems are tiny and well scaled).
LP_OPTIONS = {'primal_feasibility_tolerance': 1e-10, 'dual_feasibility_tolerance': 1e-10}


def wrench_matrices(points, normals, dof: int) -> Tuple[np.ndarray, np.ndarray]:
    """Return W_n and W_t, ``(dof, n_c)``: columns (n, r x n) and (t, r x t), t = rot+90(n)."""
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    normals = np.asarray(normals, dtype=float).reshape(-1, 2)
    w_n = np.zeros((dof, len(normals)))
    w_t = np.zeros((dof, len(normals)))
    for i, ((rx, ry), (nx, ny)) in enumerate(zip(points, normals)):
        tx, ty = -ny, nx
        w_n[:2, i] = nx, ny
        w_t[:2, i] = tx, ty
        if dof == 3:
            w_n[2, i] = rx * ny - ry * nx
            w_t[2, i] = rx * ty - ry * tx
    return w_n, w_t


def condition_ratio(mat: np.ndarray) -> float:
    """Return the smallest over the largest singular value of ``mat`` (rows: dimension)."""
    sv = np.linalg.svd(np.asarray(mat, dtype=float), compute_uv=False)
    return float(sv[-1] / sv[0]) if sv[0] > 0 else 0.0


@dataclass
class IndependentSets:
    """
    The seating set and the stability cones of one fixture, built here.

    ``apex + cone(gens columns)`` is S; the stable sets are S intersected with
    ``cone(conservative)`` and ``cone(frictional)`` (columns, apex at 0).
    ``verdict`` is None for a fixture this construction calls regular, or a
    reason when W_n or the generators are singular (``'degenerate: ...'``) or
    too close to a threshold to call (``'gray: ...'``).
    """

    dof: int
    apex: np.ndarray
    gens: np.ndarray
    conservative: np.ndarray
    frictional: np.ndarray
    sticking: np.ndarray
    verdict: Optional[str]


def build(points, normals, gaps, friction, mass: float, inertia: Optional[float],
          velocity, h: float, seated_points=None) -> IndependentSets:
    """
    Build the seating set and the stability cones of a fixture.

    The end-of-step velocity that closes every gap solves W_n^T nu+ = -Psi / h;
    the Newton equation M (nu+ - nu) = p_ext + W_n p_n + W_t p_t with the
    friction impulse p_t,i = -sign(v_t,i) mu_i p_n,i of a sliding contact (any
    value in [-mu_i p_n,i, mu_i p_n,i] when v_t,i = 0) gives
    p_ext = M (nu+ - nu) + sum_i p_n,i g_i with p_n >= 0.
    """
    gaps = np.asarray(gaps, dtype=float)
    mu = np.asarray(friction, dtype=float)
    dof = 2 if inertia is None else 3
    w_n, w_t = wrench_matrices(points, normals, dof)
    seated = points if seated_points is None else seated_points
    w_n0, w_t0 = wrench_matrices(seated, normals, dof)
    m_diag = np.array([mass, mass] + ([] if inertia is None else [inertia]))
    empty = np.zeros((dof, 0))
    for name, mat in (('W_n', w_n), ('seated W_n', w_n0)):
        ratio = condition_ratio(mat)
        if ratio <= COND_GRAY[1]:
            kind = 'degenerate' if ratio <= COND_GRAY[0] else 'gray'
            return IndependentSets(dof, np.zeros(dof), empty, empty, empty,
                                   np.zeros(0, bool), f'{kind}: {name} ratio {ratio:.3g}')
    nu_plus = np.linalg.solve(w_n.T, -gaps / h)
    v_t = w_t.T @ nu_plus
    scale = SLIDE_TOL * (1.0 + float(np.max(np.abs(gaps))) / h)
    rel = np.abs(v_t) / scale
    verdict = None
    if np.any((rel > SLIDE_GRAY[0] / SLIDE_TOL) & (rel < SLIDE_GRAY[1] / SLIDE_TOL)
              & (mu > 0)):
        verdict = 'gray: a tangential speed near the sliding threshold'
    sticking = rel <= 1.0
    columns = []
    for i in range(len(mu)):
        if mu[i] == 0.0:
            columns.append(-w_n[:, i])
        elif sticking[i]:
            columns += [-(w_n[:, i] + mu[i] * w_t[:, i]), -(w_n[:, i] - mu[i] * w_t[:, i])]
        else:
            columns.append(-(w_n[:, i] - np.sign(v_t[i]) * mu[i] * w_t[:, i]))
    gens = np.array(columns).T
    apex = m_diag * (nu_plus - np.asarray(velocity, dtype=float))
    if verdict is None:
        ratio = condition_ratio(gens)
        if ratio <= COND_GRAY[1]:
            kind = 'degenerate' if ratio <= COND_GRAY[0] else 'gray'
            verdict = f'{kind}: the generators span less than R^{dof} (ratio {ratio:.3g})'
    frictional = np.hstack([-(w_n0 + mu * w_t0), -(w_n0 - mu * w_t0)])
    return IndependentSets(dof, apex, gens, -w_n0, frictional, sticking, verdict)


def cone_distance(gens: np.ndarray, x: np.ndarray) -> float:
    """Return the Euclidean distance from x to cone(gens columns), by NNLS."""
    return float(nnls(gens, np.asarray(x, dtype=float))[1])


def in_cone_lp(gens: np.ndarray, targets: np.ndarray) -> bool:
    """Return whether every row of ``targets`` is in cone(gens columns): one LP."""
    targets = np.atleast_2d(targets)
    k, g = len(targets), gens.shape[1]
    a_eq = np.kron(np.eye(k), gens)
    res = linprog(np.zeros(k * g), A_eq=a_eq, b_eq=targets.ravel(),
                  bounds=[(0, None)] * (k * g), method='highs', options=LP_OPTIONS)
    return res.status == 0


def linf_distance_lp(gens: np.ndarray, x: np.ndarray) -> float:
    """Return the max-norm distance from x to cone(gens columns): min s, |G w - x| <= s."""
    d, g = gens.shape
    cost = np.zeros(g + 1)
    cost[-1] = 1.0
    ones = np.ones((d, 1))
    a_ub = np.vstack([np.hstack([gens, -ones]), np.hstack([-gens, -ones])])
    b_ub = np.concatenate([x, -x])
    res = linprog(cost, A_ub=a_ub, b_ub=b_ub, bounds=[(0, None)] * (g + 1), method='highs',
                  options=LP_OPTIONS)
    return float(res.fun) if res.status == 0 else np.inf


def _corners(d: int) -> np.ndarray:
    return np.array(list(itertools.product((-1.0, 1.0), repeat=d)))


def classify_cone(gens: np.ndarray, x: np.ndarray, eps: float, use_lp: bool = False) -> int:
    """
    Return +1 when x is at least ``eps`` inside cone(gens), -1 at least ``eps`` outside, else 0.

    Outside: the distance to the cone (NNLS, or the max-norm distance by LP,
    which is at most the Euclidean one) exceeds eps.  Inside: every corner
    of the cube of half-width eps around x is in the cone (NNLS residual, or
    one LP for all corners); the cube holds the ball of radius eps, and the
    cone is convex, so the ball is inside.
    """
    x = np.asarray(x, dtype=float)
    size = float(np.linalg.norm(x))
    if size == 0.0:
        return 0
    # A cone is scale-invariant: decide at |x| = 1, where the solvers' absolute
    # tolerances (HiGHS: 1e-7 by default, tightened below) are relative ones.
    x, eps = x / size, eps / size
    if use_lp:
        if linf_distance_lp(gens, x) > eps:
            return -1
        return 1 if in_cone_lp(gens, x + eps * _corners(len(x))) else 0
    if cone_distance(gens, x) > eps:
        return -1
    tiny = 1e-6 * eps
    corners = x + eps * _corners(len(x))
    return 1 if all(cone_distance(gens, c) <= tiny for c in corners) else 0


def classify(sets: IndependentSets, p: np.ndarray, which: str, use_lp: bool = True) -> int:
    """
    Classify impulse p for ``which`` in {'seating', 'stable', 'frictional'}: +1, -1 or 0.

    The exclusion half-width is FACE_EXCLUSION times ``max(|p - apex|, |apex|, |p|)``
    for S (and ``|p|`` for the stability cones, apex at the origin).  The stable
    sets are intersections: inside both, or outside either.
    """
    p = np.asarray(p, dtype=float)
    scale = max(float(np.linalg.norm(p - sets.apex)), float(np.linalg.norm(sets.apex)),
                float(np.linalg.norm(p)), 1e-300)
    verdict = classify_cone(sets.gens, p - sets.apex, FACE_EXCLUSION * scale)
    if which == 'seating' or verdict == -1:
        return verdict
    cone = sets.conservative if which == 'stable' else sets.frictional
    other = classify_cone(cone, p, FACE_EXCLUSION * max(float(np.linalg.norm(p)), 1e-300),
                          use_lp=use_lp)
    if other == -1:
        return -1
    return 1 if (verdict == 1 and other == 1) else 0


def positively_spans(gens: np.ndarray) -> bool:
    """Return whether cone(gens columns) is the whole space: it holds +-e_k (LPs)."""
    d = gens.shape[0]
    return in_cone_lp(gens, np.vstack([np.eye(d), -np.eye(d)]))


def samples(sets: IndependentSets, rng: np.random.Generator, count: int) -> np.ndarray:
    """
    Return ``(count, dof)`` impulses around the apex and along the cones' generators.

    A third at random directions from the apex at scales 1e-3 to 1e2 (of
    ``max(|apex|, 1e-3)``), a third at nonnegative combinations of the
    generators of S plus noise, a third along single generators of S and of
    the stability cones (from the apex) with a transverse perturbation: so
    that members and non-members of every set occur.
    """
    d = sets.dof
    base = max(float(np.linalg.norm(sets.apex)), 1e-3)
    out = []
    unit_gens = sets.gens / np.linalg.norm(sets.gens, axis=0)
    stab = np.hstack([sets.conservative, sets.frictional])
    stab = stab / np.linalg.norm(stab, axis=0)
    for k in range(count):
        kind = k % 3
        scale = base * 10.0 ** rng.uniform(-3, 2)
        u = rng.normal(size=d)
        u /= np.linalg.norm(u)
        if kind == 0:
            out.append(sets.apex + scale * u)
        elif kind == 1:
            w = rng.exponential(size=unit_gens.shape[1]) * (rng.random(unit_gens.shape[1]) < 0.7)
            out.append(sets.apex + scale * (unit_gens @ w + 0.3 * u))
        else:
            pool = unit_gens if rng.random() < 0.5 else stab
            g = pool[:, rng.integers(pool.shape[1])]
            out.append(sets.apex + scale * (g + 10.0 ** rng.uniform(-3, 0) * u))
    return np.array(out)
