"""The seating set against the paper's Example 1 and Example 2 and by simulation."""

from hypothesis import given, HealthCheck, settings
from hypothesis import strategies as st
import numpy as np
from problems import (example1, example2, example2_fixel_problem, EXAMPLE2_KINVP_PEXT,
                      EXAMPLE2_MINUS_KINV_A, random_problems)
import pytest
from seating_planner.dynamics.model import build_model, Contact, Part, Problem
from seating_planner.dynamics.one_step import simulate_step
from seating_planner.errors import DegenerateFixtureError, SolverError
from seating_planner.sets.nonuniqueness import classify_impulse
from seating_planner.sets.polyhedra import ImpulseSet
from seating_planner.sets.seating_set import (
    compute_seating_set, least_distance_impulse, MinEffortSolver)

PAPER_B = np.array([
    [1, 0, 0, 0, 0, -1, 1, -1, 1, 0, 0, 0],
    [0, 1, 1, 1, -1, 0, 0, 0, 0, 0, 0, 0],
    [0, 1, 2, 0, 0, -1, 1, -1, 1, 0, 0, 0],
    [0, 1, 0, 2, -2, 1, -1, 1, -1, 1, 0, 0],
    [0, -1, 0, -2, 2, -1, 1, -1, 1, 1, 0, 0],
    [-1, 0, -1, 1, -1, 2, -2, 2, -2, 0, 1, 0],
    [1, 0, 1, -1, 1, -2, 2, -2, 2, 0, 1, 0],
    [-1, 0, -1, 1, -1, 2, -2, 2, -2, 0, 0, 1],
    [1, 0, 1, -1, 1, -2, 2, -2, 2, 0, 0, 1],
    [0.1, 0, 0, -1, -1, 0, 0, 0, 0, 0, 0, 0],
    [0, 0.1, 0, 0, 0, -1, -1, 0, 0, 0, 0, 0],
    [0, 0, 0.1, 0, 0, 0, 0, -1, -1, 0, 0, 0],
], dtype=float)
PAPER_P = np.array([[1, 0, 0], [0, 1, 0], [0, 1, 1], [0, 1, -1], [0, -1, 1], [-1, 0, -1],
                    [1, 0, 1], [-1, 0, -1], [1, 0, 1], [0, 0, 0], [0, 0, 0], [0, 0, 0]],
                   dtype=float)
PAPER_A = np.array([0.1, 0.05, 0.2] + [0.0] * 9)
PAPER_WN = np.array([[1, 0, 0], [0, 1, 1], [0, 0, 1]], dtype=float)
PAPER_WF = np.array([[0, 0, -1, 1, -1, 1], [1, -1, 0, 0, 0, 0], [-1, 1, -1, 1, -1, 1]],
                    dtype=float)


def test_example2_matrices_entry_for_entry():
    model = build_model(example2())
    np.testing.assert_allclose(model.W_n, PAPER_WN, atol=1e-15)
    np.testing.assert_allclose(model.W_f, PAPER_WF, atol=1e-15)
    np.testing.assert_allclose(model.B, PAPER_B, atol=1e-15)
    np.testing.assert_allclose(model.P, PAPER_P, atol=1e-15)
    np.testing.assert_allclose(model.a, PAPER_A, atol=1e-15)


def test_example2_paper_form_as_printed():
    result = compute_seating_set(example2())
    paper = result.paper_form
    assert paper is not None
    assert paper.rows[:3] == ('rho_f(1)_1', 'rho_f(2)_1', 'rho_f(3)_1')
    assert paper.rows[3:6] == ('p_n(1)', 'p_n(2)', 'p_n(3)')
    np.testing.assert_allclose(paper.KinvP @ np.array([-1.0, -1.0, -1.0]),
                               EXAMPLE2_KINVP_PEXT, atol=5e-5)
    np.testing.assert_allclose(paper.minus_Kinv_a, EXAMPLE2_MINUS_KINV_A, atol=5e-5)
    np.testing.assert_allclose(result.tangential_velocity, [0.10, 0.25, 0.25], atol=1e-12)
    # K y = P p + a holds for the y it defines.
    p = np.array([-1.0, -1.0, -1.0])
    y = np.linalg.solve(paper.K, PAPER_P @ p + PAPER_A)
    np.testing.assert_allclose(y[3:6], [0.7970, 0.3624, 0.6673], atol=5e-5)


def test_example2_h_representation_matches_paper_form():
    result = compute_seating_set(example2())
    s = result.seating_set
    paper = result.paper_form
    rows = np.hstack([paper.KinvP, paper.minus_Kinv_a[:, None]])
    dependent = np.linalg.norm(paper.KinvP, axis=1) > 1e-12
    # p-independent rows hold as constants: 0 >= -K^-1 a.
    assert np.all(paper.minus_Kinv_a[~dependent] <= 0.0)
    rows = rows[dependent] / np.linalg.norm(paper.KinvP[dependent], axis=1)[:, None]
    unique = {tuple(np.round(r, 10)) for r in rows}
    ours = {tuple(np.round(r, 10)) for r in np.hstack([s.A, s.b[:, None]])}
    assert unique == ours
    assert len(s.A) == 3
    np.testing.assert_allclose(np.linalg.norm(s.A, axis=1), 1.0)
    assert s.contains(np.array([-1.0, -1.0, -1.0]))
    assert not s.contains(np.array([1.0, -1.0, -1.0]))


def test_example2_v_representation():
    s = compute_seating_set(example2()).seating_set
    np.testing.assert_allclose(s.apex, [-0.1, -0.05, -0.15], atol=1e-12)
    expected = np.array([[-1.0, 0.1, -0.1], [-0.1, -1.0, -0.1], [-0.1, -1.0, -1.1]])
    np.testing.assert_allclose(s.generators, expected, atol=1e-12)
    # Every generator's ray from the apex stays inside, and each lies on two facets.
    for g in s.generators:
        assert s.contains(s.apex + 3.0 * g)
        assert np.sum(np.abs(s.A @ g) < 1e-12) == 2


def test_example1_translated_cone_of_eq26():
    mu1, mu2 = 0.1, 0.3
    result = compute_seating_set(example1(0.2, 0.1, mu1, mu2))
    s = result.seating_set
    # The paper prints the cone of eq (26) translated by +psi; the Newton-Euler
    # equation (10) with nu+ = -psi/h gives the translation -psi (the point must
    # move towards the corner).  Simulation below confirms -psi.
    np.testing.assert_allclose(s.apex, [-0.2, -0.1], atol=1e-12)
    np.testing.assert_allclose(s.generators, [[-1.0, -mu1], [-mu2, -1.0]], atol=1e-12)
    step = simulate_step(example1(0.2, 0.1, mu1, mu2), s.apex)
    assert step.seated
    np.testing.assert_allclose(step.q_next, [-0.2, -0.1], atol=1e-12)
    np.testing.assert_allclose(step.p_n, [0.0, 0.0], atol=1e-12)
    inside = s.apex + 0.5 * s.generators[0] + 0.2 * s.generators[1]
    step = simulate_step(example1(0.2, 0.1, mu1, mu2), inside)
    assert step.seated
    np.testing.assert_allclose(step.p_n, [0.5, 0.2], atol=1e-9)
    assert result.paper_form is not None


def test_example2_simulated_push_seats_with_paper_normal_impulses():
    step = simulate_step(example2(), [-1.0, -1.0, -1.0])
    assert step.seated
    np.testing.assert_allclose(step.p_n, [0.7970, 0.3624, 0.6673], atol=5e-5)
    np.testing.assert_allclose(step.gaps_next, 0.0, atol=1e-12)


def test_non_sliding_contact_contributes_both_friction_edges():
    # Gaps that move the part straight down: contacts 2 and 3 (normals +y) do not slide,
    # contact 1 (normal +x, tangent +y) slides along -t.
    problem = example2(gaps=(0.0, 0.1, 0.1))
    result = compute_seating_set(problem)
    assert list(result.sliding) == [-1, 0, 0]
    assert result.paper_form is None
    assert 'does not slide' in result.paper_form_reason
    s = result.seating_set
    assert len(s.generators) == 5
    edges = {(c, e) for c, e in result.generator_contacts}
    assert edges == {(0, 1), (1, 1), (1, -1), (2, 1), (2, -1)}
    # Every friction impulse inside the cones at the stuck contacts seats the part.
    model = build_model(problem)
    for pt in (-0.1, 0.0, 0.1):
        p_n = np.array([0.5, 1.0, 1.0])
        p_t = np.array([0.0, pt * 1.0, -pt * 0.5])
        contact = model.W_n @ p_n + model.W_t @ p_t
        p = s.apex - contact
        assert s.contains(p)


def test_singular_fixture_is_a_clear_error():
    part = Part(1.0, 1.0)
    parallel = [Contact((-1, 0), (0, 1), 0.1, 0.1), Contact((0, 0), (0, 1), 0.1, 0.1),
                Contact((1, 0), (0, 1), 0.1, 0.1)]
    with pytest.raises(DegenerateFixtureError, match='W_n is singular'):
        compute_seating_set(Problem(part, parallel))
    # Three lines of action through the origin (concurrent).
    concurrent = [Contact((-1, 0), (1, 0), 0.1, 0.1), Contact((0, -1), (0, 1), 0.1, 0.1),
                  Contact((1, 1), (-np.sqrt(0.5), -np.sqrt(0.5)), 0.1, 0.1)]
    with pytest.raises(DegenerateFixtureError, match='concurrent'):
        compute_seating_set(Problem(part, concurrent))


def test_stability_cones_nested_and_example2_values():
    result = compute_seating_set(example2())
    s, cons, fric = (result.seating_set, result.stable_seating_set,
                     result.frictional_stable_seating_set)
    assert not cons.empty and not fric.empty
    rng = np.random.default_rng(3)
    samples = s.apex + rng.exponential(1.0, size=(4000, 3)) @ s.generators
    in_cons = cons.contains(samples)
    in_fric = fric.contains(samples)
    assert in_cons.any()
    assert np.all(in_fric[in_cons])            # conservative subset of frictional
    assert in_fric.sum() > in_cons.sum()       # and strictly smaller here
    w_n = build_model(example2()).W_n
    weights = np.linalg.solve(-w_n, samples[in_cons].T)
    assert np.all(weights >= -1e-9)            # inside -cone(W_n)


def _hold(problem: Problem, wrench: np.ndarray, steps: int) -> bool:
    """Apply ``wrench`` for ``steps`` steps from the seated state; True if it stays seated."""
    seated = problem.with_gaps(np.zeros(problem.n_contacts), velocity=np.zeros(3))
    model = build_model(seated)
    h = problem.time_step
    for _ in range(steps):
        step = simulate_step(seated, wrench * h, model=model)
        if not step.seated or np.max(np.abs(step.nu_next)) > 1e-9:
            return False
    return True


def test_conservative_stable_impulses_stay_seated_in_simulation():
    problem = example2()
    result = compute_seating_set(problem)
    cons = result.stable_seating_set
    rng = np.random.default_rng(11)
    count = 0
    for _ in range(30):
        p = cons.vertices[0] + rng.exponential(1.0, size=len(cons.generators)) @ cons.generators
        assert simulate_step(problem, p).seated
        assert _hold(problem, p / problem.time_step, steps=20)
        count += 1
    assert count == 30
    # A seating impulse outside the frictional stable cone does not stay at rest.
    s = result.seating_set
    away = s.apex + 2.0 * s.generators[0]
    assert s.contains(away) and not result.frictional_stable_seating_set.contains(away)
    assert not _hold(problem, away / problem.time_step, steps=5)


def test_frictional_stable_impulses_stay_seated_in_simulation():
    problem = example2()
    fric = compute_seating_set(problem).frictional_stable_seating_set
    rng = np.random.default_rng(5)
    held = 0
    for _ in range(30):
        p = fric.vertices[0] + rng.exponential(1.0, size=len(fric.generators)) @ fric.generators
        held += _hold(problem, p, steps=20)
    # Balanced by forces inside the friction cones, so a rest solution exists;
    # Lemke finds it for all these samples.
    assert held == 30


def test_min_effort_matches_active_set_enumeration_and_warm_start():
    solver = MinEffortSolver()
    warm = []
    for gaps in [(0.10, 0.05, 0.20), (0.12, 0.05, 0.18), (0.3, 0.0, 0.1), (0.0, 0.0, 0.0)]:
        problem = example2(gaps=gaps, velocity=(0.05, -0.02, 0.01))
        result = compute_seating_set(problem)
        s = result.seating_set
        effort = solver.solve(s, build_model(problem).M)
        best = _brute_force_min_effort(s.A, s.b)
        np.testing.assert_allclose(effort.impulse, best, atol=1e-7)
        assert s.contains(effort.impulse, tol=1e-8)
        assert effort.residual <= 1e-8
        warm.append(effort.warm_started)
    # Same number of facets as the previous call: the OSQP workspace is reused.
    assert warm[:3] == [False, True, True]


def test_an_unpolished_osqp_answer_is_replaced_by_the_exact_one(monkeypatch):
    # OSQP's unpolished iterates stop anywhere within its tolerance, so they depend on the
    # warm start: the answer must not (a node's replans would differ from a cold plan)
    import osqp
    solve = osqp.OSQP.solve

    problem = example2(gaps=(0.10, 0.05, 0.20), velocity=(0.05, -0.02, 0.01))
    s = compute_seating_set(problem).seating_set
    inward = np.asarray(s.A, dtype=float).sum(axis=0)   # A p >= b still holds along it

    def rough(self, *args, **kwargs):
        res = solve(self, *args, **kwargs)
        res.info.status_polish = -1
        res.x[:] = res.x + 1e-4 * inward / np.linalg.norm(inward)
        return res
    monkeypatch.setattr(osqp.OSQP, 'solve', rough)
    effort = MinEffortSolver().solve(s, build_model(problem).M)
    np.testing.assert_allclose(effort.impulse, _brute_force_min_effort(s.A, s.b), atol=1e-9)
    assert 'unpolished' in effort.status


def test_a_polished_answer_on_a_badly_conditioned_set_does_not_depend_on_the_warm_start():
    # A fixture of the request fuzz (fixel friction 100): OSQP polishes, yet a solve
    # warm-started from a nearby pose ended 1.5e-5 away from a cold solve, so a node's
    # replan differed from a fresh plan.  The answer must be the unique minimiser.
    from seating_planner.dynamics.model import Fixel, problem_from_fixels
    from seating_planner.geometry import Boundary
    boundary = Boundary('polygon', [[-1.0, -1.0], [1.5, -1.0], [1.5, 1.0], [-1.0, 1.0]])
    fixels = [Fixel((1.0, -1.0), (0.9824733131012553, 0.18640329676226988), 100.0),
              Fixel((0.0, -1.0), (0.0, 1.0), 100.0), Fixel((1.0, -1.0), (0.0, 1.0), 100.0)]

    def seating_set(pose):
        part = Part(1.0, 1.0, pose=pose, boundary=boundary)
        return compute_seating_set(problem_from_fixels(part, fixels, time_step=1.0)).seating_set

    target = seating_set((0.05, 0.13125, -0.028751))
    cold = MinEffortSolver().solve(target, np.eye(3))
    solver = MinEffortSolver()
    solver.solve(seating_set((0.055245, 0.104467, -0.017902)), np.eye(3))
    warm = solver.solve(target, np.eye(3))
    assert warm.warm_started
    np.testing.assert_allclose(warm.impulse, cold.impulse, rtol=0, atol=1e-12)
    # and it is the minimiser: every active set tried
    np.testing.assert_allclose(cold.impulse, _brute_force_min_effort(target.A, target.b),
                               atol=1e-9)


def _brute_force_min_effort(a_mat, b_vec):
    """Minimise |p|^2 (M = I) over A p >= b by trying every active set."""
    import itertools
    best, best_cost = None, np.inf
    k = len(b_vec)
    for r in range(0, min(k, 3) + 1):
        for active in itertools.combinations(range(k), r):
            if r == 0:
                p = np.zeros(3)
            else:
                sub = a_mat[list(active)]
                lam, *_ = np.linalg.lstsq(sub @ sub.T, b_vec[list(active)], rcond=None)
                p = sub.T @ lam
            if np.all(a_mat @ p >= b_vec - 1e-10) and p @ p < best_cost:
                best, best_cost = p, p @ p
    return best


def _oracle_min_effort(a_mat, b_vec, masses):
    """Minimise p^T M^-1 p over A p >= b (M = diag(masses)) by every active set of q = M^-1/2 p."""
    root = np.sqrt(np.asarray(masses, dtype=float))
    return root * _brute_force_min_effort(a_mat * root[None, :], b_vec)


@pytest.mark.parametrize('masses', [(1.0, 1.0, 1.0), (2.0, 2.0, 0.3), (0.5, 0.5, 4.0)])
def test_least_distance_fallback_matches_active_set_enumeration(masses):
    rng = np.random.default_rng(17)
    checked = 0
    for _ in range(40):
        apex = rng.normal(size=3)
        gens = rng.normal(size=(3, 3))
        if abs(np.linalg.det(gens)) < 0.2:
            continue
        s = ImpulseSet.translated_cone(apex, gens)
        got = least_distance_impulse(s.A, s.b, np.diag(masses))
        np.testing.assert_allclose(got, _oracle_min_effort(s.A, s.b, masses), atol=1e-9)
        checked += 1
    assert checked >= 20


def test_min_effort_falls_back_to_nnls_when_osqp_stops_early():
    problem = example2(gaps=(0.10, 0.05, 0.20), velocity=(0.05, -0.02, 0.01))
    s = compute_seating_set(problem).seating_set
    effort = MinEffortSolver(max_iter=1).solve(s, build_model(problem).M)   # ADMM cut short
    assert effort.status.startswith('solved by NNLS (OSQP did not solve')
    np.testing.assert_allclose(effort.impulse, _brute_force_min_effort(s.A, s.b), atol=1e-9)
    assert effort.residual <= 1e-9


def test_min_effort_solves_a_fixture_that_stalls_osqp():
    # Found by a random search: fixel friction 13.8, OSQP 'primal infeasible inaccurate'.
    problem = example2_fixel_problem(
        pose=(0.13596333688966472, 0.027001792441228648, 0.07088448412093953),
        friction=13.755106564135938)
    result = compute_seating_set(problem, stability=False)
    s, masses = result.seating_set, np.diag(result.model.M)
    effort = MinEffortSolver().solve(s, result.model.M)
    np.testing.assert_allclose(effort.impulse, _oracle_min_effort(s.A, s.b, masses),
                               rtol=1e-7, atol=1e-9)


def test_least_distance_of_an_empty_set_is_none():
    assert least_distance_impulse(np.array([[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]]),
                                  np.array([1.0, 0.0]), np.eye(3)) is None


def test_min_effort_of_empty_set_is_an_error():
    empty = ImpulseSet.from_h(np.array([[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]]),
                              np.array([1.0, 0.0]))
    assert empty.empty
    with pytest.raises(SolverError, match='empty'):
        MinEffortSolver().solve(empty, np.eye(3))


@settings(derandomize=True, max_examples=60, deadline=None,
          suppress_health_check=[HealthCheck.filter_too_much, HealthCheck.too_slow])
@given(problem=random_problems(), seed=st.integers(0, 2**31 - 1))
def test_simulation_agrees_with_the_seating_set(problem, seed):
    """Inside impulses seat (or reach a verified other LCP solution); outside ones never seat."""
    try:
        result = compute_seating_set(problem, stability=False)
    except DegenerateFixtureError:
        return
    s = result.seating_set
    model = build_model(problem)
    rng = np.random.default_rng(seed)
    scale = np.max(np.abs(s.apex)) + 1.0
    disagreements = 0
    for _ in range(5):
        weights = rng.uniform(0.05, 2.0, size=len(s.generators))
        p_in = s.apex + weights @ s.generators
        try:
            step = simulate_step(problem, p_in, model=model)
        except SolverError:
            disagreements += 1
            continue
        if not step.seated:
            # Nonuniqueness: Lemke found another, verified, solution.
            assert step.lcp.residual <= 1e-8 * scale
            disagreements += 1
        p_out = p_in + rng.normal(size=3) * scale
        if s.margin(p_out) < -1e-6 * scale:
            try:
                out = simulate_step(problem, p_out, model=model)
            except SolverError:
                continue
            assert not out.seated
    STATS['disagreements'] += disagreements
    STATS['trials'] += 5


STATS = {'disagreements': 0, 'trials': 0}


def test_report_nonuniqueness_count():
    # Runs after the property test (file order): report, and bound, what it saw.
    if STATS['trials'] == 0:
        pytest.skip('property test did not run first')
    rate = STATS['disagreements'] / STATS['trials']
    print(f'Lemke reached a non-seating solution for {STATS["disagreements"]} of '
          f'{STATS["trials"]} inside impulses ({100 * rate:.1f}%)')
    assert rate < 0.25


def _issue10_fixture(mu: float, gaps=(0.002, 0.004, 0.001)) -> Problem:
    """Return the three-fixel fixture of issue 10 (in force closure from friction 0.2 on)."""
    part = Part(mass=1.0, inertia=0.01, velocity=(0.0, 0.0, 0.0))
    contacts = [Contact(r, n, g, mu) for r, n, g in zip(
        ((-0.1, 0.0), (0.0, -0.1), (0.08, 0.06)), ((1.0, 0.0), (0.0, 1.0), (-0.6, -0.8)), gaps)]
    return Problem(part, contacts, time_step=0.1)


def test_force_closure_fixture_has_the_seating_set_as_frictional_stable_set():
    low = compute_seating_set(_issue10_fixture(0.1))
    assert low.force_closure is False
    assert len(low.frictional_stable_seating_set.A) > len(low.seating_set.A) - 3
    result = compute_seating_set(_issue10_fixture(0.3))
    assert result.force_closure is True
    s, fric = result.seating_set, result.frictional_stable_seating_set
    assert fric is s
    # Independently: the six friction-cone edges at the seated contacts positively span
    # R^3 (x = E w, w >= 0 is feasible for each of +-e_k).
    from scipy.optimize import linprog
    n = np.array([[1.0, 0.0], [0.0, 1.0], [-0.6, -0.8]])
    r = np.array([[-0.1, 0.0], [0.0, -0.1], [0.08, 0.06]])
    t = np.stack([-n[:, 1], n[:, 0]], axis=1)
    w_n = np.vstack([n.T, r[:, 0] * n[:, 1] - r[:, 1] * n[:, 0]])
    w_t = np.vstack([t.T, r[:, 0] * t[:, 1] - r[:, 1] * t[:, 0]])
    edges = np.hstack([w_n + 0.3 * w_t, w_n - 0.3 * w_t])
    for x in np.vstack([np.eye(3), -np.eye(3)]):
        assert linprog(np.zeros(6), A_eq=edges, b_eq=x, bounds=[(0, None)] * 6).status == 0
    # Impulses of S far outside the conservative cone stay seated when held: the friction
    # balances them.
    rng = np.random.default_rng(4)
    problem = _issue10_fixture(0.3)
    held = 0
    for _ in range(10):
        p = s.apex + rng.exponential(1.0, size=3) @ s.generators
        held += _hold(problem, p / problem.time_step, steps=5)
    assert held == 10


def test_seated_part_in_force_closure_has_the_whole_space_as_seating_set():
    # At rest with every gap closed, every contact sticks (both friction edges) and with
    # friction 2 the six edges positively span R^3: every impulse keeps the part seated.
    problem = _issue10_fixture(2.0, gaps=(0.0, 0.0, 0.0))
    result = compute_seating_set(problem)
    s = result.seating_set
    assert s.whole_space and not s.pointed and len(s.generators) == 6
    assert result.force_closure and result.frictional_stable_seating_set is s
    assert result.stable_seating_set.pointed
    rng = np.random.default_rng(2)
    for p in rng.normal(size=(10, 3)):
        # Some LCP solution seats the part (Lemke may find another: the LCP is not a
        # P-matrix one, see seating_planner.sets.nonuniqueness).
        assert s.contains(p)
        assert classify_impulse(problem, p).label in ('certain', 'ambiguous')
    t_min, t_max = s.ray_intervals(rng.normal(size=(4, 3)))
    assert np.all(t_min == 0.0) and np.all(np.isinf(t_max))
    effort = MinEffortSolver().solve(s, problem.part.mass_matrix)
    assert effort.cost == 0.0 and np.all(effort.impulse == 0.0)
