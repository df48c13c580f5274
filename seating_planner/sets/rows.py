r"""
Row operations on the small matrices of :mod:`seating_planner.sets.polyhedra`.

Norms, near-duplicate rows, subsets of rows and determinant bounds of the 2x2
and 3x3 matrices whose rows are facet normals or generators (a dozen rows at
most).  Where numpy's call overhead would dominate they work in plain Python
floats, with the numpy path's operations in its order, so both give the same
values to the last bit (test/test_fast_paths_sets.py).
"""

import functools
import itertools
import math
from typing import Optional, Tuple

import numpy as np

#: Relative tolerance of the geometric predicates.
TOL = 1e-9


def row_norms(rows: np.ndarray) -> np.ndarray:
    """
    Return the Euclidean norms of the last axis, ``(..., d) -> (...)``.

    The arithmetic of :func:`numpy.linalg.norm` with ``axis=-1`` (so the same
    values to the last bit) without its overhead on tiny arrays.
    """
    return np.sqrt(np.add.reduce(rows * rows, axis=-1))


def unit_rows(rows: np.ndarray) -> np.ndarray:
    """Return the ``(k, d)`` rows divided by their norms (:func:`row_norms`)."""
    return rows / row_norms(rows)[:, None]


def det_small(rows: list) -> float:
    """Return the determinant of a 2x2 or 3x3 matrix given as nested lists of floats."""
    if len(rows) == 2:
        (a, b), (c, d) = rows
        return a * d - b * c
    (a, b, c), (d, e, f), (g, h, i) = rows
    return a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)


def singular_value_bounds(rows: list) -> Tuple[float, float]:
    r"""
    Return a lower bound of the least and an upper bound of the largest singular value.

    For a square d x d matrix, d in {2, 3}, given as nested lists of floats:
    with F the Frobenius norm, :math:`\sigma_{max} \le F` and
    :math:`|\det| = \prod_i \sigma_i \le \sigma_{min} F^{d-1}`, so

    .. math::

        \sigma_{min} \ge |\det| / F^{d-1}, \qquad \sigma_{max} \le F.

    They replace a singular value decomposition where a matrix is far from
    singular: the callers ask for twice their threshold, far above the
    rounding of the determinant and of the singular values (relative 1e-15),
    and compute the singular values when the bounds do not decide.  Non-finite
    entries give NaN or 0 bounds, which decide nothing.
    """
    frob = math.sqrt(sum(x * x for row in rows for x in row))
    if frob == 0.0:
        return 0.0, 0.0
    return abs(det_small(rows)) / frob ** (len(rows) - 1), frob


@functools.lru_cache(maxsize=64)
def strict_lower(n: int) -> np.ndarray:
    """Return the read-only ``(n, n)`` bool mask of the entries below the diagonal."""
    mask = np.tri(n, n, k=-1, dtype=bool)
    mask.setflags(write=False)
    return mask


#: Up to this many rows :func:`dedupe_rows` compares them in plain Python floats.
SMALL_DEDUPE = 12


def dedupe_rows(rows: np.ndarray, tol: float = 1e-9) -> np.ndarray:
    r"""
    Return the rows of ``rows`` without near-duplicates, keeping first occurrences.

    Row i is dropped when some earlier row j (kept or not) has
    :math:`\max_c |r_{ic} - r_{jc}| \le tol \max(1, \max_c |r_{jc}|)`.  A few
    rows (the usual case) are compared in Python floats (:func:`first_rows`),
    more with one broadcast; both make the same comparisons of the same values.
    """
    rows = np.asarray(rows, dtype=float)
    n = len(rows)
    if n < 2:
        return rows
    if n <= SMALL_DEDUPE:
        keep = first_rows(rows.tolist(), tol)
        return rows if len(keep) == n else rows[keep]
    return rows[first_rows_broadcast(rows, tol)]


def first_rows_broadcast(rows: np.ndarray, tol: float) -> np.ndarray:
    """Return the ``(n,)`` bool mask of the rows (``n >= 2``) kept by :func:`dedupe_rows`."""
    scale = np.maximum.reduce(np.abs(rows), axis=1, initial=1.0)    # max(1, max_c |r_c|)
    gap = np.maximum.reduce(np.abs(rows[:, None, :] - rows[None, :, :]), axis=2)
    close = (gap <= tol * scale) & strict_lower(len(rows))  # (i, j): row i near an earlier j
    return ~np.logical_or.reduce(close, axis=1)


def first_rows(rows: list, tol: float) -> list:
    """Return the indices of the rows (lists of floats) that :func:`dedupe_rows` keeps."""
    limits = [tol * max(1.0, max(map(abs, row))) for row in rows]
    keep = []
    for i, row in enumerate(rows):
        first = row[0]
        for j in range(i):
            other, limit = rows[j], limits[j]
            if not abs(first - other[0]) <= limit:
                continue    # the usual case, decided by the first component
            for x, y in zip(row, other):
                if not abs(x - y) <= limit:
                    break
            else:           # every component within the limit: a duplicate of row j
                break
        else:
            keep.append(i)
    return keep


@functools.lru_cache(maxsize=256)
def row_subsets(k: int, r: int) -> np.ndarray:
    """All r-subsets of range(k), lexicographic, as a read-only int array ``(C(k, r), r)``."""
    combos = list(itertools.combinations(range(k), r))
    out = np.array(combos, dtype=int).reshape(len(combos), r)
    out.setflags(write=False)
    return out


def normalised_rows(a_mat: np.ndarray, b_vec: np.ndarray) -> Optional[np.ndarray]:
    r"""
    Return the distinct rows :math:`[A_i / |A_i|, b_i / |A_i|]` of the nonzero rows of A.

    Rows with :math:`|A_i| \le 10^{-9} \max(1, \max_j |A_j|)` are zero rows:
    dropped when :math:`b_i \le 10^{-9}`, and when one is not the set is empty
    (None).  The others are divided by their norms and deduplicated
    (:func:`dedupe_rows`): a C-contiguous ``(k', d + 1)`` array.  A few rows
    without a NaN (the usual case) are done in Python floats, with the operations
    of the numpy path in its order (:func:`row_norms` sums the squares from the
    first), so the values are the same.
    """
    if len(a_mat) <= SMALL_DEDUPE:
        a_rows = a_mat.tolist()
        norms = [list_norm(row) for row in a_rows]
        if all(n == n for n in norms):
            return normalised_lists(a_rows, b_vec.tolist(), norms, a_mat.shape[1])
    norms = row_norms(a_mat)
    zero = norms <= TOL * max(1.0, float(norms.max(initial=0.0)))
    if zero.any():
        if (b_vec[zero] > TOL).any():
            return None
        a_mat, b_vec, norms = a_mat[~zero], b_vec[~zero], norms[~zero]
    # [A / |A_i|, b / |A_i|] in one division.
    return dedupe_rows(np.concatenate([a_mat, b_vec[:, None]], axis=1) / norms[:, None])


def list_norm(row: list) -> float:
    """Return the norm of a list of floats as :func:`row_norms` does (squares summed in order)."""
    total = row[0] * row[0]
    for x in row[1:]:
        total += x * x
    return math.sqrt(total)


def normalised_lists(a_rows: list, b_list: list, norms: list, d: int
                     ) -> Optional[np.ndarray]:
    """Return :func:`normalised_rows` of rows, offsets and norms given as Python floats."""
    limit = TOL * max(1.0, max(norms, default=0.0))
    rows = []
    for row, b, n in zip(a_rows, b_list, norms):
        if n > limit:
            rows.append([x / n for x in row] + [b / n])
        elif b > TOL:             # a zero row that no point satisfies
            return None
    keep = first_rows(rows, 1e-9) if len(rows) > 1 else range(len(rows))
    return np.array([rows[i] for i in keep], dtype=float).reshape(-1, d + 1)
