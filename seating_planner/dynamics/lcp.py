r"""
Lemke's complementary pivoting method for the linear complementarity problem.

Dense tableau, covering vector, lexicographic minimum-ratio rule (no basis twice), every
answer verified against the data: :func:`solve_lcp`. See doc/theory.md (lcp).
"""

from dataclasses import dataclass
from typing import Any, Optional, Tuple

import numpy as np

from seating_planner.errors import InvalidInputError

#: Relative tolerance under which two ratios of the ratio test count as tied.
_TIE_RTOL = 1e-9

#: A tableau entry counts as a positive pivot candidate above this fraction of
#: the largest magnitude in its column.
_PIVOT_RTOL = 1e-11

#: Absolute floor of the pivot tolerance (the tableau is normalised to O(1)).
_PIVOT_ATOL = 1e-13


@dataclass(frozen=True)
class LCPResult:
    """
    Outcome of :func:`solve_lcp`.

    Attributes
    ----------
    status : str
        ``'solved'`` (a verified solution), ``'ray'`` (secondary ray
        termination: no solution was found, for example because the LCP is
        infeasible), ``'max_pivots'`` (the pivot cap was hit) or
        ``'unverified'`` (the pivoting ended but the numerical answer failed
        verification against the original data).
    z : numpy.ndarray or None
        Shape ``(n,)``.  The solution, or None unless ``status == 'solved'``.
    w : numpy.ndarray or None
        Shape ``(n,)``.  ``B z + b`` at the solution, or None unless
        ``status == 'solved'``.
    pivots : int
        Number of pivots performed (the initial pivot on :math:`z_0`
        included; 0 for the trivial case ``b >= 0``).
    residual : float
        Largest violation over ``-min(z)``, ``-min(w)``,
        ``|w - (B z + b)|`` and ``|w_i z_i|``, evaluated on the returned
        (or rejected) candidate against the original ``B`` and ``b``; ``inf``
        when the pivoting produced no candidate.
    message : str
        One line of explanation.

    """

    status: str
    z: Optional[np.ndarray]
    w: Optional[np.ndarray]
    pivots: int
    residual: float
    message: str

    @property
    def ok(self) -> bool:
        """Whether the LCP was solved and the answer verified."""
        return self.status == 'solved'


def _as_real_array(value: Any, field: str) -> np.ndarray:
    """Convert ``value`` to a float array, raising InvalidInputError if impossible."""
    if np.iscomplexobj(value):
        raise InvalidInputError('must be real, not complex', field=field)
    try:
        array = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f'cannot be read as a real array ({exc})', field=field) from exc
    if not np.all(np.isfinite(array)):
        raise InvalidInputError('must contain only finite values (no NaN or inf)', field=field)
    return array


def _validate(
    B: Any, b: Any, covering: Any, max_pivots: Any, tol: Any,
) -> Tuple[np.ndarray, np.ndarray, np.ndarray, int, float]:
    """Check and convert the arguments of :func:`solve_lcp`."""
    B = _as_real_array(B, 'B')
    if B.ndim != 2 or B.shape[0] != B.shape[1]:
        raise InvalidInputError(f'must be a square (n, n) matrix, got shape {B.shape}',
                                field='B')
    n = B.shape[0]
    if n < 1:
        raise InvalidInputError('must have at least one row (n >= 1)', field='B')
    b = _as_real_array(b, 'b')
    if b.shape != (n,):
        raise InvalidInputError(f'must have shape ({n},) to match B, got {b.shape}', field='b')
    if covering is None:
        d = np.ones(n)
    else:
        d = _as_real_array(covering, 'covering')
        if d.shape != (n,):
            raise InvalidInputError(f'must have shape ({n},) to match B, got {d.shape}',
                                    field='covering')
        if not np.all(d > 0.0):
            raise InvalidInputError('must be strictly positive', field='covering')
    if max_pivots is None:
        cap = 50 * (n + 1)
    else:
        if isinstance(max_pivots, (bool, np.bool_)) or not isinstance(
                max_pivots, (int, np.integer)):
            raise InvalidInputError('must be an integer', field='max_pivots')
        cap = int(max_pivots)
        if cap < 1:
            raise InvalidInputError('must be at least 1', field='max_pivots')
    if isinstance(tol, (bool, np.bool_)) or not isinstance(tol, (int, float, np.floating)):
        raise InvalidInputError('must be a real number', field='tol')
    tol = float(tol)
    if not (np.isfinite(tol) and tol > 0.0):
        raise InvalidInputError('must be finite and strictly positive', field='tol')
    return B, b, d, cap, tol


def _lex_min_ratio_row(
    rhs: np.ndarray, inv: np.ndarray, col: np.ndarray, rows: np.ndarray,
    preferred: Optional[int] = None,
) -> int:
    """
    Pick the pivot row by the lexicographic minimum-ratio rule.

    Parameters
    ----------
    rhs : numpy.ndarray
        Shape ``(n,)``.  Current right-hand side (values of the basic variables).
    inv : numpy.ndarray
        Shape ``(n, n)``.  Current basis inverse (the tableau columns that were
        the identity in the initial tableau).
    col : numpy.ndarray
        Shape ``(n,)``.  Current tableau column of the entering variable.
    rows : numpy.ndarray
        Shape ``(k,)``, ``k >= 1``.  Indices of the candidate rows (those with
        ``col > 0``).
    preferred : int, optional
        A row to choose whenever it ties for the minimum ratio (the row of
        :math:`z_0`, whose leaving ends the method).

    Returns
    -------
    int
        The index of the pivot row.

    """
    pivots = col[rows]
    ratios = rhs[rows] / pivots
    best = ratios.min()
    tied = rows[ratios <= best + _TIE_RTOL * max(1.0, abs(best))]
    if tied.size == 1:
        return int(tied[0])
    if preferred is not None and preferred in tied:
        return int(preferred)
    # Break the tie lexicographically on the rows of inv / col, one column at a time.
    for j in range(inv.shape[1]):
        values = inv[tied, j] / col[tied]
        low = values.min()
        tied = tied[values <= low + _TIE_RTOL * max(1.0, abs(low))]
        if tied.size == 1:
            return int(tied[0])
    # Only reachable through rounding (the rows of inv are independent): take the
    # numerically safest pivot.
    return int(tied[np.argmax(col[tied])])


def _pivot(tableau: np.ndarray, row: int, column: int) -> None:
    """Perform a Gauss-Jordan pivot of ``tableau`` on entry (row, column), in place."""
    tableau[row] /= tableau[row, column]
    factors = tableau[:, column].copy()
    factors[row] = 0.0
    tableau -= np.outer(factors, tableau[row])
    tableau[:, column] = 0.0
    tableau[row, column] = 1.0


def _residual(B: np.ndarray, b: np.ndarray, z: np.ndarray, w: np.ndarray) -> float:
    """Largest violation of the LCP conditions by (z, w) for the data (B, b)."""
    return float(max(
        0.0,
        -z.min(),
        -w.min(),
        np.abs(w - (B @ z + b)).max(),
        np.abs(w * z).max(),
    ))


def _candidate(
    B: np.ndarray, b: np.ndarray, z: np.ndarray, tol: float,
) -> Tuple[np.ndarray, np.ndarray, float, float]:
    """
    Clean a candidate solution and measure it against the original data.

    Returns
    -------
    z : numpy.ndarray
        Shape ``(n,)``.  The candidate with negatives of magnitude at most
        ``tol * scale`` set to zero.
    w : numpy.ndarray
        Shape ``(n,)``.  ``B z + b`` recomputed from the original data, with
        the same clipping.
    residual : float
        See :class:`LCPResult`.
    scale : float
        The magnitude of the terms of ``B z + b``:
        ``max(1, max|b|, max|B| * max|z|)``.

    """
    if not np.all(np.isfinite(z)):
        return z, np.full_like(z, np.nan), float('inf'), 1.0
    scale = max(1.0, float(np.abs(b).max()), float(np.abs(B).max() * np.abs(z).max()))
    clip = tol * scale
    z = np.where((z < 0.0) & (z >= -clip), 0.0, z)
    w = B @ z + b
    w = np.where((w < 0.0) & (w >= -clip), 0.0, w)
    return z, w, _residual(B, b, z, w), scale


def _refine(B: np.ndarray, b: np.ndarray, basis: np.ndarray) -> Optional[np.ndarray]:
    r"""
    Re-solve the final complementary basic system from the original data.

    With :math:`z_0 = 0` the basic variables satisfy :math:`A_\beta x = b`,
    where the columns of :math:`A_\beta` are :math:`e_i` for a basic
    :math:`w_i` and :math:`-B_{:, i}` for a basic :math:`z_i`.

    Returns
    -------
    numpy.ndarray or None
        Shape ``(n,)``.  The refined z, or None if the system is singular.

    """
    n = b.shape[0]
    columns = np.where(basis < n, np.eye(n)[:, basis % n], -B[:, basis % n])
    try:
        x = np.linalg.solve(columns, b)
    except np.linalg.LinAlgError:
        return None
    z = np.zeros(n)
    is_z = basis >= n
    z[basis[is_z] - n] = x[is_z]
    return z


def solve_lcp(
    B: np.ndarray,
    b: np.ndarray,
    *,
    covering: Optional[np.ndarray] = None,
    max_pivots: Optional[int] = None,
    tol: float = 1e-9,
) -> LCPResult:
    r"""
    Solve the linear complementarity problem LCP(B, b) by Lemke's method.

    Find :math:`z` and :math:`w` with

    .. math::

        w = B z + b, \qquad w \ge 0, \qquad z \ge 0, \qquad w_i z_i = 0
        \quad (i = 1, \dots, n).

    Lemke's method works on the augmented system
    :math:`w = B z + b + d z_0` with an artificial variable :math:`z_0 \ge 0`
    and the covering vector :math:`d > 0`.  It starts from the basis of all
    :math:`w` with :math:`z_0` just large enough to make :math:`w \ge 0`,
    then follows a path of almost complementary bases, the entering variable
    always being the complement of the one that just left.  It ends with a
    solution when :math:`z_0` leaves the basis, or on a secondary ray when the
    entering column has no positive entry (for positive semi-definite and
    other copositive-plus ``B`` this proves the LCP infeasible; for a
    P-matrix ``B`` it cannot happen).

    Tie-breaking (degenerate pivots).  The leaving row is chosen by the
    lexicographic minimum-ratio rule: among the rows :math:`i` with a positive
    entry :math:`c_i` in the entering column, take the lexicographically
    smallest vector :math:`(\bar b_i, \beta_{i,1}, \dots, \beta_{i,n}) / c_i`,
    where :math:`\bar b` is the current right-hand side and :math:`\beta`
    the current basis inverse (the tableau columns of :math:`w`).  In floating
    point the comparison runs one component at a time, keeping the rows within
    a relative tolerance of ``1e-9`` of the minimum, until one row remains
    (the pivoting runs on data scaled to ``max|B| = max|b| = max(d) = 1``, so
    this tolerance does not depend on the units of the problem).
    The first pivot (entry of :math:`z_0`) uses the same rule with
    :math:`(b_i, e_i^\top) / d_i`.  Because the rows of the basis inverse are
    independent, the lexicographic minimum is unique; every basis along the
    path stays lexicographically feasible, so no basis repeats and the method
    terminates.  If the row of :math:`z_0` ties for the minimum ratio it is
    chosen at once, which ends the path with a solution.

    Verification.  When the path ends with a solution, ``z`` is recomputed
    by re-solving the final basic system from the original ``B`` and ``b``
    (the tableau values are kept if they are more accurate), ``w = B z + b``
    is recomputed, negatives of magnitude at most ``tol * scale`` are set to
    zero, and the result is accepted only if its residual (see
    :class:`LCPResult`) is at most ``tol * scale``, where
    ``scale = max(1, max|b|, max|B| * max|z|)``; otherwise the status is
    ``'unverified'``.  A wrong answer is never reported as solved.

    Parameters
    ----------
    B : numpy.ndarray
        Shape ``(n, n)``, ``n >= 1``, finite.  The LCP matrix.
    b : numpy.ndarray
        Shape ``(n,)``, finite.  The LCP vector.
    covering : numpy.ndarray, optional
        Shape ``(n,)``, strictly positive.  The covering vector :math:`d`
        (default: all ones).
    max_pivots : int, optional
        Largest number of pivots, at least 1 (default ``50 * (n + 1)``).
    tol : float, optional
        Relative verification tolerance, strictly positive (default
        ``1e-9``).

    Returns
    -------
    LCPResult
        The status, the solution ``z`` and ``w`` (each of shape ``(n,)``, or
        None unless solved), the pivot count and the residual.

    Raises
    ------
    InvalidInputError
        If an argument has the wrong shape, is not finite, or is out of range;
        its ``field`` names the argument (``'B'``, ``'b'``, ``'covering'``,
        ``'max_pivots'`` or ``'tol'``).

    """
    B, b, d, cap, tol = _validate(B, b, covering, max_pivots, tol)
    n = b.shape[0]

    # z = 0 solves the problem when b >= 0 up to the verification tolerance (a part at
    # rest in contact has b at round-off level; pivoting would end on a secondary ray).
    slack = tol * max(1.0, float(np.abs(b).max()))
    if np.all(b >= -slack):
        z = np.zeros(n)
        return LCPResult('solved', z, b.copy(), 0, float(max(0.0, -b.min())),
                         'trivial solution z = 0 (b >= 0 within tolerance)')

    # Normalise the data: the solution of LCP(B / sB, b / sb) is z * sB / sb, and
    # scaling d only rescales z0, so the pivoting sees O(1) numbers.
    b_scale = float(np.abs(b).max())
    B_scale = float(np.abs(B).max()) or 1.0
    Bn = B / B_scale
    bn = b / b_scale
    dn = d / float(d.max())

    # Tableau of w - Bn z - dn z0 = bn; columns: w (0..n-1), z (n..2n-1), z0, rhs.
    z0 = 2 * n
    tableau = np.zeros((n, 2 * n + 2))
    tableau[:, :n] = np.eye(n)
    tableau[:, n:2 * n] = -Bn
    tableau[:, z0] = -dn
    tableau[:, -1] = bn
    basis = np.arange(n)

    # First pivot: z0 enters at the lexicographic minimum of (b_i, e_i) / d_i, which
    # makes every row of the new tableau lexicographically positive.
    row = _lex_min_ratio_row(bn, np.eye(n), dn, np.arange(n))
    _pivot(tableau, row, z0)
    leaving = int(basis[row])
    basis[row] = z0
    pivots = 1

    while True:
        entering = leaving + n if leaving < n else leaving - n
        if pivots >= cap:
            return LCPResult('max_pivots', None, None, pivots, float('inf'),
                             f'pivot limit of {cap} reached before a solution was found')
        column = tableau[:, entering]
        threshold = max(_PIVOT_ATOL, _PIVOT_RTOL * float(np.abs(column).max()))
        rows = np.flatnonzero(column > threshold)
        if rows.size == 0:
            return LCPResult('ray', None, None, pivots, float('inf'),
                             'secondary ray termination: no solution found '
                             '(the LCP is infeasible if B is copositive-plus)')
        z0_rows = np.flatnonzero(basis == z0)
        preferred = int(z0_rows[0]) if z0_rows.size else None
        row = _lex_min_ratio_row(tableau[:, -1], tableau[:, :n], column, rows, preferred)
        _pivot(tableau, row, entering)
        leaving = int(basis[row])
        basis[row] = entering
        pivots += 1
        if leaving == z0:
            break

    # Candidate from the tableau, scaled back to the original data.
    z_tab = np.zeros(n)
    is_z = basis >= n
    z_tab[basis[is_z] - n] = tableau[is_z, -1] * (b_scale / B_scale)
    best = _candidate(B, b, z_tab, tol)
    z_ref = _refine(B, b, basis)
    if z_ref is not None:
        refined = _candidate(B, b, z_ref, tol)
        if refined[2] <= best[2]:
            best = refined
    z, w, residual, scale = best
    if residual <= tol * scale:
        return LCPResult('solved', z, w, pivots, residual,
                         f'solved by Lemke pivoting in {pivots} pivots')
    return LCPResult('unverified', None, None, pivots, residual,
                     f'pivoting ended after {pivots} pivots but the answer failed '
                     f'verification (residual {residual:.3g} > {tol * scale:.3g})')
