"""
Cone tests of the push-region search: does a piece's wrench cone meet the target set.

Certificates for *in* (every ray of the cone meets S) and *out* (an exact separating
plane, or a facet that no ray can cross, for the piece cone or for the cone of one
friction-edge family), batched over the pieces of a level. The proofs: doc/theory.md
(push_region).
"""

from dataclasses import dataclass

import numpy as np

from seating_planner.errors import DegenerateFixtureError, InvalidInputError
from seating_planner.sets.polyhedra import cone_facets, ImpulseSet, TOL


#: Piece statuses, in the order of the integer codes used internally.
STATUSES = ('in', 'out', 'partial')


_IN, _OUT, _PARTIAL, _UNDECIDED = 0, 1, 2, 3


#: A separating normal must make an angle of at least this (radians, as a dot
#: product of unit vectors) with every generator of the piece cone.  It is well
#: above the 1e-9 tolerance of :meth:`ImpulseSet.ray_intervals`, so a piece
#: declared *out* never holds a point that the point test accepts by rounding.
OUT_MARGIN = 1e-7


#: Tolerance on the dot products of unit vectors in the separating-plane test.
_DOT_TOL = 1e-12


def _norms(v: np.ndarray) -> np.ndarray:
    """Norms over the last axis: the arithmetic of :func:`numpy.linalg.norm`, less overhead."""
    return np.sqrt(np.add.reduce(v * v, axis=-1))


def _unit(v: np.ndarray) -> np.ndarray:
    norm = _norms(v)[..., None]
    return np.divide(v, norm, out=np.zeros_like(v), where=norm > 0)


@dataclass(frozen=True)
class TargetCone:
    r"""
    The closure of :math:`K = \operatorname{cone}(S)`, prepared for the cone tests.

    Attributes
    ----------
    empty : bool
        S is empty (K = {0}).
    whole : bool
        The origin is inside S, so K is the whole space.
    generators : numpy.ndarray
        ``(g, 3)`` unit generators :math:`s_j` of K: the nonzero vertices and
        the recession rays of S.
    facets : numpy.ndarray
        ``(f, 3)`` unit inward facet normals of K (``K = {x : F x >= 0}``).
    cross_maps : numpy.ndarray
        ``(3, 3 g)``, :math:`c\,X = (c \times s_1, \dots, c \times s_g)`.
    blocking : numpy.ndarray
        ``(k, 3)`` the facet normals :math:`A_k` of S with :math:`b_k > 0`: every
        impulse of S has :math:`A_k p \ge b_k > 0`, so no ray in the closed
        half-space :math:`A_k x \le 0` meets S.
    a_t, b, parallel_blocks : numpy.ndarray
        ``(3, f)`` :math:`A^T`, ``(f, 1)`` b and ``(f, 1)`` bool (the rows that
        :meth:`ImpulseSet.ray_intervals` treats as blocking a parallel ray; None
        when there is none), for :func:`_rays_meet`.

    """

    empty: bool
    whole: bool
    generators: np.ndarray
    facets: np.ndarray
    cross_maps: np.ndarray
    blocking: np.ndarray
    a_t: np.ndarray = None
    b: np.ndarray = None
    parallel_blocks: np.ndarray = None


def target_cone(target: ImpulseSet) -> TargetCone:
    """
    Return the closed cone of ``target`` (3-D), computed once per call of the region search.

    Raises
    ------
    InvalidInputError
        The target is not 3-D.

    """
    none = np.zeros((0, 3))
    if target.empty:
        return TargetCone(True, False, none, none, np.zeros((3, 0)), none)
    if target.dim != 3:
        raise InvalidInputError(f'the target set must be 3-dimensional (fx, fy, moment), '
                                f'got dimension {target.dim}', field='target')
    b_vec = target.b
    scale = 1.0 + float(np.abs(b_vec).max(initial=0.0))
    # target.margin(0) = min_i (0 - b_i) (+inf without rows): the origin is inside S.
    if -float(b_vec.max(initial=-np.inf)) > 1e-9 * scale:
        return TargetCone(False, True, none, none, np.zeros((3, 0)), none)
    # Unit generators: the vertices of norm above 1e-12 scale, then the rays (nonzero).
    rows = np.concatenate([target.vertices, target.generators])
    norms = np.sqrt(np.add.reduce(rows * rows, axis=1))      # numpy.linalg.norm(rows, axis=1)
    keep = (norms > 0.0) & (norms < np.inf)
    keep[:len(target.vertices)] &= norms[:len(target.vertices)] > 1e-12 * scale
    gens = rows[keep] / norms[keep, None]
    try:
        facets = cone_facets(gens)
    except DegenerateFixtureError:
        # Not full-dimensional: all pair normals that support the cone.
        i, j = np.triu_indices(len(gens), 1)
        pairs = _unit(np.cross(gens[i], gens[j]))
        pairs = pairs[np.linalg.norm(pairs, axis=1) > 0]
        facets = np.vstack([pairs, -pairs])
        facets = facets[np.all(facets @ gens.T >= -_DOT_TOL, axis=1)]
    a_mat = np.asarray(target.A, dtype=float)
    parallel_blocks = (b_vec > TOL * (1.0 + np.abs(b_vec)))[:, None]
    return TargetCone(False, False, gens, facets, _cross_maps(gens),
                      a_mat[b_vec > 1e-9 * scale], np.ascontiguousarray(a_mat.T), b_vec[:, None],
                      parallel_blocks if parallel_blocks.any() else None)


#: Row k of the map of s (k-th component of c in c x s), as columns of [0, s, -s]:
#: (0, -s_z, s_y), (s_z, 0, -s_x), (-s_y, s_x, 0).
_CROSS_COLUMNS = np.array([[0, 6, 2], [3, 0, 4], [5, 1, 0]])


def _cross_maps(gens: np.ndarray) -> np.ndarray:
    r"""
    Return the ``(3, 3 g)`` matrix X with :math:`c\,X = (c \times s_1, \dots, c \times s_g)`.

    Columns 3 j to 3 j + 2 are the map of :math:`s_j`, whose row k is what the
    k-th component of c contributes to :math:`c \times s_j`; gathered from the
    columns of :math:`[0, s, -s]`.
    """
    signed = np.concatenate([np.zeros((len(gens), 1)), gens, -gens], axis=1)    # (g, 7)
    return signed[:, _CROSS_COLUMNS].transpose(1, 0, 2).reshape(3, 3 * len(gens))


def _rays_meet(g: np.ndarray, target: ImpulseSet, cone: TargetCone) -> np.ndarray:
    """
    Return ``t_min <= t_max`` of :meth:`ImpulseSet.ray_intervals` for rays ``g (n, 3)``.

    The same arithmetic (so the same booleans to the last bit), laid out with the
    facets along the first axis: numpy reduces a short last axis one row at a time.
    """
    if cone.a_t is None or not len(cone.b):          # empty, whole-space or origin in S
        t_min, t_max = target.ray_intervals(g)
        return t_min <= t_max
    ag = np.ascontiguousarray((g @ cone.a_t).T)                        # (f, n)
    gx, gy, gz = g.T
    tol = TOL * np.sqrt(gx * gx + gy * gy + gz * gz)
    pos = ag > tol
    neg = ag < -tol
    crossing = pos | neg
    # The quotients of the other rows are left uninitialised: the reductions skip them.
    ratio = np.divide(cone.b, ag, out=None, where=crossing)
    lower = np.maximum.reduce(ratio, axis=0, where=pos, initial=0.0)
    upper = np.minimum.reduce(ratio, axis=0, where=neg, initial=np.inf)
    meets = lower <= upper
    if cone.parallel_blocks is not None:     # a facet with b > 0 that the ray runs parallel to
        meets &= ~np.logical_or.reduce(cone.parallel_blocks & ~crossing, axis=0)
    return meets


_PAIR_I, _PAIR_J = np.triu_indices(4, 1)


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross products of ``(..., 3)`` arrays (cheaper than :func:`numpy.cross` on small ones)."""
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]
    out[..., 1] = a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]
    out[..., 2] = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return out


def separated_from_cone(rays: np.ndarray, generators: np.ndarray, facets: np.ndarray,
                        margin: float = OUT_MARGIN, cross_maps: np.ndarray = None
                        ) -> np.ndarray:
    r"""
    Decide, for many cones C, whether C and the cone K meet only at the origin.

    Parameters
    ----------
    rays : numpy.ndarray
        ``(m, 4, 3)`` generators :math:`c_i` of each cone C.
    generators : numpy.ndarray
        ``(g, 3)`` unit generators :math:`s_j` of the closed cone K.
    facets : numpy.ndarray
        ``(f, 3)`` unit facet normals of K (``K = {x : F x >= 0}``).
    margin : float
        Required :math:`-\hat{h} \cdot \hat{c}_i` of the separating normal.
    cross_maps : numpy.ndarray, optional
        ``(3, 3 g)`` matrix with :math:`c\,X = (c \times s_1, ..., c \times s_g)`
        (computed from ``generators`` when omitted).

    Returns
    -------
    numpy.ndarray
        ``(m,)`` bool, True when a separating normal h was found with

        .. math::

            \hat{h} \cdot \hat{c}_i < -\text{margin}\ \forall i, \qquad
            \hat{h} \cdot s_j \ge -10^{-9}\ \forall j,

        so :math:`C \cap K = \{0\}`.

    Notes
    -----
    By Motzkin's transposition theorem :math:`C \cap K = \{0\}` exactly when
    some h has :math:`h \cdot c_i < 0` for all i and :math:`h \cdot s_j \ge 0` for
    all j.  The closure of that set of normals is the polyhedral cone
    :math:`D = \{h : h \cdot c_i \le 0,\ h \cdot s_j \ge 0\}`, pointed when
    the :math:`c_i, s_j` span :math:`\mathbb{R}^3`.  Its extreme rays have two
    independent active constraints, so they are among the candidates of the
    3-D separating-axis theorem for two polyhedral cones:

    * :math:`\pm\, c_i \times c_k` (facet normals of C),
    * the facet normals of K (which are :math:`\pm\, s_j \times s_l`),
    * :math:`\pm\, c_i \times s_j` (an edge of C with an extreme ray of K).

    D is the cone of the candidates that satisfy its inequalities, and if a
    strict separator exists it is a nonnegative combination of them in which,
    for each i, some term has :math:`h \cdot c_i < 0`; then the *sum* of all
    the feasible unit candidates is strict as well.  So the test sums the
    feasible candidates (each with the sign that makes it feasible) and checks
    the sum; this also finds the separators that no single candidate gives (a
    facet normal of C is orthogonal to two of its generators).  Any vector
    that passes the final check separates, however it was found, so the
    test never reports a false *out*; it is exact up to the tolerances
    :data:`OUT_MARGIN` and 1e-12 (dot products of unit vectors).  When no
    separator is found the piece is simply not *out*.

    """
    m = rays.shape[0]
    g = generators.shape[0]
    if m == 0 or g == 0:
        return np.zeros(m, dtype=bool)
    if cross_maps is None:
        cross_maps = np.concatenate([_cross(np.eye(3), s) for s in generators], axis=1)
    unit = rays / np.sqrt(_dot3(rays, rays))[..., None]
    return _separated_unit(unit, generators, facets, margin, cross_maps)


#: Rows of the transposed unit rays of :func:`_separated_unit` (``(12, m)``, component k
#: of ray i in row ``3 i + k``) that give, taken at these ``(4, 3, 6)`` indices, the
#: factors ``a_y, b_z, a_z, b_y`` (and cyclically, per component) of the pair cross
#: products ``a x b = a_yzx b_zxy - a_zxy b_yzx`` of the pairs (:data:`_PAIR_I`, :data:`_PAIR_J`).
_NEXT, _AFTER = np.array([[1], [2], [0]]), np.array([[2], [0], [1]])
_PAIR_ROWS = np.stack([3 * _PAIR_I + _NEXT, 3 * _PAIR_J + _AFTER,
                       3 * _PAIR_I + _AFTER, 3 * _PAIR_J + _NEXT])


def _dot3(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """
    Return ``u . v`` over the last axis (length 3) of broadcast arrays, by components.

    Elementwise products and sums instead of a stacked matrix product, which
    numpy computes one small matrix at a time (slow for many pieces).
    """
    return u[..., 0] * v[..., 0] + u[..., 1] * v[..., 1] + u[..., 2] * v[..., 2]


def _dot3_first(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Return ``u . v`` over the first axis (length 3): :func:`_dot3`'s arithmetic."""
    return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]


def _separated_unit(cu: np.ndarray, generators: np.ndarray, facets: np.ndarray, margin: float,
                    cross_maps: np.ndarray) -> np.ndarray:
    """
    :func:`separated_from_cone` of unit rays ``cu (m, 4, 3)``, all pieces at once.

    The arrays are laid out with the components first and the pieces last
    (``(3, candidates, m)``), so that numpy's loops run over the pieces and the
    reductions over the constraints are not along a short last axis.  The sum
    of the weighted candidates runs over an outer axis, in the candidates'
    order, for every m (numpy's pairwise summation is for the innermost axis).
    """
    m, g, f = cu.shape[0], generators.shape[0], facets.shape[0]
    q = 6 + 4 * g + f
    rows = cu.reshape(m, 12).T                                        # (12, m)
    cand = np.empty((3, q, m))
    pair = rows[_PAIR_ROWS]                                           # (4, 3, 6, m)
    np.subtract(pair[0] * pair[1], pair[2] * pair[3], out=cand[:, :6])
    cand[:, 6:6 + 4 * g] = (cu.reshape(4 * m, 3) @ cross_maps).reshape(m, 4 * g, 3).T
    cand[:, 6 + 4 * g:] = facets.T[:, :, None]
    norm = np.sqrt(_dot3_first(cand, cand))                           # (q, m)
    cand /= np.maximum(norm, 1e-300)
    # Constraints of D as v . h <= 0: v = c_i and v = -s_j; then h itself (for |h|).
    cons = np.empty((3, 5 + g, m))
    cons[:, :4] = rows.reshape(4, 3, m).transpose(1, 0, 2)
    np.negative(generators.T[:, :, None], out=cons[:, 4:4 + g])
    dots = _dot3_first(cons[:, :4 + g, None, :], cand[:, None, :, :])   # (4 + g, q, m)
    feasible = np.subtract(dots.max(axis=0) <= _DOT_TOL, dots.min(axis=0) >= -_DOT_TOL,
                           dtype=float)                               # 1: h, -1: -h, 0: neither
    weight = np.where(norm > 1e-12, feasible, 0.0)
    terms = np.empty((q, 3, m))
    np.multiply(weight[:, None, :], cand.transpose(1, 0, 2), out=terms)
    terms.sum(axis=0, out=cons[:, 4 + g])                             # h, (3, m)
    dots = _dot3_first(cons[:, 4 + g, None, :], cons)                 # (5 + g, m), then |h|^2
    size = np.sqrt(dots[4 + g])
    check = dots[:4 + g] / np.maximum(size, 1e-300)
    return ((size > 1e-12) & (check[:4].max(axis=0) < -margin)
            & (check[4:].max(axis=0) <= 1e-9))


#: The cones a piece is tested with, as rows of its rays: the piece cone (rays 0-3 of
#: ``(k, 4, 3)`` or ``(k, 8, 3)``) and, with the edge rays (4-7), the cones of the
#: clockwise and of the counter-clockwise friction-edge family.
_CONES = {4: np.array([[0, 1, 2, 3]]),
          8: np.array([[0, 1, 2, 3], [0, 1, 4, 5], [6, 7, 2, 3]])}


def _classify(rays: np.ndarray, valid: np.ndarray, target: ImpulseSet,
              cone: TargetCone) -> np.ndarray:
    """
    Status codes (in / out / undecided) of pieces with cones ``rays``.

    ``rays`` is ``(k, 4, 3)``, the piece cones, or ``(k, 8, 3)``, the piece
    cones followed by their edge rays (pusher friction; see
    :meth:`seating_planner.pushing.push_region.pieces._PieceLevels.pieces`).  *In*: the
    four rays of the piece cone meet S.  *Out*: the piece cone, or (with the
    edge rays) the cone of one friction-edge family, meets cone(S) only at the
    origin or lies behind a blocking facet of S.  The separating-plane test
    runs only on cones none of whose generators meets S (a generator in S
    lies in cone(S); :data:`OUT_MARGIN` keeps the two exclusive) and only for
    the pieces that no facet blocks.
    """
    status = np.full(rays.shape[0], _UNDECIDED, dtype=int)
    if cone.empty:
        status[valid] = _OUT
        return status
    if not valid.all():
        idx = np.flatnonzero(valid)
        sub = _classify(rays[idx], np.ones(len(idx), dtype=bool), target, cone)
        status[idx] = sub
        return status
    ray_meets = _rays_meet(rays.reshape(-1, 3), target, cone).reshape(rays.shape[:2])
    meets = ray_meets[:, 0] & ray_meets[:, 1] & ray_meets[:, 2] & ray_meets[:, 3]
    status[meets] = _IN
    if cone.whole or meets.all():
        return status
    rest = np.flatnonzero(~meets)
    unit = rays[rest]                                                 # (m, 4 or 8, 3)
    square = unit * unit
    unit = unit / np.sqrt(square[..., 0] + square[..., 1] + square[..., 2])[..., None]
    cones = _CONES[unit.shape[1]]
    # A cone is a candidate when none of its generators meets S.
    cand = (~ray_meets[rest][:, cones]).all(axis=2)                   # (m, cones)
    out = np.zeros(len(rest), dtype=bool)
    # Pieces that a facet of S blocks are out; only the others need a separating plane.
    if len(cone.blocking):
        behind = (unit.reshape(-1, 3) @ cone.blocking.T <= _DOT_TOL).reshape(
            unit.shape[0], unit.shape[1], -1)                          # (m, rays, facets)
        out = (cand & behind[:, cones].all(axis=2).any(axis=2)).any(axis=1)
    left = cand & ~out[:, None]
    if left.any():
        piece, which = np.nonzero(left)
        separated = _separated_unit(unit[piece[:, None], cones[which]], cone.generators,
                                    cone.facets, OUT_MARGIN, cone.cross_maps)
        out[piece[separated]] = True
    status[rest[out]] = _OUT
    return status
