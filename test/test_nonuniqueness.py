"""All solutions of the one-step LCP, and the certain / ambiguous / fails classification."""

from hypothesis import given, HealthCheck, settings
from hypothesis import strategies as st
import numpy as np
from problems import ambiguous_fixture, example1, example2, jamming_fixture, random_problems
import pytest
from seating_planner.dynamics.lcp import solve_lcp
from seating_planner.dynamics.model import build_model
from seating_planner.dynamics.one_step import simulate_step
from seating_planner.errors import DegenerateFixtureError, InvalidInputError
from seating_planner.sets.nonuniqueness import (
    all_lcp_solutions, certain_intervals, certain_range, classify_impulse, T_CAP_FACTOR)
from seating_planner.sets.seating_set import compute_seating_set, MinEffortSolver


def assert_lcp_solutions(B, b, z, tol=1e-7):
    """Every row of z solves LCP(B, b) within tol (relative)."""
    for row in np.atleast_2d(z):
        w = B @ row + b
        scale = 1.0 + np.abs(b).max() + np.abs(B).max() * np.abs(row).max()
        assert row.min() >= -tol * scale
        assert w.min() >= -tol * scale
        assert np.abs(w * row).max() <= tol * scale ** 2


def test_known_multi_solution_lcp_has_two_vertices_and_the_segment():
    B = np.array([[1.0, 1.0], [1.0, 1.0]])
    b = np.array([-1.0, -1.0])
    result = all_lcp_solutions(B, b)
    found = {tuple(np.round(z, 12)) for z in result.solutions}
    assert found == {(1.0, 0.0), (0.0, 1.0)}
    assert result.continuum
    assert len(result.continua) == 1
    piece = result.continua[0]
    assert piece.bounded and piece.dimension == 1
    assert piece.mode.tolist() == [True, True]
    np.testing.assert_allclose(sorted(piece.vertices.tolist()), [[0.0, 1.0], [1.0, 0.0]])
    assert result.contains(np.array([0.3, 0.7]))
    assert not result.contains(np.array([0.7, 0.7]))
    assert result.modes_checked == 4


def test_unbounded_continuum_reports_a_ray():
    # w = z1 - z2 + 0, w2 = 0: (t, t) for every t >= 0 ... with b = 0 the whole ray.
    B = np.array([[1.0, -1.0], [-1.0, 1.0]])
    result = all_lcp_solutions(B, np.zeros(2))
    assert result.continuum
    rays = np.vstack([c.rays for c in result.continua])
    assert any(np.allclose(r / np.linalg.norm(r), [2 ** -0.5, 2 ** -0.5]) for r in rays)
    assert result.contains(np.array([5.0, 5.0]))


@pytest.mark.parametrize('B, b', [
    (np.array([[0.0, 1.0], [-1.0, 0.0]]), np.array([-1.0, -1.0])),
    (-np.eye(3), -np.ones(3)),
    (np.array([[0.0]]), np.array([-1.0])),
])
def test_lcp_without_solution_gives_the_empty_set(B, b):
    result = all_lcp_solutions(B, b)
    assert result.empty
    assert result.solutions.shape == (0, len(b))
    assert not result.continuum


@pytest.mark.parametrize('n', [1, 3, 6, 12])
def test_p_matrix_lcp_has_exactly_lemkes_solution(n):
    rng = np.random.default_rng(100 + n)
    for _ in range(4):
        a = rng.normal(size=(n, n))
        skew = rng.normal(size=(n, n))
        # Positive definite symmetric part: a P-matrix, one solution for every b.
        B = a @ a.T + 0.2 * np.eye(n) + (skew - skew.T)
        b = rng.normal(size=n)
        result = all_lcp_solutions(B, b)
        lemke = solve_lcp(B, b)
        assert lemke.ok
        assert len(result.solutions) == 1
        assert not result.continuum
        np.testing.assert_allclose(result.solutions[0], lemke.z, atol=1e-8)
        assert_lcp_solutions(B, b, result.solutions)


def test_invalid_input_is_rejected():
    with pytest.raises(InvalidInputError):
        all_lcp_solutions(np.eye(13), np.ones(13))
    with pytest.raises(InvalidInputError):
        all_lcp_solutions(np.eye(3), np.ones(2))
    with pytest.raises(InvalidInputError):
        all_lcp_solutions(np.full((2, 2), np.nan), np.ones(2))


COVERINGS = [np.ones(12), np.arange(1.0, 13.0), np.arange(12.0, 0.0, -1.0),
             1.0 + (np.arange(12) % 3), np.array([1.0, 5.0] * 6)]


@pytest.mark.slow
@settings(derandomize=True, max_examples=60, deadline=None,
          suppress_health_check=[HealthCheck.filter_too_much, HealthCheck.too_slow])
@given(problem=random_problems(), p_ext=st.lists(st.floats(-2.0, 2.0), min_size=3,
                                                 max_size=3))
def test_every_lemke_solution_is_in_the_enumerated_set(problem, p_ext):
    model = build_model(problem)
    B, b = np.array(model.B), model.b(p_ext)
    result = all_lcp_solutions(B, b)
    assert_lcp_solutions(B, b, result.solutions)
    for covering in COVERINGS:
        lemke = solve_lcp(B, b, covering=covering)
        if lemke.ok:
            assert result.contains(lemke.z, tol=1e-6), (covering, lemke.z)


@pytest.mark.slow
@settings(derandomize=True, max_examples=50, deadline=None,
          suppress_health_check=[HealthCheck.filter_too_much, HealthCheck.too_slow])
@given(problem=random_problems(), seed=st.integers(0, 2 ** 31 - 1))
def test_classification_agrees_with_the_seating_set(problem, seed):
    """Inside the seating set some solution seats; clearly outside none does."""
    try:
        s = compute_seating_set(problem, stability=False).seating_set
    except DegenerateFixtureError:
        return
    model = build_model(problem)
    rng = np.random.default_rng(seed)
    scale = np.max(np.abs(s.apex)) + 1.0
    weights = rng.uniform(0.05, 2.0, size=len(s.generators))
    p_in = s.apex + weights @ s.generators
    assert classify_impulse(problem, p_in, model=model).label in ('certain', 'ambiguous')
    p_out = p_in + rng.normal(size=3) * scale
    if s.margin(p_out) < -1e-3 * scale:
        assert classify_impulse(problem, p_out, model=model).label == 'fails'


def test_example2_impulses_of_the_seating_set_are_certain():
    problem = example2()
    model = build_model(problem)
    s = compute_seating_set(problem, model, stability=False).seating_set
    least = MinEffortSolver().solve(s, model.M).impulse
    for p in [least, (-1.0, -1.0, -1.0), s.apex + np.array([0.3, 1.0, 2.0]) @ s.generators]:
        result = classify_impulse(problem, p, model=model)
        assert result.label == 'certain'
        assert np.all(result.seats)
        np.testing.assert_allclose(result.gaps_end, 0.0, atol=1e-9)
    # Away from the fixels: every solution leaves the gaps open.
    away = classify_impulse(problem, (0.5, 0.5, 0.5), model=model)
    assert away.label == 'fails'
    assert away.continuum   # the separated contacts leave their slacks s free
    assert len(away.distinct_motions) == 1


def test_example1_point_part_is_classified():
    problem = example1()
    s = compute_seating_set(problem, stability=False).seating_set
    p = s.apex + np.array([0.5, 0.5]) @ s.generators
    assert classify_impulse(problem, p).label == 'certain'
    assert classify_impulse(problem, (1.0, 1.0)).label == 'fails'


def test_ambiguous_impulse_exists_for_a_high_friction_fixture():
    """The paper's open question has a positive answer in general (not for Example 2)."""
    problem = ambiguous_fixture()
    model = build_model(problem)
    s = compute_seating_set(problem, model, stability=False).seating_set
    p = s.apex + np.ones(3) @ s.generators
    result = classify_impulse(problem, p, model=model)
    assert result.label == 'ambiguous'
    assert result.seats.any() and not result.seats.all()
    # The non-seating solutions are genuine LCP solutions: contact 2 separates.
    bad = result.solutions[~result.seats]
    assert_lcp_solutions(np.array(model.B), model.b(p), bad, tol=1e-9)
    assert np.all(bad[:, 1] == 0.0)
    assert np.all(result.gaps_end[~result.seats, 1] > 0.5)
    # A deeper push is certain.
    deep = s.apex + np.full(3, 10.0) @ s.generators
    assert classify_impulse(problem, deep, model=model).label == 'certain'


def test_lemke_finding_the_seating_solution_says_nothing_about_the_others():
    problem = ambiguous_fixture()
    model = build_model(problem)
    s = compute_seating_set(problem, model, stability=False).seating_set
    p = s.apex + np.ones(3) @ s.generators
    rng = np.random.default_rng(0)
    for _ in range(10):
        covering = rng.uniform(0.1, 10.0, size=12)
        assert simulate_step(problem, p, model=model, covering=covering).seated
    assert classify_impulse(problem, p, model=model).label == 'ambiguous'


@pytest.mark.parametrize('weight', [0.5, 1.0, 2.0])
def test_lemkes_non_seating_solution_is_one_of_the_enumerated(weight):
    problem = jamming_fixture()
    model = build_model(problem)
    s = compute_seating_set(problem, model, stability=False).seating_set
    p = s.apex + np.full(3, weight) @ s.generators
    step = simulate_step(problem, p, model=model)
    assert not step.seated and step.gaps_next[1] > 0.01
    result = classify_impulse(problem, p, model=model)
    assert result.label == 'ambiguous'
    assert result.lcp.contains(step.lcp.z)
    assert result.seats.sum() >= 1 and (~result.seats).sum() >= 1


def test_certain_intervals_bracket_the_ambiguous_stretch():
    problem = ambiguous_fixture()
    model = build_model(problem)
    s = compute_seating_set(problem, model, stability=False).seating_set
    # Along this ray the small magnitudes are certain, the large ones ambiguous.
    direction = s.apex + np.full(3, 2.0) @ s.generators
    t_min, t_max = (float(t) for t in s.ray_intervals(direction))
    intervals = certain_intervals(problem, direction, t_min, t_max, n_grid=15,
                                  bisect_tol=1e-7, model=model)
    assert len(intervals) == 1
    t0, t1 = intervals[0]
    assert t0 == pytest.approx(t_min) and t_min < t1 < t_max
    for t in (t0, t1, 0.5 * (t0 + t1)):
        assert classify_impulse(problem, t * direction, model=model).label == 'certain'
    beyond = t1 + 1e-5 * max(1.0, t_max)
    assert classify_impulse(problem, beyond * direction, model=model).label == 'ambiguous'
    assert classify_impulse(problem, t_max * direction, model=model).label == 'ambiguous'
    assert certain_range(intervals) == (t0, t1)


def test_certain_intervals_on_example2_cover_the_capped_half_line():
    problem = example2()
    model = build_model(problem)
    s = compute_seating_set(problem, model, stability=False).seating_set
    direction = np.array([-1.0, -1.0, -1.0])
    t_min, t_max = s.ray_intervals(direction)
    assert np.isinf(t_max)
    intervals = certain_intervals(problem, direction, float(t_min), float(t_max), n_grid=9,
                                  model=model)
    cap = T_CAP_FACTOR * max(float(t_min), 1.0)
    assert intervals == [(pytest.approx(float(t_min)), pytest.approx(cap))]
    assert certain_intervals(problem, direction, 0.0, 0.1, n_grid=5, model=model) == []
    assert certain_range([]) != certain_range([])   # (nan, nan)
    with pytest.raises(InvalidInputError):
        certain_intervals(problem, direction, 1.0, 0.5)
