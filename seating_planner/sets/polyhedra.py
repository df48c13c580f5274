r"""
Small polyhedra in impulse space (dimension 2 or 3): H- and V-representations.

The sets the planner works with have at most a dozen facets in two or three
dimensions, so the conversions between the representations

.. math::

    S = \{p : A p \ge b\} = \operatorname{conv}(V) + \operatorname{cone}(R)

are done exactly by enumeration (facet normals as cross products of pairs of
generators, vertices as solutions of d active constraints), which is both
faster and more predictable at this size than a general double-description or
Qhull call (Qhull rejects the flat and coplanar inputs that occur here).
"""

from dataclasses import dataclass
import functools
import math
from typing import Optional, Tuple

import numpy as np
from scipy.optimize import linprog
from seating_planner.errors import DegenerateFixtureError
from seating_planner.sets.rows import (
    dedupe_rows, normalised_rows, row_norms, row_subsets, singular_value_bounds, TOL, unit_rows)


@functools.lru_cache(maxsize=256)
def _pair_cross_index(k: int) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """
    Return flat indices for the cross products of all row pairs of a ``(k, 3)`` array.

    Returns
    -------
    index : numpy.ndarray
        ``(4, m, 3)``, m = C(k, 2) pairs (i, j) in lexicographic order: with
        ``t = rows.ravel()[index]``, ``t[0] * t[1] - t[2] * t[3]`` is
        ``rows[i] x rows[j]``, the products and differences of
        :func:`numpy.cross` in its order.
    first, second : numpy.ndarray
        ``(m,)`` i and j.

    """
    pairs = row_subsets(k, 2)
    first, second = pairs[:, 0].copy(), pairs[:, 1].copy()
    roll1 = np.array([1, 2, 0])
    roll2 = np.array([2, 0, 1])
    i3, j3 = 3 * first[:, None], 3 * second[:, None]
    index = np.stack([i3 + roll1, j3 + roll2, i3 + roll2, j3 + roll1])
    for arr in (index, first, second):
        arr.setflags(write=False)
    return index, first, second


def _null_directions(rows: np.ndarray) -> np.ndarray:
    """
    Return unit vectors orthogonal to each stack of d-1 rows, ``(m, d-1, d) -> (m, d)``.

    Zero where the rows are dependent.
    """
    d = rows.shape[-1]
    if d == 3:
        a, b = rows[:, 0], rows[:, 1]
        n = np.empty(a.shape)
        n[:, 0] = a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1]
        n[:, 1] = a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2]
        n[:, 2] = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    else:
        n = np.stack([-rows[:, 0, 1], rows[:, 0, 0]], axis=-1)
    norm = row_norms(n)
    scale = np.multiply.reduce(row_norms(rows), axis=-1)
    ok = norm > TOL * np.maximum(scale, 1e-300)
    return np.divide(n, norm[:, None], out=np.zeros_like(n), where=ok[:, None])


def _subset_normals(rows: np.ndarray) -> np.ndarray:
    """
    Return the unit normals of the independent (d-1)-subsets of rows of norm about 1.

    The nonzero rows of ``_null_directions(rows[row_subsets(k, d - 1)])``, in the
    same order and with the same values; for d = 3 the cross products of all
    pairs are formed with one gather (:func:`_pair_cross_index`).

    Parameters
    ----------
    rows : numpy.ndarray
        ``(k, d)``, ``k >= d - 1``, norms about 1 (no overflow in the products).

    Returns
    -------
    numpy.ndarray
        ``(m, d)``.

    """
    k, d = rows.shape
    if d != 3:
        cand = _null_directions(rows[row_subsets(k, d - 1)])
        return cand[np.logical_or.reduce(cand != 0.0, axis=1)]
    index, first, second = _pair_cross_index(k)
    t = rows.ravel()[index]
    n = t[0] * t[1] - t[2] * t[3]                                   # (m, 3)
    norm = row_norms(n)
    row_norm = row_norms(rows)
    ok = norm > TOL * np.maximum(row_norm[first] * row_norm[second], 1e-300)
    # A row that passes has a component of at least norm / sqrt(3): nonzero after division.
    return n[ok] / norm[ok, None]


def _supporting(cand: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """
    Return the candidates c with ``rows @ c >= -TOL``, then the negated ones with ``<= TOL``.

    The rows of ``c`` from ``vstack([cand, -cand])`` with all of
    ``c @ rows.T >= -TOL``, in that order, with one matrix product.
    """
    dots = cand @ rows.T
    return np.concatenate([cand[np.logical_and.reduce(dots >= -TOL, axis=1)],
                           -cand[np.logical_and.reduce(dots <= TOL, axis=1)]])


def cone_facets(generators: np.ndarray) -> np.ndarray:
    r"""
    Facet normals of a full-dimensional cone, :math:`\operatorname{cone}(G) = \{x: N x \ge 0\}`.

    Every facet of a full-dimensional cone in :math:`\mathbb{R}^d`, d <= 3, is
    spanned by d - 1 independent generators lying on it, so the candidates are
    the normals of (d-1)-subsets of generators that support all of them.  The
    cone need not be pointed: a wedge that contains a line (two facets), a
    half-space (one facet) and the whole space (no facet, when the generators
    positively span :math:`\mathbb{R}^d`, as the friction-cone edges of a
    fixture in force closure do) are all returned correctly.

    Parameters
    ----------
    generators : numpy.ndarray
        Shape ``(g, d)``, d in {2, 3}, the generating rays (rows).

    Returns
    -------
    numpy.ndarray
        Shape ``(k, d)``, unit inward facet normals; ``k = 0`` for the whole space.

    Raises
    ------
    DegenerateFixtureError
        The cone is not full-dimensional (the generators span less than R^d).

    """
    gens = unit_rows(np.asarray(generators, dtype=float))
    d = gens.shape[1]
    # numpy.linalg.matrix_rank(gens, tol=1e-9) >= d, without its overhead: sigma_d(gens)
    # >= sigma_min of its first d rows (a row subset), bounded below by singular_value_bounds.
    surely = len(gens) >= d and singular_value_bounds(gens[:d].tolist())[0] > 2e-9
    if not surely and np.count_nonzero(np.linalg.svd(gens, compute_uv=False) > 1e-9) < d:
        raise DegenerateFixtureError(
            f'the cone of {len(gens)} generators is not full-dimensional in R^{d}')
    normals = _supporting(_subset_normals(gens), gens)
    return dedupe_rows(normals).reshape(-1, d)


def lineality_split(a_mat: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    r"""
    Split R^d into the lineality space of ``{p : A p >= b}`` and its complement.

    The lineality space is :math:`L = \{x : A x = 0\}` (the lines a non-empty
    set contains).  The set is pointed (has vertices) exactly when L = {0}.

    Parameters
    ----------
    a_mat : numpy.ndarray
        ``(k, d)`` rows of norm about 1 (``k = 0``: the whole space).

    Returns
    -------
    lineality, complement : numpy.ndarray
        ``(d, l)`` and ``(d, d - l)`` orthonormal bases (columns) of L and of
        its orthogonal complement (singular values above 1e-9 count).

    """
    k, d = a_mat.shape
    if k == 0:
        return np.eye(d), np.zeros((d, 0))
    _, sv, vt = np.linalg.svd(a_mat)
    rank = int(np.count_nonzero(sv > 1e-9 * max(float(sv[0]), 1e-300)))
    return vt[rank:].T.copy(), vt[:rank].T.copy()


def enumerate_vertices(a_mat: np.ndarray, b_vec: np.ndarray) -> np.ndarray:
    """
    Vertices of ``{p : A p >= b}`` by enumeration of d-subsets of active constraints.

    All the d-subsets are tested and solved in one batch; the vertices come in
    the lexicographic order of the first subset that gives each.

    Parameters
    ----------
    a_mat : numpy.ndarray
        ``(k, d)``, unit rows.
    b_vec : numpy.ndarray
        ``(k,)``.

    Returns
    -------
    numpy.ndarray
        ``(v, d)`` distinct vertices (possibly zero rows: empty or not pointed).

    """
    k, d = a_mat.shape
    if k < d:
        return np.zeros((0, d))
    return _solve_vertices(a_mat, b_vec, *_subset_dets(a_mat))


def _subset_dets(a_mat: np.ndarray) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return the d-subsets of rows ``(C(k, d), d)``, their matrices and absolute determinants."""
    combos = row_subsets(*a_mat.shape)
    subs = a_mat[combos]
    return combos, subs, np.abs(np.linalg.det(subs))


def _surely_pointed(abs_dets: np.ndarray, k: int, d: int) -> bool:
    r"""
    Return True when k unit rows surely have rank d in the sense of :func:`lineality_split`.

    There the rank is the number of singular values above :math:`10^{-9} \sigma_1`.
    For unit rows :math:`\sigma_1(A) \le \sqrt{k}`, and for any d rows S,
    :math:`\sigma_d(A) \ge \sigma_{min}(A_S) \ge |\det A_S| / d^{(d-1)/2}`
    (:func:`singular_value_bounds`), so a large subset determinant decides it
    (with a factor 2 margin); False means undecided.

    Parameters
    ----------
    abs_dets : numpy.ndarray
        ``(C(k, d),)`` absolute determinants of the d-subsets (:func:`_subset_dets`).
    k, d : int
        Number of rows and dimension.

    """
    return bool(abs_dets.max() > 2e-9 * math.sqrt(k) * d ** (0.5 * (d - 1)))


def _solve_vertices(a_mat: np.ndarray, b_vec: np.ndarray, combos: np.ndarray,
                    subs: np.ndarray, abs_dets: np.ndarray) -> np.ndarray:
    """Return the vertices of :func:`enumerate_vertices` from :func:`_subset_dets`."""
    d = a_mat.shape[1]
    regular = abs_dets >= 1e-10
    if regular.all():
        rhs = b_vec[combos]
    elif regular.any():
        subs, rhs = subs[regular], b_vec[combos[regular]]
    else:
        return np.zeros((0, d))
    x = np.linalg.solve(subs, rhs[..., None])[..., 0]
    scale = 1.0 + np.abs(b_vec).max()
    feasible = np.logical_and.reduce(x @ a_mat.T >= b_vec - 1e-9 * scale, axis=1)
    return dedupe_rows(x[feasible], tol=1e-8)


def extreme_rays(a_mat: np.ndarray) -> np.ndarray:
    """
    Extreme rays of the pointed recession cone ``{r : A r >= 0}``, unit rows ``(m, d)``.

    ``a_mat`` is ``(k, d)`` with unit rows.
    """
    k, d = a_mat.shape
    if k < d - 1:
        return np.zeros((0, d))
    return dedupe_rows(_supporting(_subset_normals(a_mat), a_mat))


def _facet_rows(a_mat: np.ndarray, b_vec: np.ndarray, vertices: np.ndarray,
                rays: np.ndarray) -> np.ndarray:
    r"""
    Return which inequalities are facets of a pointed, non-empty polyhedron.

    Row i is a facet when a vertex lies on its plane and the vertices and
    rays on it span d - 1 dimensions: the differences of the vertices on it
    from the first one on it, with the rays on it, have rank ``>= d - 1``
    (singular values above 1e-8, as ``numpy.linalg.matrix_rank(..., tol=1e-8)``).

    Most planes are decided by a lower bound of that singular value
    (:func:`_spans_facet`); the others by one batched SVD of these matrices
    padded with zero rows (which do not change the singular values).

    Parameters
    ----------
    a_mat : numpy.ndarray
        ``(k, d)`` unit rows.
    b_vec : numpy.ndarray
        ``(k,)``.
    vertices : numpy.ndarray
        ``(v, d)``, ``v >= 1``.
    rays : numpy.ndarray
        ``(r, d)`` extreme rays of the recession cone.

    Returns
    -------
    numpy.ndarray
        ``(k,)`` bool.

    """
    k, d = a_mat.shape
    v, r = len(vertices), len(rays)
    on_v = np.abs(vertices @ a_mat.T - b_vec) <= 1e-8 * (1.0 + np.abs(b_vec))     # (v, k)
    on_r = np.abs(rays @ a_mat.T) <= 1e-8 if r else np.zeros((0, k), dtype=bool)  # (r, k)
    vert, ray = vertices.tolist(), rays.tolist()
    facet = np.zeros(k, dtype=bool)
    undecided = []
    for i, (vs, rs) in enumerate(zip(on_v.T.tolist(), on_r.T.tolist())):
        on = [p for p, flag in zip(vert, vs) if flag]
        if not on:
            continue
        span = [[x - y for x, y in zip(p, on[0])] for p in on[1:]]
        span += [g for g, flag in zip(ray, rs) if flag]
        if _spans_facet(span, d):
            facet[i] = True
        else:
            undecided.append(i)
    if not undecided:
        return facet
    parts = []
    if v > 1:     # with one vertex its difference from itself is a zero row
        first = vertices[on_v.argmax(axis=0)]                                    # (k, d)
        parts.append(np.where(on_v.T[:, :, None], vertices - first[:, None, :], 0.0))
    if r:
        parts.append(np.where(on_r.T[:, :, None], rays, 0.0))
    rows = (v - 1 if v > 1 else 0) + r
    if rows < d:
        parts.append(np.zeros((k, d - rows, d)))
    span = np.concatenate(parts, axis=1) if len(parts) > 1 else parts[0]       # (k, n, d)
    sv = np.linalg.svd(span[undecided], compute_uv=False)                       # (u, d)
    facet[undecided] = sv[:, d - 2] > 1e-8
    return facet


def _spans_facet(span: list, d: int) -> bool:
    r"""
    Return True when rows ``span`` (lists of floats) surely have singular value d-1 above 1e-8.

    False means undecided.  For d = 2 the largest singular value is at least
    the largest row norm.  For d = 3, with u the longest row and w another,
    :math:`\sigma_2(span) \ge \sigma_2([u; w])` (rows of a submatrix) and
    :math:`\sigma_1 \sigma_2 = \lVert u \times w \rVert`,
    :math:`\sigma_1^2 \le |u|^2 + |w|^2` for the two rows, so

    .. math::

        \sigma_2(span)^2 \ge \frac{\lVert u \times w \rVert^2}{|u|^2 + |w|^2}.

    The bound must exceed twice the threshold plus 1e-13 times the Frobenius
    norm (far above the rounding of the singular values).
    """
    if not span:
        return False
    if d == 2:
        norms2 = [x * x + y * y for x, y in span]
        need = 2e-8 + 1e-13 * math.sqrt(sum(norms2))
        return max(norms2) > need * need
    norms2 = [x * x + y * y + z * z for x, y, z in span]
    need = 2e-8 + 1e-13 * math.sqrt(sum(norms2))
    top = max(range(len(span)), key=norms2.__getitem__)
    ux, uy, uz = span[top]
    for j, (wx, wy, wz) in enumerate(span):
        if j == top:
            continue
        cx, cy, cz = uy * wz - uz * wy, uz * wx - ux * wz, ux * wy - uy * wx
        if cx * cx + cy * cy + cz * cz > need * need * (norms2[top] + norms2[j]):
            return True
    return False


@dataclass(frozen=True)
class ImpulseSet:
    r"""
    A convex polyhedron of impulses, :math:`\{p : A p \ge b\}`, in both representations.

    Attributes
    ----------
    A : numpy.ndarray
        ``(k, d)`` unit rows, no duplicates, none redundant (so ``A p - b`` is
        the distance of p to each facet plane).
    b : numpy.ndarray
        ``(k,)``.
    vertices : numpy.ndarray
        ``(v, d)`` points of a V-representation, :math:`S = \operatorname{conv}(V)
        + \operatorname{cone}(R)`.  For a pointed set (:attr:`pointed`) they
        are its vertices: the single apex for a translated cone; sorted by
        kinetic-energy cost when a mass matrix is given to :meth:`from_h`.  A
        set that contains a line has no vertex: then one point of the set (the
        apex of a translated cone; from :meth:`from_h` the vertex of its
        intersection with the complement of the lineality space).  No rows
        when the set is empty.
    generators : numpy.ndarray
        ``(g, d)`` generators R of the recession cone: its extreme rays for a
        pointed set from :meth:`from_h`, the given generators of a translated
        cone; a set that contains a line also has both directions of a basis
        of its lineality space among them.
    empty : bool
        True when no impulse satisfies the inequalities.

    Notes
    -----
    The unusual sets are represented exactly: the whole space has no row in
    ``A`` (margin +inf, every ray meets it from t = 0), a half-space one row,
    a wedge two rows whose planes share a line.

    """

    A: np.ndarray
    b: np.ndarray
    vertices: np.ndarray
    generators: np.ndarray
    empty: bool = False

    @property
    def dim(self) -> int:
        """Return the dimension d of impulse space."""
        return self.A.shape[1]

    @property
    def apex(self) -> Optional[np.ndarray]:
        """Return the first vertex (the apex of a translated cone), ``None`` when empty."""
        return None if self.empty or len(self.vertices) == 0 else self.vertices[0]

    @property
    def whole_space(self) -> bool:
        """Return whether the set is all of R^d (no inequality)."""
        return not self.empty and len(self.A) == 0

    @property
    def pointed(self) -> bool:
        """Return whether the set has vertices: non-empty and ``A`` of rank d (no line inside)."""
        return not self.empty and lineality_split(self.A)[0].shape[1] == 0

    def margin(self, p: np.ndarray) -> np.ndarray:
        r"""
        Return the signed distance inside, :math:`\min_i (A_i p - b_i)`, for ``(..., d)``.

        +inf for the whole space, -inf for the empty set.
        """
        p = np.asarray(p, dtype=float)
        if self.empty:
            return np.full(p.shape[:-1], -np.inf)
        return np.min(p @ self.A.T - self.b, axis=-1, initial=np.inf)

    def contains(self, p: np.ndarray, tol: float = 1e-9) -> np.ndarray:
        """Whether each impulse of shape ``(..., d)`` lies in the set (within ``tol``)."""
        p = np.asarray(p, dtype=float)
        scale = 1.0 + np.max(np.abs(p), axis=-1)
        return self.margin(p) >= -tol * scale

    def ray_intervals(self, directions: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        r"""
        Magnitudes t >= 0 for which :math:`t\,g` lies in the set, for each direction g.

        .. math::

            [t_{min}, t_{max}] = \{t \ge 0 : t\, A g \ge b\}

        Parameters
        ----------
        directions : numpy.ndarray
            ``(..., d)``.

        Returns
        -------
        t_min, t_max : numpy.ndarray
            Shape ``(...)``; ``t_max = inf`` for a half line (``[0, inf)`` for
            every direction of the whole space); empty intervals have
            ``t_min > t_max`` (``t_min = inf``, ``t_max = -inf``).

        """
        g = np.asarray(directions, dtype=float)
        shape = g.shape[:-1]
        if self.empty:
            return np.full(shape, np.inf), np.full(shape, -np.inf)
        ag = g @ self.A.T
        tol = TOL * row_norms(g)[..., None]
        pos = ag > tol
        neg = ag < -tol
        with np.errstate(divide='ignore', invalid='ignore'):
            ratio = self.b / ag
        lower = np.maximum(np.where(pos, ratio, -np.inf).max(axis=-1, initial=-np.inf), 0.0)
        upper = np.where(neg, ratio, np.inf).min(axis=-1, initial=np.inf)
        bad = lower > upper
        blocking = self.b > TOL * (1.0 + np.abs(self.b))
        if blocking.any():      # a facet with b > 0 that the ray runs parallel to
            bad |= np.logical_or.reduce(~(pos | neg) & blocking, axis=-1)
        t_min = np.where(bad, np.inf, lower)
        t_max = np.where(bad, -np.inf, upper)
        return t_min, t_max

    @classmethod
    def from_h(cls, a_mat: np.ndarray, b_vec: np.ndarray,
               cost: Optional[np.ndarray] = None) -> 'ImpulseSet':
        """
        Build the set from inequalities, removing duplicate and redundant rows.

        Parameters
        ----------
        a_mat : numpy.ndarray
            ``(k, d)``, rows need not be normalised; zero rows must have b <= 0.
        b_vec : numpy.ndarray
            ``(k,)``.
        cost : numpy.ndarray, optional
            ``(d, d)`` positive definite matrix used to order the vertices by
            ``v^T cost v`` (least first).

        Returns
        -------
        ImpulseSet

        """
        a_mat = np.asarray(a_mat, dtype=float)
        b_vec = np.asarray(b_vec, dtype=float)
        d = a_mat.shape[1]
        rows = normalised_rows(a_mat, b_vec)
        if rows is None:
            return cls._empty(d)
        a_mat, b_vec = rows[:, :d], rows[:, d]
        k = len(a_mat)
        subsets = _subset_dets(a_mat) if k >= d else None
        if subsets is None or not _surely_pointed(subsets[2], k, d):
            lineality, complement = lineality_split(a_mat)
            if lineality.shape[1]:
                return cls._with_lineality(a_mat, b_vec, lineality, complement, cost)
        vertices = (np.zeros((0, d)) if subsets is None
                    else _solve_vertices(a_mat, b_vec, *subsets))
        rays = extreme_rays(a_mat)
        if len(vertices) == 0:
            # Pointed, so empty (up to rounding: an LP decides).
            feasible = linprog(np.zeros(d), A_ub=-a_mat, b_ub=-b_vec, bounds=[(None, None)] * d,
                               method='highs')
            if feasible.status != 0:
                return cls._empty(d)
            for arr in (a_mat, b_vec, vertices, rays):
                arr.setflags(write=False)
            return cls(A=a_mat, b=b_vec, vertices=vertices, generators=rays, empty=False)
        keep = _facet_rows(a_mat, b_vec, vertices, rays)
        return cls._finish(a_mat[keep], b_vec[keep], vertices, rays, cost)

    @classmethod
    def _finish(cls, a_mat: np.ndarray, b_vec: np.ndarray, vertices: np.ndarray,
                rays: np.ndarray, cost: Optional[np.ndarray]) -> 'ImpulseSet':
        """Order the vertices by cost, freeze the arrays and build the set."""
        if cost is not None and len(vertices) > 1:
            energy = np.einsum('ij,jk,ik->i', vertices, cost, vertices)
            vertices = vertices[np.argsort(energy, kind='stable')]
        for arr in (a_mat, b_vec, vertices, rays):
            arr.setflags(write=False)
        return cls(A=a_mat, b=b_vec, vertices=vertices, generators=rays, empty=False)

    @classmethod
    def _with_lineality(cls, a_mat: np.ndarray, b_vec: np.ndarray, lineality: np.ndarray,
                        complement: np.ndarray, cost: Optional[np.ndarray]) -> 'ImpulseSet':
        r"""
        Build a set that contains a line, :math:`S = L \oplus (S \cap L^\perp)`.

        Every row of A is orthogonal to L, so in coordinates y of
        :math:`L^\perp` (``x = Q y``) the rows ``A Q`` keep unit length and
        :math:`S \cap L^\perp = \{y : A Q y \ge b\}` is pointed: its
        vertices, extreme rays and facets are found there, and the basis of L
        is added to the rays with both signs.
        """
        d = a_mat.shape[1]
        both = np.vstack([lineality.T, -lineality.T])
        r = complement.shape[1]
        if r == 0:      # no inequality left: the whole space
            return cls._finish(np.zeros((0, d)), np.zeros(0), np.zeros((1, d)), both, cost)
        aq = a_mat @ complement                                           # (k, r)
        y_vertices = enumerate_vertices(aq, b_vec)
        if len(y_vertices) == 0:
            return cls._empty(d)
        if r == 1:
            col = aq[:, 0]
            y_rays = np.array([[s] for s in (1.0, -1.0)
                               if np.all(s * col >= -TOL)]).reshape(-1, 1)
            on = np.abs(y_vertices @ aq.T - b_vec) <= 1e-8 * (1.0 + np.abs(b_vec))
            keep = np.logical_or.reduce(on, axis=0)
        else:
            y_rays = extreme_rays(aq)
            keep = _facet_rows(aq, b_vec, y_vertices, y_rays)
        vertices = y_vertices @ complement.T
        rays = np.vstack([y_rays @ complement.T, both])
        return cls._finish(a_mat[keep], b_vec[keep], vertices, rays, cost)

    @classmethod
    def translated_cone(cls, apex: np.ndarray, generators: np.ndarray) -> 'ImpulseSet':
        """
        Return the set ``apex + cone(generators)`` (generators kept as given, unnormalised).

        ``vertices`` is the apex alone: the vertex of a pointed cone, and for a
        cone that contains a line (a wedge, a half-space, the whole space: see
        :func:`cone_facets`) the point from which the generators span the set.

        Raises
        ------
        DegenerateFixtureError
            The generators span less than R^d (the set is flat).

        """
        apex = np.array(apex, dtype=float)
        gens = np.array(generators, dtype=float)
        d = apex.shape[0]
        normals = None
        if gens.shape == (d, d):
            # Simplicial cone: p = apex + G^T w, w >= 0  <=>  G^-T (p - apex) >= 0,
            # when sigma_min(G) > 1e-9 sigma_max(G) (singular values only when undecided).
            low, high = singular_value_bounds(gens.tolist())
            regular = low > 2e-9 * high
            if not regular:
                sv = np.linalg.svd(gens, compute_uv=False)
                regular = sv[-1] > 1e-9 * sv[0]
            if regular:
                normals = unit_rows(np.linalg.inv(gens.T))
        if normals is None:
            normals = cone_facets(gens)
        b_vec = normals @ apex
        for arr in (normals, b_vec, gens):
            arr.setflags(write=False)
        vertices = apex[None, :]
        vertices.setflags(write=False)
        return cls(A=normals, b=b_vec, vertices=vertices, generators=gens, empty=False)

    @classmethod
    def _empty(cls, d: int) -> 'ImpulseSet':
        return cls(A=np.zeros((0, d)), b=np.zeros(0), vertices=np.zeros((0, d)),
                   generators=np.zeros((0, d)), empty=True)

    def intersect(self, other: 'ImpulseSet', cost: Optional[np.ndarray] = None) -> 'ImpulseSet':
        """Intersection of two sets (H-representations stacked, then cleaned)."""
        if self.empty or other.empty:
            return self._empty(self.dim)
        return ImpulseSet.from_h(np.concatenate([self.A, other.A]),
                                 np.concatenate([self.b, other.b]), cost=cost)

    def to_dict(self) -> dict:
        """
        JSON-ready dictionary: ``A`` (rows), ``b``, ``apex``, ``vertices``, ``generators``...

        Also ``pointed`` (``vertices`` are vertices; otherwise one point of a
        set that contains a line) and ``whole_space`` (no inequality).
        """
        apex = self.apex
        return {
            'pointed': bool(self.pointed),
            'whole_space': bool(self.whole_space),
            'A': self.A.tolist(),
            'b': self.b.tolist(),
            'apex': None if apex is None else apex.tolist(),
            'vertices': self.vertices.tolist(),
            'generators': self.generators.tolist(),
            'empty': bool(self.empty),
        }
