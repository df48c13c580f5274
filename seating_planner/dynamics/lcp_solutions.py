r"""
All solutions of a small linear complementarity problem, by enumerating its modes.

:func:`all_lcp_solutions` returns every solution of ``w = B z + b, 0 <= w _|_ z >= 0`` for
n <= :data:`MAX_SIZE` (points and continua), from a per-matrix table of the 2^n modes
(:func:`mode_table`). General LCP code: :mod:`seating_planner.sets.nonuniqueness` uses it.
"""

from dataclasses import dataclass, field
import functools
import itertools
import time
from typing import Dict, List, Tuple

import numpy as np

from seating_planner.errors import InvalidInputError

#: Largest LCP size enumerated (2^n modes).
MAX_SIZE = 12

#: A singular value below this fraction of the largest one (of the whole B) counts as zero.
RANK_RTOL = 1e-10

#: Relative tolerance under which two solutions are the same (see :func:`_dedupe`).
DEDUPE_RTOL = 1e-7


#: Number of mode tables kept by :func:`mode_table`.
_CACHE_SIZE = 4


@dataclass(frozen=True)
class _ModeGroup:
    r"""
    The modes of one nullity d, as dense stacks.

    Attributes
    ----------
    masks : numpy.ndarray
        ``(g, n)`` bool, True where z_j may be non-zero.
    Z : numpy.ndarray
        ``(g, n, n)``: the particular solution :math:`z = Z b`,
        :math:`z_\alpha = -B_{\alpha\alpha}^+ b_\alpha`.
    Nz : numpy.ndarray
        ``(g, n, d)``: null directions of :math:`B_{\alpha\alpha}` in z (zero
        outside alpha).
    Nx : numpy.ndarray
        ``(g, n, d)``: the same directions in the mode's basic variables
        :math:`x = (z_\alpha, w_{\bar\alpha})`.
    fixed : numpy.ndarray
        ``(g, n)`` bool: rows of ``Nx`` that are zero (x_j does not move).

    """

    masks: np.ndarray
    Z: np.ndarray
    Nz: np.ndarray
    Nx: np.ndarray
    fixed: np.ndarray


@dataclass(frozen=True)
class ModeTable:
    """
    The complementary modes of an LCP matrix B, analysed once.

    Attributes
    ----------
    B : numpy.ndarray
        ``(n, n)``, read-only copy.
    groups : dict
        Nullity d -> the modes of that nullity (d = 0: the regular modes), as
        stacks of particular-solution maps and null directions.
    elapsed : float
        Time the analysis took [s].

    """

    B: np.ndarray
    groups: Dict[int, _ModeGroup]
    elapsed: float

    @property
    def n(self) -> int:
        """Return the LCP size n."""
        return self.B.shape[0]

    @property
    def n_singular(self) -> int:
        """Return the number of singular modes."""
        return sum(len(g.masks) for d, g in self.groups.items() if d > 0)


def _all_masks(n: int) -> np.ndarray:
    """Return the 2^n modes as an ``(2^n, n)`` bool array, bit j of the index = z_j basic."""
    return ((np.arange(2 ** n)[:, None] >> np.arange(n)[None, :]) & 1).astype(bool)


def _build_table(B: np.ndarray) -> ModeTable:
    """Analyse every principal submatrix of ``B`` (batched SVD per size)."""
    start = time.perf_counter()
    n = B.shape[0]
    masks = _all_masks(n)
    sizes = masks.sum(axis=1)
    thresh = RANK_RTOL * max(1.0, float(np.abs(B).max()))
    by_d: Dict[int, List[Tuple[np.ndarray, np.ndarray, np.ndarray]]] = {}
    for k in range(n + 1):
        idx = np.flatnonzero(sizes == k)
        count = len(idx)
        mk = masks[idx]
        Z = np.zeros((count, n, n))
        if k == 0:
            by_d.setdefault(0, []).append((mk, Z, np.zeros((count, n, 0))))
            continue
        cols = np.nonzero(mk)[1].reshape(count, k)
        sub = B[cols[:, :, None], cols[:, None, :]]
        u, s, vt = np.linalg.svd(sub)
        rank = np.sum(s > thresh * k, axis=1)
        sinv = np.divide(1.0, s, out=np.zeros_like(s), where=s > thresh * k)
        pinv = np.einsum('cji,cj,clj->cil', vt, sinv, u)
        rows = np.arange(count)[:, None, None]
        Z[rows, cols[:, :, None], cols[:, None, :]] = -pinv
        for r in np.unique(rank):
            sel = rank == r
            d = k - int(r)
            Nz = np.zeros((int(sel.sum()), n, d))
            if d:
                null = np.transpose(vt[sel][:, int(r):, :], (0, 2, 1))
                Nz[np.arange(len(null))[:, None, None], cols[sel][:, :, None],
                   np.arange(d)[None, None, :]] = null
            by_d.setdefault(d, []).append((mk[sel], Z[sel], Nz))
    groups = {}
    for d, parts in sorted(by_d.items()):
        mk = np.concatenate([p[0] for p in parts])
        nz = np.concatenate([p[2] for p in parts])
        nx = np.where(mk[:, :, None], nz, np.einsum('ij,gjd->gid', B, nz))
        # Entries at rounding level are zero: a row of the size of the rounding
        # errors would make a far-away spurious vertex.
        tiny = 1e-12 * max(1.0, float(np.abs(B).max()))
        nx = np.where(np.abs(nx) <= tiny, 0.0, nx)
        fixed = np.all(nx == 0.0, axis=2)
        group = _ModeGroup(masks=mk, Z=np.concatenate([p[1] for p in parts]), Nz=nz, Nx=nx,
                           fixed=fixed)
        for arr in (group.masks, group.Z, group.Nz, group.Nx, group.fixed):
            arr.setflags(write=False)
        groups[d] = group
    B = B.copy()
    B.setflags(write=False)
    return ModeTable(B=B, groups=groups, elapsed=time.perf_counter() - start)


_TABLES: Dict[bytes, ModeTable] = {}


def mode_table(B: np.ndarray) -> ModeTable:
    """
    Return the mode analysis of ``B``, from a small cache when the same matrix was seen.

    Parameters
    ----------
    B : numpy.ndarray
        ``(n, n)``, ``1 <= n <=`` :data:`MAX_SIZE`.

    Returns
    -------
    ModeTable

    """
    B = np.ascontiguousarray(B, dtype=float)
    key = bytes(str(B.shape), 'ascii') + B.tobytes()
    table = _TABLES.get(key)
    if table is None:
        table = _build_table(B)
        if len(_TABLES) >= _CACHE_SIZE:
            _TABLES.pop(next(iter(_TABLES)))
        _TABLES[key] = table
    return table


@dataclass(frozen=True)
class LCPContinuum:
    """
    A positive-dimensional piece of the solution set: the polyhedron of one singular mode.

    Attributes
    ----------
    mode : numpy.ndarray
        ``(n,)`` bool: True where z_j may be non-zero (w_j = 0).
    vertices : numpy.ndarray
        ``(v, n)`` z at the vertices of the polyhedron.
    rays : numpy.ndarray
        ``(r, n)`` z directions of its extreme rays (empty when it is bounded).
    w_rays : numpy.ndarray
        ``(r, n)`` the matching w directions, ``B @ ray``.
    dimension : int
        Affine dimension of the polyhedron (>= 1).

    """

    mode: np.ndarray
    vertices: np.ndarray
    rays: np.ndarray
    w_rays: np.ndarray
    dimension: int

    @property
    def bounded(self) -> bool:
        """Return True when the continuum is a polytope (it has no ray)."""
        return len(self.rays) == 0


@dataclass(frozen=True)
class LCPSolutionSet:
    r"""
    All solutions of LCP(B, b), as found by :func:`all_lcp_solutions`.

    Attributes
    ----------
    solutions : numpy.ndarray
        ``(k, n)``: the isolated solutions and the vertices of every continuum,
        de-duplicated (``k = 0``: no solution).
    w : numpy.ndarray
        ``(k, n)``: ``B z + b`` at each of them.
    continuum : bool
        Whether the set has a positive-dimensional piece.
    continua : tuple of LCPContinuum
        Those pieces (their vertices are also rows of ``solutions``).
    modes_checked : int
        :math:`2^n`.
    singular_modes : int
        How many modes have a singular :math:`B_{\alpha\alpha}`.
    elapsed : float
        Wall time of this call [s] (including the mode analysis when it was not cached).
    table_elapsed : float
        Time of the mode analysis of B [s] when this call did it, else 0.
    B, b : numpy.ndarray
        The data, ``(n, n)`` and ``(n,)``.

    """

    solutions: np.ndarray
    w: np.ndarray
    continuum: bool
    continua: Tuple[LCPContinuum, ...]
    modes_checked: int
    singular_modes: int
    elapsed: float
    table_elapsed: float
    B: np.ndarray = field(repr=False, default=None)
    b: np.ndarray = field(repr=False, default=None)

    @property
    def empty(self) -> bool:
        """Return whether the LCP has no solution."""
        return len(self.solutions) == 0

    def contains(self, z: np.ndarray, tol: float = 1e-7) -> bool:
        """
        Return whether ``z`` is one of the solutions or lies in one of the continua.

        Parameters
        ----------
        z : numpy.ndarray
            ``(n,)``.
        tol : float
            Relative tolerance (times ``1 + max|z|``).

        Returns
        -------
        bool

        """
        z = np.asarray(z, dtype=float)
        eps = tol * (1.0 + float(np.abs(z).max(initial=0.0)))
        if len(self.solutions) and np.min(np.abs(self.solutions - z).max(axis=1)) <= eps:
            return True
        for piece in self.continua:
            if np.any(z[~piece.mode] > eps):
                continue
            if _in_hull(z, piece.vertices, piece.rays, eps):
                return True
        return False


def _in_hull(z: np.ndarray, vertices: np.ndarray, rays: np.ndarray, eps: float) -> bool:
    """Whether z = V^T lam + R^T mu with lam in the simplex and mu >= 0 (a small LP)."""
    from scipy.optimize import linprog

    nv, nr = len(vertices), len(rays)
    a_eq = np.vstack([np.hstack([vertices.T, rays.T.reshape(len(z), nr)]),
                      np.concatenate([np.ones(nv), np.zeros(nr)])[None, :]])
    b_eq = np.concatenate([z, [1.0]])
    # Minimise the L1 residual: split it into positive and negative parts.
    m = a_eq.shape[0]
    a_full = np.hstack([a_eq, np.eye(m), -np.eye(m)])
    cost = np.concatenate([np.zeros(nv + nr), np.ones(2 * m)])
    res = linprog(cost, A_eq=a_full, b_eq=b_eq, bounds=(0, None), method='highs')
    return bool(res.status == 0 and res.fun <= eps)


def _validate(B, b) -> Tuple[np.ndarray, np.ndarray]:
    """Check the shapes and finiteness of the LCP data."""
    try:
        B = np.array(B, dtype=float)
        b = np.array(b, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f'expected numbers: {exc}', field='B') from None
    if B.ndim != 2 or B.shape[0] != B.shape[1] or not 1 <= B.shape[0] <= MAX_SIZE:
        raise InvalidInputError(
            f'must be square of size 1..{MAX_SIZE}, got shape {B.shape}', field='B')
    if b.shape != (B.shape[0],):
        raise InvalidInputError(f'must have shape ({B.shape[0]},), got {b.shape}', field='b')
    if not (np.all(np.isfinite(B)) and np.all(np.isfinite(b))):
        raise InvalidInputError('must be finite', field='B')
    return B, b


def _dedupe(points: np.ndarray, rtol: float) -> np.ndarray:
    """
    Return the rows of ``points`` without near-duplicates, keeping the first of each.

    Two rows p, q are duplicates when
    ``max|p - q| <= rtol * (1 + max(max|p|, max|q|))``.
    """
    points = np.asarray(points, dtype=float)
    if len(points) < 2:
        return points
    size = 1.0 + np.abs(points).max(axis=1)
    keep = np.ones(len(points), dtype=bool)
    for i in range(1, len(points)):
        prev = np.flatnonzero(keep[:i])
        close = np.abs(points[prev] - points[i]).max(axis=1) <= rtol * np.maximum(
            size[prev], size[i])
        if np.any(close):
            keep[i] = False
    return points[keep]


@functools.lru_cache(maxsize=64)
def _combinations(n: int, r: int) -> np.ndarray:
    """Return the r-subsets of range(n) as an ``(C(n, r), r)`` int array."""
    combos = np.array(list(itertools.combinations(range(n), r)), dtype=int)
    return combos.reshape(len(combos), r)


#: Largest number of (mode, row subset) candidates solved in one batch.
_BATCH = 100_000


def _det(mats: np.ndarray) -> np.ndarray:
    """Return the determinants of a stack ``(..., d, d)``; closed forms for d <= 3."""
    d = mats.shape[-1]
    if d == 1:
        return mats[..., 0, 0]
    if d == 2:
        return mats[..., 0, 0] * mats[..., 1, 1] - mats[..., 0, 1] * mats[..., 1, 0]
    if d == 3:
        return np.einsum('...i,...i->...', mats[..., 0, :],
                         np.cross(mats[..., 1, :], mats[..., 2, :]))
    return np.linalg.det(mats)


def _solve(mats: np.ndarray, rhs: np.ndarray, det: np.ndarray) -> np.ndarray:
    """Solve the non-singular systems ``(k, d, d) y = (k, d)`` (Cramer's rule for d <= 2)."""
    d = mats.shape[-1]
    if d == 1:
        return rhs / mats[:, 0, :]
    if d == 2:
        y0 = rhs[:, 0] * mats[:, 1, 1] - mats[:, 0, 1] * rhs[:, 1]
        y1 = mats[:, 0, 0] * rhs[:, 1] - rhs[:, 0] * mats[:, 1, 0]
        return np.stack([y0, y1], axis=1) / det[:, None]
    return np.linalg.solve(mats, rhs[:, :, None])[:, :, 0]


def _vertices(x0: np.ndarray, nx: np.ndarray, eps: np.ndarray
              ) -> Tuple[np.ndarray, np.ndarray]:
    r"""
    Vertices of the polyhedra :math:`\{y \in R^d : x_0 + N y \ge -\epsilon\}`, batched.

    Every choice of d rows made tight (:math:`x_j = 0`) with a non-singular
    :math:`d \times d` system gives a candidate; it is a vertex when every
    row is at least :math:`-\epsilon`.

    Parameters
    ----------
    x0 : numpy.ndarray
        ``(g, n)``.
    nx : numpy.ndarray
        ``(g, n, d)``, each of full column rank.
    eps : numpy.ndarray
        ``(g,)`` feasibility tolerances.

    Returns
    -------
    owner : numpy.ndarray
        ``(v,)`` int, the polyhedron (row of ``x0``) of each vertex.
    y : numpy.ndarray
        ``(v, d)`` the vertices (with repetitions at degenerate vertices).

    """
    g, n, d = nx.shape
    combos = _combinations(n, d)
    owners, ys = [], []
    chunk = max(1, _BATCH // max(1, len(combos)))
    for lo in range(0, g, chunk):
        sl = slice(lo, min(g, lo + chunk))
        mats = nx[sl][:, combos]                                   # (m, c, d, d)
        rhs = -x0[sl][:, combos]                                   # (m, c, d)
        scale = np.prod(np.linalg.norm(mats, axis=3), axis=2)
        det = _det(mats)
        ok = (scale > 0) & (np.abs(det) > 1e-10 * scale)
        mi, ci = np.nonzero(ok)
        if len(mi) == 0:
            continue
        y = _solve(mats[mi, ci], rhs[mi, ci], det[mi, ci])
        rows = mi + lo
        x = x0[rows] + np.einsum('knd,kd->kn', nx[rows], y)
        good = np.all(x >= -eps[rows][:, None], axis=1)
        owners.append(rows[good])
        ys.append(y[good])
    if not owners:
        return np.zeros(0, dtype=int), np.zeros((0, d))
    return np.concatenate(owners), np.concatenate(ys)


def _rays(nx: np.ndarray) -> np.ndarray:
    r"""
    Extreme rays of the recession cone :math:`\{y : N y \ge 0\}` of one polyhedron.

    Parameters
    ----------
    nx : numpy.ndarray
        ``(n, d)``, full column rank (the cone is pointed).

    Returns
    -------
    numpy.ndarray
        ``(r, d)`` unit rays, de-duplicated (empty for a bounded polyhedron).

    """
    n, d = nx.shape
    if d == 1:
        cand = np.array([[1.0], [-1.0]])
    else:
        sub = nx[_combinations(n, d - 1)]                          # (c, d-1, d)
        if d == 2:
            cand = np.stack([-sub[:, 0, 1], sub[:, 0, 0]], axis=1)
        elif d == 3:
            cand = np.cross(sub[:, 0], sub[:, 1])
        else:
            _, s, vt = np.linalg.svd(sub)
            rank_ok = s[:, -1] > 1e-10 * np.maximum(s[:, 0], 1e-300)
            cand = np.where(rank_ok[:, None], vt[:, -1, :], 0.0)
        norm = np.linalg.norm(cand, axis=1)
        big = norm > 1e-10 * max(1.0, float(np.abs(nx).max())) ** (d - 1)
        cand = cand[big] / norm[big, None]
        cand = np.vstack([cand, -cand])
    if len(cand) == 0:
        return np.zeros((0, d))
    tol = 1e-9 * max(1.0, float(np.abs(nx).max()))
    good = np.all(cand @ nx.T >= -tol, axis=1)
    return _dedupe(cand[good], 1e-8)


def all_lcp_solutions(B, b, tol: float = 1e-9) -> LCPSolutionSet:
    r"""
    Enumerate every solution of LCP(B, b) by its :math:`2^n` complementary modes.

    Find every :math:`(w, z)` with :math:`w = B z + b`, :math:`w, z \ge 0`,
    :math:`w_j z_j = 0`.  For mode :math:`\alpha` the particular solution
    :math:`z_\alpha = -B_{\alpha\alpha}^{+} b_\alpha` (pseudo-inverse from an
    SVD, rank decided at ``1e-10 * max(1, max|B|) * |alpha|``) is computed for
    all modes at once (one batched product with the cached
    :class:`ModeTable`).  Then:

    * regular mode: a solution when :math:`z_\alpha \ge -\epsilon` and
      :math:`w_{\bar\alpha} \ge -\epsilon`, where :math:`\epsilon` is ``tol``
      times :math:`\max(1, \max|b|, \max|B|\max|z|)`, and the residual
      :math:`|w_\alpha| \le \epsilon` (the answer is verified against the
      original data);
    * singular mode with :math:`|w_\alpha| \le \epsilon` (``b_alpha`` in the
      range of :math:`B_{\alpha\alpha}`): the polyhedron
      :math:`\{y : x_0 + N y \ge -\epsilon\}`, with :math:`x = (z_\alpha,
      w_{\bar\alpha})` and :math:`N` the null directions, has its vertices
      (every choice of d tight rows) and extreme rays (every choice of d - 1
      tight rows) enumerated; more than one vertex or any ray makes it a
      continuum.

    The solutions are de-duplicated at ``1e-7 * (1 + max|z|)`` (max norm).
    Degenerate modes are handled by this exact vertex and ray enumeration of
    their polyhedra rather than by an LP, so that a continuum is reported with
    its extreme points.

    Cost.  The mode analysis of B (:func:`mode_table`: the SVD of every
    principal submatrix, batched by size) runs once per matrix and is cached;
    for the 12 x 12 LCP of three fixels it takes about 35 ms, and every
    impulse after that about 3 ms (see ``benchmarks/study_nonuniqueness.py``).

    Parameters
    ----------
    B : array_like
        ``(n, n)``, ``1 <= n <= 12``.
    b : array_like
        ``(n,)``.
    tol : float
        Relative feasibility and residual tolerance.

    Returns
    -------
    LCPSolutionSet

    Raises
    ------
    InvalidInputError
        Wrong shapes, non-finite data or ``n > 12``.

    """
    start = time.perf_counter()
    B, b = _validate(B, b)
    n = b.shape[0]
    cached = np.ascontiguousarray(B)
    key = bytes(str(cached.shape), 'ascii') + cached.tobytes()
    was_cached = key in _TABLES
    table = mode_table(B)
    b_max = float(np.abs(b).max())
    B_max = float(np.abs(B).max())
    found_z: List[np.ndarray] = []
    continua: List[LCPContinuum] = []
    for d, group in table.groups.items():
        z0 = group.Z @ b                                          # (g, n)
        w0 = z0 @ B.T + b
        scale = np.maximum(1.0, np.maximum(b_max, B_max * np.abs(z0).max(axis=1)))
        eps = tol * scale
        m = group.masks
        consistent = np.all(np.where(m, np.abs(w0), 0.0) <= eps[:, None], axis=1)
        if d == 0:
            ok = consistent & np.all(z0 >= -eps[:, None], axis=1) & np.all(
                np.where(m, 0.0, w0) >= -eps[:, None], axis=1)
            found_z.extend(np.where(m[ok], np.maximum(z0[ok], 0.0), 0.0))
            continue
        x0 = np.where(m, z0, w0)
        live = consistent & np.all(~group.fixed | (x0 >= -eps[:, None]), axis=1)
        idx = np.flatnonzero(live)
        if len(idx) == 0:
            continue
        owner, y_v = _vertices(x0[idx], group.Nx[idx], eps[idx])
        for k in np.unique(owner):
            i = idx[k]
            nz = group.Nz[i]
            zv = np.where(m[i], np.maximum(z0[i][None, :] + y_v[owner == k] @ nz.T, 0.0), 0.0)
            zv = _dedupe(zv, DEDUPE_RTOL)
            found_z.extend(zv)
            y_r = _rays(group.Nx[i])
            if len(zv) > 1 or len(y_r):
                rz = y_r @ nz.T
                dim = 1
                if d > 1:
                    spread = np.vstack([zv[1:] - zv[0], rz])
                    dim = int(np.linalg.matrix_rank(spread, tol=1e-9 * (
                        1.0 + float(np.abs(spread).max()))))
                w_rays = rz @ B.T
                mode = m[i].copy()
                for arr in (zv, rz, w_rays, mode):
                    arr.setflags(write=False)
                continua.append(LCPContinuum(mode=mode, vertices=zv, rays=rz,
                                             w_rays=w_rays, dimension=max(dim, 1)))
    if found_z:
        z_all = np.array(found_z)
        z_all = _dedupe(z_all, DEDUPE_RTOL)
        order = np.lexsort(z_all.T[::-1])
        z_all = z_all[order]
    else:
        z_all = np.zeros((0, n))
    w_all = z_all @ B.T + b
    row_eps = tol * np.maximum(1.0, np.maximum(b_max, B_max * np.abs(z_all).max(
        axis=1, initial=0.0)))
    w_all = np.where(np.abs(w_all) <= row_eps[:, None], 0.0, w_all)
    for arr in (z_all, w_all, B, b):
        arr.setflags(write=False)
    return LCPSolutionSet(
        solutions=z_all, w=w_all, continuum=bool(continua), continua=tuple(continua),
        modes_checked=2 ** n, singular_modes=table.n_singular,
        elapsed=time.perf_counter() - start,
        table_elapsed=0.0 if was_cached else table.elapsed, B=B, b=b)
