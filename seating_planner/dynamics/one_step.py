r"""
One step of the Stewart–Trinkle model solved with Lemke's algorithm: the one-step simulator.

The time step as the planner's model sees it (one LCP, one solution of possibly several);
:mod:`.rigid_multistep` resolves the step in time, and MuJoCo
(:mod:`seating_planner.execution.verification`) checks pushes in time-resolved physics.
See doc/theory.md (one_step).
"""

from dataclasses import dataclass
from typing import Optional

import numpy as np

from seating_planner.checks import as_vector
from seating_planner.dynamics.lcp import LCPResult, solve_lcp
from seating_planner.dynamics.model import build_model, DiscreteModel, Problem
from seating_planner.errors import SolverError

#: End-of-step gaps at or below this (relative to the initial gap scale) count as closed.
SEATED_TOL = 1e-9


@dataclass(frozen=True)
class StepResult:
    """
    Outcome of one time step.

    Attributes
    ----------
    nu_next : numpy.ndarray
        ``(dof,)`` velocity at t_{l+1}.
    q_next : numpy.ndarray
        ``(dof,)`` configuration at t_{l+1} (``part.pose`` plus ``h nu_next``).
    p_n : numpy.ndarray
        ``(n_c,)`` normal contact impulses.
    p_f : numpy.ndarray
        ``(2 n_c,)`` friction impulse magnitudes along ``+t, -t`` per contact.
    p_t : numpy.ndarray
        ``(n_c,)`` signed friction impulses along t.
    s : numpy.ndarray
        ``(n_c,)`` sliding-speed slack of eq (15).
    gaps_next : numpy.ndarray
        ``(n_c,)`` end-of-step gaps Psi^{l+1} (eq 12).
    seated : bool
        Every gap closed (``gaps_next <= tol``).
    lcp : LCPResult
        The solver's report.

    """

    nu_next: np.ndarray
    q_next: np.ndarray
    p_n: np.ndarray
    p_f: np.ndarray
    p_t: np.ndarray
    s: np.ndarray
    gaps_next: np.ndarray
    seated: bool
    lcp: LCPResult


def simulate_step(problem: Problem, p_ext, model: Optional[DiscreteModel] = None,
                  covering: Optional[np.ndarray] = None,
                  tol: Optional[float] = None) -> StepResult:
    """
    Simulate one step with external impulse ``p_ext`` (eqs 10–18).

    Parameters
    ----------
    problem : Problem
        Part, contacts and time step.
    p_ext : array_like
        ``(dof,)`` external impulse [N s, N s, N m s].
    model : DiscreteModel, optional
        ``build_model(problem)`` when already built.
    covering : numpy.ndarray, optional
        Lemke covering vector ``(4 n_c,)``; different vectors can reach
        different solutions of a non-unique LCP.
    tol : float, optional
        Gap tolerance for ``seated``; default ``SEATED_TOL * (1 + max gap)``.

    Returns
    -------
    StepResult

    Raises
    ------
    SolverError
        Lemke's algorithm terminated without a verified solution.

    """
    if model is None:
        model = build_model(problem)
    p = as_vector(p_ext, model.dof, 'p_ext')
    nc = model.n_contacts
    lcp = solve_lcp(model.B, model.b(p), covering=covering)
    if not lcp.ok:
        raise SolverError(f"Lemke's algorithm found no solution ({lcp.status}): {lcp.message}")
    z = lcp.z
    p_n, p_f, s = z[:nc], z[nc:3 * nc], z[3 * nc:]
    nu_next = model.nu + model.M_inv @ (model.W_n @ p_n + model.W_f @ p_f + p)
    gaps_next = model.psi + model.h * (model.W_n.T @ nu_next)
    q0 = np.asarray(problem.part.pose, dtype=float)[:model.dof]
    q_next = q0 + model.h * nu_next
    if tol is None:
        tol = SEATED_TOL * (1.0 + float(np.max(model.psi)))
    seated = bool(np.all(np.abs(gaps_next) <= tol))
    return StepResult(nu_next=nu_next, q_next=q_next, p_n=p_n, p_f=p_f,
                      p_t=p_f[0::2] - p_f[1::2], s=s, gaps_next=gaps_next, seated=seated,
                      lcp=lcp)
