r"""
The set of external impulses that seat the part in one time step (paper §3, eqs 19–27).

Seating means that every gap is closed at :math:`t_{\ell+1}`,
:math:`\Psi_n^{\ell+1} = 0`.  With :math:`W_n` invertible this fixes the
velocity at the end of the step (§3),

.. math::

    \nu^{\ell+1} = -W_n^{-T} \Psi_n^\ell / h, \qquad
    v_t^{\ell+1} = W_t^T \nu^{\ell+1},

so the sliding directions, and with them which complementary variables of the
LCP vanish, are known in advance.  The LCP (19, 20) then reduces to the square
system :math:`K y = P p_{ext} + a`, :math:`y \ge 0` (eqs 21, 22), and the
Newton–Euler equation (10) gives the set in closed form as a translated cone

.. math::

    S = \{p_{ext} : K^{-1} P p_{ext} \ge -K^{-1} a\}
      = p_0 + \operatorname{cone}(g_1, \dots, g_{n_c}),\quad
    p_0 = M(\nu^{\ell+1} - \nu^\ell),\quad
    g_i = -(W_{n,i} - \operatorname{sign}(v_{t,i})\,\mu_i W_{t,i}).

The paper calls S a polytope; it is unbounded.  Beyond the paper, a contact
that does not slide (:math:`v_{t,i} = 0`, where the paper's sign rule is
undefined) may take any friction impulse inside its friction cone and
contributes both cone edges :math:`-(W_{n,i} \pm \mu_i W_{t,i})`.

Stability (§3.3): once seated, a wrench that the contact forces can balance
keeps the part at rest.  Two cones, each times h (a cone times h is the same
cone), are intersected with S:

* conservative, :math:`-\operatorname{cone}(W_n)`: balanced by normal forces
  alone, so it holds whatever the friction;
* frictional, :math:`-\operatorname{cone}(W_{n,i} \pm \mu_i W_{t,i})`: balanced
  by forces inside the friction cones (larger).

Both use the contact points at the seated configuration.  When the friction
cone edges positively span the wrench space the seated fixture is in force
closure: the frictional cone is the whole space and the frictional stable
seating set is S itself (``force_closure``; doc/theory.md).
"""

from dataclasses import dataclass
import functools
import time
from typing import Optional, Tuple

import numpy as np
import osqp
from scipy import sparse
from scipy.optimize import nnls

from seating_planner.dynamics.model import build_model, contact_jacobians, DiscreteModel, Problem
from seating_planner.errors import DegenerateFixtureError, SolverError
from seating_planner.sets.polyhedra import ImpulseSet
from seating_planner.sets.rows import singular_value_bounds

#: Tangential speeds below this (relative to the end-of-step speed scale) count
#: as "not sliding" (v_t = 0).
SLIDING_TOL = 1e-9

#: Smallest admissible ratio of the smallest to the largest singular value of W_n.
CONDITION_TOL = 1e-9


@dataclass(frozen=True)
class PaperForm:
    r"""
    The reduced system of eqs (21)–(27) in the paper's own terms.

    Attributes
    ----------
    K : numpy.ndarray
        ``(4 n_c, 4 n_c)``, the columns of :math:`[I\;-B]` that remain.
    rows : tuple of str
        Label of each entry of y, in the paper's order: the inactive
        :math:`\rho_f` (one per contact), :math:`p_n`, the active :math:`p_f`,
        :math:`s`.  ``'rho_f(1)_1'`` is :math:`(\rho_{1f})_1`.
    KinvP : numpy.ndarray
        ``(4 n_c, dof)``, :math:`K^{-1} P`.
    minus_Kinv_a : numpy.ndarray
        ``(4 n_c,)``, :math:`-K^{-1} a`; the set is
        ``KinvP @ p >= minus_Kinv_a`` (eq 27).

    """

    K: np.ndarray
    rows: Tuple[str, ...]
    KinvP: np.ndarray
    minus_Kinv_a: np.ndarray

    def to_dict(self) -> dict:
        """JSON-ready dictionary."""
        return {'rows': list(self.rows), 'K': self.K.tolist(), 'KinvP': self.KinvP.tolist(),
                'minus_Kinv_a': self.minus_Kinv_a.tolist()}


@dataclass(frozen=True)
class SeatingSetResult:
    r"""
    Seating set, stable seating sets and the quantities they come from.

    Attributes
    ----------
    seating_set : ImpulseSet
        S, a translated cone.
    stable_seating_set : ImpulseSet or None
        :math:`S \cap -\operatorname{cone}(W_n)` (conservative; may be empty);
        None when not requested.
    frictional_stable_seating_set : ImpulseSet or None
        :math:`S \cap -\operatorname{cone}(W_n \pm U W_t)` (may be empty);
        None when not requested.
    nu_plus : numpy.ndarray
        ``(dof,)`` velocity at the end of a seating step.
    tangential_velocity : numpy.ndarray
        ``(n_c,)``, :math:`v_t^{\\ell+1}`.
    sliding : numpy.ndarray
        ``(n_c,)`` int: +1 / -1 sliding along +t / -t, 0 not sliding.
    generator_contacts : tuple of (int, int)
        For each generator of ``seating_set``: the contact index and the
        friction edge (+1: friction impulse along +t, -1: along -t, 0: no
        friction).
    paper_form : PaperForm or None
        Present when every contact slides (the paper's case).
    paper_form_reason : str
        Why ``paper_form`` is None (empty otherwise).
    model : DiscreteModel
        The discrete-time model it was built from.
    elapsed : float
        Computation time [s].
    force_closure : bool or None
        The friction-cone edges at the seated contacts positively span the
        wrench space, so the frictional stability cone is the whole space and
        ``frictional_stable_seating_set`` equals ``seating_set``; None when
        stability was not requested.

    """

    seating_set: ImpulseSet
    stable_seating_set: Optional[ImpulseSet]
    frictional_stable_seating_set: Optional[ImpulseSet]
    nu_plus: np.ndarray
    tangential_velocity: np.ndarray
    sliding: np.ndarray
    generator_contacts: Tuple[Tuple[int, int], ...]
    paper_form: Optional[PaperForm]
    paper_form_reason: str
    model: DiscreteModel
    elapsed: float
    force_closure: Optional[bool] = None

    def normal_impulses(self, p_ext: np.ndarray) -> np.ndarray:
        r"""
        Return the generator weights of ``p_ext``: the normal impulses of the seating solution.

        Solves :math:`p_{ext} = p_0 + G\, p_n` (eq 10 with the sliding friction
        substituted); for a non-sliding contact the weights of its two edges
        are returned separately (``(g,)`` in general).
        """
        gens = self.seating_set.generators
        apex = self.seating_set.vertices[0]
        weights, *_ = np.linalg.lstsq(gens.T, np.asarray(p_ext, dtype=float) - apex, rcond=None)
        return weights


def check_fixture(w_n: np.ndarray, kind: str = 'W_n') -> None:
    """
    Raise :class:`DegenerateFixtureError` when ``w_n`` (square) is singular or ill-conditioned.

    Parameters
    ----------
    w_n : numpy.ndarray
        ``(dof, dof)``.
    kind : str
        Name used in the message.

    """
    # The singular values decide only when the bounds of a determinant do not.
    low, high = singular_value_bounds(w_n.tolist())
    if low > 2.0 * CONDITION_TOL * high:
        return
    sv = np.linalg.svd(w_n, compute_uv=False)
    if sv[-1] <= CONDITION_TOL * max(sv[0], 1e-300):
        detail = ('parallel normals' if w_n.shape[0] == 2 else
                  'parallel normals or concurrent lines of action')
        raise DegenerateFixtureError(
            f'{kind} is singular (condition {sv[0] / max(sv[-1], 1e-300):.3g}): the fixels have '
            f'{detail}, so they do not immobilise the part', field='contacts')


def _paper_form(model: DiscreteModel, signs: np.ndarray) -> PaperForm:
    units, b_cols, labels = _paper_columns(tuple(signs.tolist()))
    # The columns of [I  -B] that remain: unit vectors for the inactive rho_f, columns
    # of -B for p_n, the active p_f and s.
    n, nc = units.shape
    k_mat = np.empty((n, n))
    k_mat[:, :nc] = units
    k_mat[:, nc:] = -model.B[:, b_cols]
    try:
        kinv_p = np.linalg.solve(k_mat, model.P)
        minus_kinv_a = -np.linalg.solve(k_mat, model.a)
    except np.linalg.LinAlgError as exc:
        raise DegenerateFixtureError('the reduced matrix K of eq (21) is singular') from exc
    for arr in (k_mat, kinv_p, minus_kinv_a):
        arr.setflags(write=False)
    return PaperForm(K=k_mat, rows=labels, KinvP=kinv_p, minus_Kinv_a=minus_kinv_a)


@functools.lru_cache(maxsize=256)
def _paper_columns(signs: Tuple[int, ...]) -> Tuple[np.ndarray, np.ndarray, Tuple[str, ...]]:
    r"""
    Return the columns of K in :math:`[I\;-B]` (those of I, indices of B) and the labels of y.

    Eq (21) keeps, for contact i sliding along +t (sign +1), :math:`(\rho_{if})_1` and
    :math:`(p_{if})_2`, otherwise :math:`(\rho_{if})_2` and :math:`(p_{if})_1`, with all
    the :math:`p_n` and s; the columns of B are counted from its first.
    They depend on the sliding signs only.
    """
    nc = len(signs)
    identity_cols, b_cols, labels = [], [], []
    for i, sign in enumerate(signs):
        identity_cols.append(nc + 2 * i + (0 if sign > 0 else 1))
        labels.append(f'rho_f({i + 1})_{1 if sign > 0 else 2}')
    for i in range(nc):
        b_cols.append(i)
        labels.append(f'p_n({i + 1})')
    for i, sign in enumerate(signs):
        b_cols.append(nc + 2 * i + (1 if sign > 0 else 0))
        labels.append(f'p_f({i + 1})_{2 if sign > 0 else 1}')
    for i in range(nc):
        b_cols.append(3 * nc + i)
        labels.append(f's({i + 1})')
    units, b_cols = np.eye(4 * nc)[:, identity_cols], np.array(b_cols)
    for arr in (units, b_cols):
        arr.setflags(write=False)
    return units, b_cols, tuple(labels)


def _stable_sets(problem: Problem, model: DiscreteModel, seating: ImpulseSet,
                 frictional: bool = True) -> Tuple[ImpulseSet, Optional[ImpulseSet], bool]:
    """
    Return the conservative and the frictional (None unless asked) stable seating sets.

    The third value says whether the seated fixture is in force closure.
    """
    # The bytes of the stacked (n_c, 2) float arrays (validated float vectors).
    seated_points = b''.join([c.seated_point.tobytes() for c in problem.contacts])
    normals = b''.join([c.normal.tobytes() for c in problem.contacts])
    conservative, frictional_cone = _stability_cones(
        seated_points, normals, np.asarray(model.mu, dtype=float).tobytes(), model.dof)
    cost = model.M_inv
    closure = frictional_cone.whole_space
    if not frictional:
        return seating.intersect(conservative, cost=cost), None, closure
    # In force closure S ∩ R^d is S itself.
    return (seating.intersect(conservative, cost=cost),
            seating if closure else seating.intersect(frictional_cone, cost=cost), closure)


@functools.lru_cache(maxsize=64)
def _stability_cones(seated_points: bytes, normals: bytes, mu: bytes, dof: int
                     ) -> Tuple[ImpulseSet, ImpulseSet]:
    """
    Return the conservative and the frictional stability cones (eqs 25-27).

    The conservative cone is simplicial (W_n regular); the frictional one, of
    2 n_c edges, may be a wedge, a half-space or, in force closure, the whole
    space (:func:`seating_planner.sets.polyhedra.cone_facets`).  They depend on the
    seated contacts only, not on the pose, so they are memoised on the values
    (arrays passed as bytes).
    """
    seated = np.frombuffer(seated_points, dtype=float).reshape(-1, 2)
    nrm = np.frombuffer(normals, dtype=float).reshape(-1, 2)
    friction = np.frombuffer(mu, dtype=float)
    w_n0, w_t0 = contact_jacobians(seated, nrm, dof)
    check_fixture(w_n0, 'W_n at the seated configuration')
    conservative = ImpulseSet.translated_cone(np.zeros(dof), -w_n0.T)
    edges = np.vstack([-(w_n0 + friction * w_t0).T, -(w_n0 - friction * w_t0).T])
    frictional = ImpulseSet.translated_cone(np.zeros(dof), edges)
    return conservative, frictional


def compute_seating_set(problem: Problem, model: Optional[DiscreteModel] = None,
                        stability: bool = True, frictional: bool = True) -> SeatingSetResult:
    """
    Compute the seating set and the stable seating sets of ``problem`` (eqs 19–27, §3.3).

    Parameters
    ----------
    problem : Problem
        Part, contacts and time step.
    model : DiscreteModel, optional
        ``build_model(problem)``, when already built.
    stability : bool
        Also compute the two stable seating sets (otherwise they are None).
    frictional : bool
        With ``stability``, also the frictional one (otherwise it is None).

    Returns
    -------
    SeatingSetResult

    Raises
    ------
    DegenerateFixtureError
        W_n singular (parallel normals, concurrent lines of action), or friction
        makes the seating cone flat.

    """
    start = time.perf_counter()
    if model is None:
        model = build_model(problem)
    w_n, w_t, h = model.W_n, model.W_t, model.h
    check_fixture(w_n)
    nu_plus = -np.linalg.solve(w_n.T, model.psi) / h
    v_t = w_t.T @ nu_plus
    scale = SLIDING_TOL * (1.0 + max(map(abs, model.psi.tolist())) / h)
    sign_list = [1 if v > scale else (-1 if v < -scale else 0) for v in v_t.tolist()]
    signs = np.array(sign_list)
    apex = model.M @ (nu_plus - model.nu)
    # Generator g = -(W_n,i + edge mu_i W_t,i) for each (contact i, friction edge).
    labels = []
    mu_list = model.mu.tolist()
    for i, (sign, mu) in enumerate(zip(sign_list, mu_list)):
        if sign != 0 or mu == 0.0:
            labels.append((i, -sign if mu > 0.0 else 0))
        else:
            labels += [(i, 1), (i, -1)]
    coef = np.array([edge * mu_list[i] for i, edge in labels])
    if len(labels) == len(sign_list) and w_n.T.flags.c_contiguous:
        # One generator per contact, the columns in order, and W_n^T row-major (a body's
        # column-major W_n) as the gathered copy is: the same values in the same layout.
        gens = -(w_n.T + coef[:, None] * w_t.T)
    else:
        cols = [i for i, _ in labels]
        gens = -(w_n.T[cols] + coef[:, None] * w_t.T[cols])
    try:
        seating = ImpulseSet.translated_cone(apex, gens)
    except DegenerateFixtureError as exc:
        raise DegenerateFixtureError(
            f'the seating cone is degenerate: {exc.message} (friction makes the contact '
            'impulses linearly dependent)', field='contacts') from exc
    stable = stable_frictional = closure = None
    if stability:
        stable, stable_frictional, closure = _stable_sets(problem, model, seating, frictional)
    if 0 not in sign_list:
        paper = _paper_form(model, signs)
        reason = ''
    else:
        paper = None
        stuck = ', '.join(str(i + 1) for i in np.flatnonzero(signs == 0))
        reason = (f"contact {stuck} does not slide (v_t = 0): the paper's sign rule is "
                  'undefined there and the set has a friction-cone edge pair instead')
    for arr in (nu_plus, v_t, signs):
        arr.setflags(write=False)
    return SeatingSetResult(
        seating_set=seating, stable_seating_set=stable,
        frictional_stable_seating_set=stable_frictional, nu_plus=nu_plus,
        tangential_velocity=v_t, sliding=signs, generator_contacts=tuple(labels),
        paper_form=paper, paper_form_reason=reason, model=model,
        elapsed=time.perf_counter() - start, force_closure=closure)


@dataclass(frozen=True)
class MinEffortResult:
    r"""
    The least-effort seating impulse :math:`\arg\min_{p \in S} p^T M^{-1} p`.

    Attributes
    ----------
    impulse : numpy.ndarray
        ``(d,)``.
    cost : float
        :math:`p^T M^{-1} p` (twice the kinetic energy the impulse gives a
        part at rest) [J kg... = N^2 s^2 / kg].
    status : str
        OSQP's status string (``'solved'``).
    iterations : int
        ADMM iterations.
    residual : float
        Largest constraint violation, :math:`\max(0, \max_i(b_i - A_i p))`.
    warm_started : bool
        Whether the solve reused the previous solver and its solution.
    solve_time : float
        Wall time of the solve [s].

    """

    impulse: np.ndarray
    cost: float
    status: str
    iterations: int
    residual: float
    warm_started: bool
    solve_time: float


def _dense_csc(mat: np.ndarray) -> sparse.csc_matrix:
    """Return a CSC matrix with every entry stored, so that updates keep the sparsity pattern."""
    rows, cols = mat.shape
    indptr = np.arange(0, rows * cols + 1, rows)
    indices = np.tile(np.arange(rows), cols)
    return sparse.csc_matrix((mat.ravel(order='F'), indices, indptr), shape=mat.shape)


class MinEffortSolver:
    """
    OSQP solver of the least-effort seating impulse, warm-started across calls.

    The solver keeps the OSQP workspace between calls: when the next set has
    the same number of facets, only the matrix values and bounds are updated
    and the previous primal/dual solution seeds the ADMM iterations, so a
    replan after a small pose change takes few iterations.  The impulse
    returned is then the exact minimiser (:func:`least_distance_impulse`)
    whenever that is feasible, so it does not depend on the warm start.

    Parameters
    ----------
    eps : float
        OSQP absolute and relative tolerance.
    max_iter : int
        OSQP iteration cap.

    """

    def __init__(self, eps: float = 1e-10, max_iter: int = 20000) -> None:
        """Create an empty solver; the first :meth:`solve` sets OSQP up."""
        self._eps = eps
        self._max_iter = max_iter
        self._solver = None
        self._shape = None
        self._x = None
        self._y = None
        self._a = None

    def solve(self, impulse_set: ImpulseSet, mass_matrix: np.ndarray) -> MinEffortResult:
        r"""
        Minimise :math:`p^T M^{-1} p` subject to :math:`A p \ge b`.

        Parameters
        ----------
        impulse_set : ImpulseSet
            Non-empty set ``{p : A p >= b}``.
        mass_matrix : numpy.ndarray
            ``(d, d)`` diagonal positive definite M.

        Returns
        -------
        MinEffortResult
            The whole space (no inequality, e.g. a seated part in force
            closure whose contacts all stick) gives the zero impulse without
            a solve.

        Raises
        ------
        SolverError
            OSQP does not report ``solved`` or its answer violates the
            constraints, and the exact fallback (:func:`least_distance_impulse`)
            fails too.

        """
        start = time.perf_counter()
        if impulse_set.empty:
            raise SolverError('the impulse set is empty: no least-effort impulse')
        a_mat = np.asarray(impulse_set.A, dtype=float)
        b_vec = np.asarray(impulse_set.b, dtype=float)
        key, m_inv = _inverse_mass(np.asarray(mass_matrix, dtype=float).diagonal().tobytes())
        if not len(b_vec):
            x = np.zeros(a_mat.shape[1])
            x.setflags(write=False)
            return MinEffortResult(impulse=x, cost=0.0, status='solved (no constraint)',
                                   iterations=0, residual=0.0, warm_started=False,
                                   solve_time=time.perf_counter() - start)
        key = (a_mat.shape, key)
        warm = self._solver is not None and self._shape == key
        if warm:
            # The facet normals depend on the contact points and normals only, not on
            # the gaps: when just the gaps change (a part translated along its contact
            # normals, or a problem with given contacts), only the lower bounds change
            # (the upper ones stay +inf) and OSQP keeps its factorisation.
            if (a_mat == self._a).all():
                self._solver.update(l=b_vec)
            else:
                self._solver.update(Ax=a_mat.ravel(order='F'), l=b_vec)
            self._solver.warm_start(x=self._x, y=self._y)
        else:
            self._solver = osqp.OSQP()
            self._solver.setup(P=sparse.csc_matrix(2.0 * m_inv), q=np.zeros(a_mat.shape[1]),
                               A=_dense_csc(a_mat), l=b_vec, u=np.full(len(b_vec), np.inf),
                               eps_abs=self._eps, eps_rel=self._eps, polishing=True,
                               max_iter=self._max_iter, verbose=False, warm_starting=True)
            self._shape = key
        # The sets' arrays are read-only: keep a reference, copy only a writable one.
        self._a = a_mat.copy() if a_mat.flags.writeable else a_mat
        res = self._solver.solve(raise_error=False)
        status = str(res.info.status)
        x = np.array(res.x, dtype=float)
        tolerance = 1e-7 * (1.0 + float(np.abs(b_vec).max(initial=0.0)))
        problem = ''
        if status != 'solved' or not np.isfinite(x).all():
            problem = f'OSQP did not solve the least-effort problem: {status}'
        else:
            residual = max(0.0, float((b_vec - a_mat @ x).max(initial=0.0)))
            if residual > tolerance:
                problem = f'OSQP answer violates the constraints by {residual:.3g}'
        if problem:
            # Badly conditioned sets (fixel friction of order 10-100) can stall ADMM:
            # solve the same problem exactly as a least-distance problem instead.
            self._solver = None
            x = least_distance_impulse(a_mat, b_vec, mass_matrix)
            residual = np.inf if x is None else float(
                max(0.0, np.max(b_vec - a_mat @ x, initial=0.0)))
            if residual > tolerance:
                raise SolverError(f'{problem}; the NNLS fallback failed too')
            x.setflags(write=False)
            return MinEffortResult(
                impulse=x, cost=float(x @ m_inv @ x), status=f'solved by NNLS ({problem})',
                iterations=0, residual=residual, warm_started=False,
                solve_time=time.perf_counter() - start)
        self._x, self._y = x, np.array(res.y, dtype=float)
        # ADMM stops anywhere within its tolerance, and on badly conditioned sets (fixel
        # friction of order 100) even a polished answer is off by about 1e-5, so the
        # answer would depend on the warm start (on which problems came before): the
        # minimiser is unique, so return the exact one whenever it is feasible (about
        # 40 us, against 1.6 ms for a plan of Example 2).
        exact = least_distance_impulse(a_mat, b_vec, mass_matrix)
        if exact is not None and \
                float(np.max(b_vec - a_mat @ exact, initial=0.0)) <= tolerance:
            x = exact
            residual = max(0.0, float(np.max(b_vec - a_mat @ x, initial=0.0)))
            if res.info.status_polish != 1:
                status = f'{status} (unpolished: the exact NNLS solution)'
        x.setflags(write=False)
        return MinEffortResult(
            impulse=x, cost=float(x @ m_inv @ x), status=status,
            iterations=int(res.info.iter), residual=residual, warm_started=warm,
            solve_time=time.perf_counter() - start)


@functools.lru_cache(maxsize=64)
def _inverse_mass(diagonal: bytes) -> Tuple[Tuple[float, ...], np.ndarray]:
    """
    Return the diagonal of :math:`M^{-1}` as a tuple (the solver's key) and M^{-1}, read-only.

    ``diagonal`` is the bytes of the float diagonal of M; the pair depends on the
    part only, so it is memoised (a node replans the same part at every pose).
    """
    inv_mass = 1.0 / np.frombuffer(diagonal, dtype=float)
    m_inv = np.diag(inv_mass)
    m_inv.setflags(write=False)
    return tuple(inv_mass.tolist()), m_inv


def least_distance_impulse(a_mat: np.ndarray, b_vec: np.ndarray,
                           mass_matrix: np.ndarray) -> Optional[np.ndarray]:
    r"""
    Solve :math:`\min p^T M^{-1} p` s.t. :math:`A p \ge b` exactly, by NNLS.

    With :math:`p = M^{1/2} q` the problem is the least-distance problem
    :math:`\min \lVert q \rVert` s.t. :math:`G q \ge h`, :math:`G = A M^{1/2}`
    (rows scaled to unit length, which does not change the feasible set),
    which Lawson and Hanson (*Solving Least Squares Problems*, 1974, ch. 23)
    reduce to the non-negative least squares problem

    .. math::

        \min_{u \ge 0} \lVert E u - f \rVert, \qquad
        E = \begin{bmatrix} G^T \\ h^T \end{bmatrix}, \quad
        f = (0, \dots, 0, 1)^T,

    solved by :func:`scipy.optimize.nnls` (an active-set method, exact up to
    rounding): with :math:`r = E u - f`, :math:`q = -r_{1..d} / r_{d+1}`.
    :class:`MinEffortSolver` returns it whenever it is feasible, and when OSQP fails.

    Parameters
    ----------
    a_mat : numpy.ndarray
        ``(k, d)``.
    b_vec : numpy.ndarray
        ``(k,)``.
    mass_matrix : numpy.ndarray
        ``(d, d)`` diagonal positive definite M.

    Returns
    -------
    numpy.ndarray or None
        ``(d,)`` the least-effort impulse, None when the set is empty.

    """
    d = a_mat.shape[1]
    root = np.sqrt(np.diag(mass_matrix))                # M^{1/2}
    g = a_mat * root[None, :]
    norms = np.linalg.norm(g, axis=1)
    g, h = g / norms[:, None], b_vec / norms
    e = np.vstack([g.T, h[None, :]])
    f = np.zeros(d + 1)
    f[-1] = 1.0
    u, _ = nnls(e, f, maxiter=50 * (len(h) + d + 1))
    r = e @ u - f
    if not np.all(np.isfinite(r)) or abs(r[-1]) <= 1e-12:
        return None                                      # {G q >= h} is empty
    return root * (-r[:d] / r[-1])
