r"""
Which impulses seat the part for certain: every LCP solution judged by its end-of-step gaps.

:func:`classify_impulse` labels an impulse certain, ambiguous or fails;
:func:`certain_intervals` finds where a push is certain. The solutions come from
:mod:`seating_planner.dynamics.lcp_solutions`. See doc/theory.md (nonuniqueness).
"""

from dataclasses import dataclass
import math
from typing import List, Optional, Sequence, Tuple

import numpy as np

from seating_planner.checks import as_vector
# The enumerator moved to seating_planner.dynamics.lcp_solutions; its names are re-exported here.
from seating_planner.dynamics.lcp_solutions import (  # noqa: F401
    _dedupe, all_lcp_solutions, DEDUPE_RTOL, LCPContinuum, LCPSolutionSet, MAX_SIZE, mode_table,
    ModeTable, RANK_RTOL)
from seating_planner.dynamics.model import build_model, DiscreteModel, Problem
from seating_planner.errors import InvalidInputError

#: End-of-step gaps at or below this, times ``1 + max(Psi)``, count as closed.
GAP_RTOL = 1e-7

#: Labels of :class:`ImpulseClass`.
LABELS = ('certain', 'ambiguous', 'fails')

#: Cap of an unbounded push interval, times ``max(t_min, 1)`` (see :func:`certain_intervals`).
T_CAP_FACTOR = 10.0


@dataclass(frozen=True)
class ImpulseClass:
    r"""
    Whether an impulse seats the part for every solution of the one-step LCP.

    Attributes
    ----------
    label : str
        ``'certain'`` (every solution closes all gaps), ``'ambiguous'`` (some
        do, some do not) or ``'fails'`` (none does, or the LCP has no solution).
    p_ext : numpy.ndarray
        ``(dof,)`` the impulse.
    solutions : numpy.ndarray
        ``(k, 4 n_c)`` z of every isolated solution and continuum vertex.
    seats : numpy.ndarray
        ``(k,)`` bool: solution closes all gaps.
    gaps_end : numpy.ndarray
        ``(k, n_c)`` end-of-step gaps :math:`\Psi + h W_n^T \nu^{\ell+1}`.
    nu_next : numpy.ndarray
        ``(k, dof)`` end-of-step velocities (eq 10).
    continuum : bool
        The LCP has a continuum of solutions.
    rays_open_gaps : bool
        Some continuum is unbounded in a direction that opens a gap (then
        non-seating solutions exist even if every vertex seats).
    lcp : LCPSolutionSet
        The full enumeration.

    """

    label: str
    p_ext: np.ndarray
    solutions: np.ndarray
    seats: np.ndarray
    gaps_end: np.ndarray
    nu_next: np.ndarray
    continuum: bool
    rays_open_gaps: bool
    lcp: LCPSolutionSet

    @property
    def distinct_motions(self) -> np.ndarray:
        """Return the distinct end velocities, ``(m, dof)`` (solutions differing in s merge)."""
        return _dedupe(self.nu_next, DEDUPE_RTOL)


def _classify(model: DiscreteModel, p: np.ndarray, gap_tol: float) -> ImpulseClass:
    """Classify ``p`` with an already built model."""
    nc = model.n_contacts
    sols = all_lcp_solutions(model.B, model.b(p))
    z = sols.solutions
    p_n, p_f = z[:, :nc], z[:, nc:3 * nc]
    nu_next = model.nu[None, :] + (p_n @ model.W_n.T + p_f @ model.W_f.T + p[None, :]) @ \
        model.M_inv.T
    gaps_end = model.psi[None, :] + model.h * nu_next @ model.W_n
    seats = np.all(gaps_end <= gap_tol, axis=1)
    opens = False
    for piece in sols.continua:
        if len(piece.rays) and np.any(piece.w_rays[:, :nc] > 1e-9 * (
                1.0 + np.abs(piece.w_rays).max())):
            opens = True
    if len(z) == 0 or not np.any(seats):
        label = 'fails'
    elif np.all(seats) and not opens:
        label = 'certain'
    else:
        label = 'ambiguous'
    for arr in (seats, gaps_end, nu_next):
        arr.setflags(write=False)
    return ImpulseClass(label=label, p_ext=p, solutions=z, seats=seats, gaps_end=gaps_end,
                        nu_next=nu_next, continuum=sols.continuum, rays_open_gaps=opens,
                        lcp=sols)


def _gap_tol(model: DiscreteModel, gap_tol: Optional[float]) -> float:
    if gap_tol is not None:
        return float(gap_tol)
    return GAP_RTOL * (1.0 + float(np.max(model.psi, initial=0.0)))


def classify_impulse(problem: Problem, p_ext, model: Optional[DiscreteModel] = None,
                     gap_tol: Optional[float] = None) -> ImpulseClass:
    r"""
    Classify an external impulse as certain, ambiguous or failing to seat the part.

    Every solution of the LCP of eq (16) for ``p_ext`` is found
    (:func:`all_lcp_solutions`); each gives the end-of-step velocity of eq (10)
    and the end-of-step gaps

    .. math::

        \nu^{\ell+1} = \nu^\ell + M^{-1}(W_n p_n + W_f p_f + p_{ext}),\qquad
        \Psi^{\ell+1} = \Psi^\ell + h W_n^T \nu^{\ell+1} \;(= h \rho_n),

    and it *seats* the part when every gap is at most ``gap_tol``.

    Continua.  The gaps are affine on the polyhedron of a mode and never
    negative, so they vanish on the whole polyhedron exactly when they vanish
    at each of its vertices and do not grow along any of its extreme rays.
    Every vertex is a row of ``solutions`` and is checked, and a ray along
    which :math:`\rho_n` grows makes the label at best ``'ambiguous'``
    (``rays_open_gaps``).  The check is conservative: ``'certain'`` is only
    given when no point of any continuum can leave a gap open, while one
    non-seating vertex is enough to rule it out; near-solutions within the
    tolerance count as solutions, which can only turn ``'certain'`` into
    ``'ambiguous'``.  The slack continua of the Stewart–Trinkle LCP
    (:math:`s_i` free at a separating contact) do not change the motion, so
    they do not affect the label.

    Parameters
    ----------
    problem : Problem
        Part, contacts and time step.
    p_ext : array_like
        ``(dof,)``.
    model : DiscreteModel, optional
        ``build_model(problem)`` when already built.
    gap_tol : float, optional
        Gap tolerance [m]; default ``1e-7 * (1 + max(Psi))``.

    Returns
    -------
    ImpulseClass

    """
    if model is None:
        model = build_model(problem)
    p = np.array(as_vector(p_ext, model.dof, 'p_ext'))
    return _classify(model, p, _gap_tol(model, gap_tol))


def certain_intervals(problem: Problem, wrench_direction, t_min: float, t_max: float,
                      n_grid: int = 41, bisect_tol: float = 1e-6,
                      t_cap: Optional[float] = None,
                      model: Optional[DiscreteModel] = None,
                      gap_tol: Optional[float] = None) -> List[Tuple[float, float]]:
    r"""
    Return the sub-intervals of [t_min, t_max] where the impulse t d seats the part for certain.

    Method: grid and bisection, not exact breakpoints.  The impulse
    :math:`t\,d` is classified (:func:`classify_impulse`) at ``n_grid``
    equally spaced values of t from ``t_min`` to the (capped) ``t_max``; each
    change between ``'certain'`` and another label between two neighbouring
    grid values is located by bisection until the bracket is shorter than
    ``bisect_tol * max(1, t_max)``, and the interval ends are reported on the
    certain side of the bracket.  The result is therefore an inner
    approximation up to the bisection tolerance; a certain or uncertain
    stretch shorter than the grid spacing can be missed.

    An unbounded ``t_max`` (``inf``, a half line) is capped at
    ``t_cap``, by default ``10 * max(t_min, 1)`` (in the units of t times the
    direction, N s): an interval ending there means "certain up to at least
    the cap", not up to infinity.

    Parameters
    ----------
    problem : Problem
        Part, contacts and time step.
    wrench_direction : array_like
        ``(dof,)`` direction d of the impulse (not normalised here).
    t_min, t_max : float
        The magnitude interval, ``0 <= t_min <= t_max`` (``t_max`` may be inf).
    n_grid : int
        Grid points, >= 2.
    bisect_tol : float
        Relative bisection tolerance.
    t_cap : float, optional
        Cap of an infinite ``t_max``.
    model : DiscreteModel, optional
        ``build_model(problem)`` when already built.
    gap_tol : float, optional
        See :func:`classify_impulse`.

    Returns
    -------
    list of (float, float)
        Disjoint, increasing intervals (t0, t1) with ``t0 <= t1``; empty when no
        grid point is certain.

    Raises
    ------
    InvalidInputError
        Bad interval, direction or grid size.

    """
    if model is None:
        model = build_model(problem)
    d = np.array(as_vector(wrench_direction, model.dof, 'wrench_direction'))
    if not (math.isfinite(t_min) and t_min >= 0.0) or math.isnan(t_max) or t_max < t_min:
        raise InvalidInputError(f'need 0 <= t_min <= t_max, got [{t_min}, {t_max}]',
                                field='t_min')
    if n_grid < 2:
        raise InvalidInputError(f'must be >= 2, got {n_grid}', field='n_grid')
    if not math.isfinite(t_max):
        t_max = T_CAP_FACTOR * max(t_min, 1.0) if t_cap is None else float(t_cap)
        t_max = max(t_max, t_min)
    tol = _gap_tol(model, gap_tol)

    def certain(t: float) -> bool:
        return _classify(model, t * d, tol).label == 'certain'

    grid = np.linspace(t_min, t_max, n_grid)
    flags = [certain(float(t)) for t in grid]
    width = bisect_tol * max(1.0, t_max)

    def edge(t_in: float, t_out: float) -> float:
        """Bisect between a certain t_in and an uncertain t_out; return the certain end."""
        while abs(t_out - t_in) > width:
            mid = 0.5 * (t_in + t_out)
            if certain(mid):
                t_in = mid
            else:
                t_out = mid
        return t_in

    intervals: List[Tuple[float, float]] = []
    i = 0
    while i < n_grid:
        if not flags[i]:
            i += 1
            continue
        j = i
        while j + 1 < n_grid and flags[j + 1]:
            j += 1
        lo = float(grid[i]) if i == 0 else edge(float(grid[i]), float(grid[i - 1]))
        hi = float(grid[j]) if j == n_grid - 1 else edge(float(grid[j]), float(grid[j + 1]))
        intervals.append((lo, hi))
        i = j + 1
    return intervals


def certain_range(intervals: Sequence[Tuple[float, float]]) -> Tuple[float, float]:
    """
    Return (certain_min_impulse, certain_max_impulse) of :func:`certain_intervals`' output.

    Parameters
    ----------
    intervals : sequence of (float, float)
        Increasing intervals.

    Returns
    -------
    tuple of float
        The first interval's start and the last one's end; ``(nan, nan)`` when empty.

    """
    if not intervals:
        return float('nan'), float('nan')
    return float(intervals[0][0]), float(intervals[-1][1])
