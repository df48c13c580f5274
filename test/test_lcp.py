"""Tests of the Lemke LCP solver in :mod:`seating_planner.dynamics.lcp`."""

import itertools
import timeit

from hypothesis import given, settings
from hypothesis import strategies as st
import numpy as np
import pytest

from seating_planner.dynamics.lcp import LCPResult, solve_lcp
from seating_planner.errors import InvalidInputError

COTTLE_B = np.array([[0.0, -1.0, 2.0], [2.0, 0.0, -2.0], [-1.0, 1.0, 0.0]])
COTTLE_b = np.array([-3.0, 6.0, -1.0])

# Murty's 3x3 cyclic P-matrix, on which Bard-type principal pivoting cycles for b = -e.
MURTY_B = np.array([[1.0, 2.0, 0.0], [0.0, 1.0, 2.0], [2.0, 0.0, 1.0]])


def brute_force_lcp(B, b):
    """Solve LCP(B, b) by trying all 2^n complementary bases; return z with least violation."""
    n = b.shape[0]
    best, best_violation = None, np.inf
    for mask in itertools.product((False, True), repeat=n):
        basic = np.array(mask, dtype=bool)
        z = np.zeros(n)
        if basic.any():
            try:
                z[basic] = np.linalg.solve(B[np.ix_(basic, basic)], -b[basic])
            except np.linalg.LinAlgError:
                continue
        w = B @ z + b
        violation = max(0.0, -z.min(), -w[~basic].min() if (~basic).any() else 0.0)
        if violation < best_violation:
            best, best_violation = z, violation
    assert best is not None and best_violation <= 1e-9 * max(1.0, np.abs(b).max())
    return best


def assert_lcp_solution(result, B, b, atol=1e-8):
    """Check that ``result`` is a verified solution of LCP(B, b) to ``atol``."""
    assert isinstance(result, LCPResult)
    assert result.status == 'solved' and result.ok, result.message
    z, w = result.z, result.w
    assert z.shape == b.shape and w.shape == b.shape
    scale = max(1.0, np.abs(b).max(), np.abs(B).max() * np.abs(z).max())
    assert z.min() >= -atol * scale
    assert w.min() >= -atol * scale
    np.testing.assert_allclose(w, B @ z + b, rtol=0.0, atol=atol * scale)
    assert np.abs(w * z).max() <= atol * scale
    assert 0.0 <= result.residual <= atol * scale


def random_p_matrix_problem(rng, n, skew=False):
    """Return a random positive definite (hence P-matrix) B and a random b."""
    A = rng.uniform(-1.0, 1.0, size=(n, n))
    B = A @ A.T + 0.1 * np.eye(n)
    if skew:
        S = rng.uniform(-2.0, 2.0, size=(n, n))
        B = B + S - S.T
    return B, rng.uniform(-1.0, 1.0, size=n)


# --- Known answers -------------------------------------------------------------------------


def test_cottle_example():
    result = solve_lcp(COTTLE_B, COTTLE_b)
    assert_lcp_solution(result, COTTLE_B, COTTLE_b)
    np.testing.assert_allclose(result.z, [0.0, 1.0, 3.0], atol=1e-12)
    # w = B z + b = (0 - 1 + 6 - 3, 0 + 0 - 6 + 6, 0 + 1 + 0 - 1) = (2, 0, 0).
    np.testing.assert_allclose(result.w, [2.0, 0.0, 0.0], atol=1e-12)
    assert result.pivots >= 2


def test_cottle_example_other_covering_vector():
    # The solution (0, 1, 3) is the only one (checked by enumerating the 8 bases).
    np.testing.assert_allclose(brute_force_lcp(COTTLE_B, COTTLE_b), [0.0, 1.0, 3.0])
    result = solve_lcp(COTTLE_B, COTTLE_b, covering=np.array([1.0, 2.0, 3.0]))
    assert_lcp_solution(result, COTTLE_B, COTTLE_b)
    np.testing.assert_allclose(result.z, [0.0, 1.0, 3.0], atol=1e-12)


def test_positive_definite_2x2_one_active():
    # B = [[2, 1], [1, 2]], b = (-5, 6).  Try z2 = 0: w1 = 2 z1 - 5 = 0 gives z1 = 5/2, and
    # then w2 = z1 + 6 = 17/2 >= 0.  B is positive definite, so this is the unique solution.
    B = np.array([[2.0, 1.0], [1.0, 2.0]])
    b = np.array([-5.0, 6.0])
    result = solve_lcp(B, b)
    assert_lcp_solution(result, B, b)
    np.testing.assert_allclose(result.z, [2.5, 0.0], atol=1e-12)
    np.testing.assert_allclose(result.w, [0.0, 8.5], atol=1e-12)


def test_positive_definite_2x2_both_active():
    # 2 z1 + z2 = 4 and z1 + 2 z2 = 5 give z = (1, 2) > 0 with w = 0.
    B = np.array([[2.0, 1.0], [1.0, 2.0]])
    b = np.array([-4.0, -5.0])
    result = solve_lcp(B, b)
    assert_lcp_solution(result, B, b)
    np.testing.assert_allclose(result.z, [1.0, 2.0], atol=1e-12)
    np.testing.assert_allclose(result.w, [0.0, 0.0], atol=1e-12)


def test_trivial_case_b_nonnegative():
    B = np.array([[1.0, -3.0], [5.0, 0.0]])
    b = np.array([0.0, 2.5])
    result = solve_lcp(B, b)
    assert result.ok and result.pivots == 0 and result.residual == 0.0
    np.testing.assert_array_equal(result.z, [0.0, 0.0])
    np.testing.assert_array_equal(result.w, b)


def test_accepts_lists():
    result = solve_lcp([[2, 1], [1, 2]], [-4, -5])
    np.testing.assert_allclose(result.z, [1.0, 2.0], atol=1e-12)


def test_scaled_data_gives_scaled_solution():
    # LCP(s B, t b) has the solution z t / s when LCP(B, b) has z.
    B = np.array([[2.0, 1.0], [1.0, 2.0]])
    b = np.array([-4.0, -5.0])
    for s, t in [(1e-6, 1.0), (1e6, 1e-3), (1e-4, 1e5)]:
        result = solve_lcp(s * B, t * b)
        assert_lcp_solution(result, s * B, t * b)
        np.testing.assert_allclose(result.z, np.array([1.0, 2.0]) * t / s, rtol=1e-10)


# --- Ray termination -----------------------------------------------------------------------


def test_ray_on_infeasible_1x1():
    # w = -z - 1 <= -1 < 0 for every z >= 0, so no w >= 0 exists: the LCP is infeasible.
    result = solve_lcp(np.array([[-1.0]]), np.array([-1.0]))
    assert result.status == 'ray' and not result.ok
    assert result.z is None and result.w is None
    assert result.residual == np.inf


def test_ray_on_infeasible_psd_2x2():
    # B = [[1, -1], [-1, 1]] is positive semi-definite.  With b = (-1, -1),
    # w1 + w2 = (z1 - z2 - 1) + (z2 - z1 - 1) = -2 < 0, so w >= 0 is impossible.  For a
    # PSD (copositive-plus) B, Lemke's method ends on a ray exactly when the LCP is infeasible.
    result = solve_lcp(np.array([[1.0, -1.0], [-1.0, 1.0]]), np.array([-1.0, -1.0]))
    assert result.status == 'ray'
    assert result.z is None and result.w is None


# --- Degenerate problems (ties in the ratio test) ------------------------------------------


def test_degenerate_identity_repeated_entries():
    # Every ratio ties at every pivot.  w = z - 1 forces z = 1, w = 0.
    B = np.eye(4)
    b = -np.ones(4)
    result = solve_lcp(B, b)
    assert_lcp_solution(result, B, b)
    np.testing.assert_allclose(result.z, np.ones(4), atol=1e-12)
    np.testing.assert_allclose(result.w, np.zeros(4), atol=1e-12)


def test_degenerate_identity_like_with_zeros():
    # B = I + 0.5 (upper) has positive principal minors; b has repeated -2 and zeros, so basic
    # variables at zero occur.  Solution by back substitution: z4 = 2, w3 = z3 + 1 - 0 > 0
    # gives z3 = 0, z2: z2 + 0 + 1 - 2 = 0 gives z2 = 1, z1: z1 + 0.5 + 1 - 0 > 0 gives z1 = 0.
    B = np.eye(4) + np.triu(0.5 * np.ones((4, 4)), 1)
    b = np.array([0.0, -2.0, 0.0, -2.0])
    result = solve_lcp(B, b)
    assert_lcp_solution(result, B, b)
    np.testing.assert_allclose(result.z, [0.0, 1.0, 0.0, 2.0], atol=1e-12)
    np.testing.assert_allclose(result.w, [1.5, 0.0, 1.0, 0.0], atol=1e-12)


def test_degenerate_two_by_two_tie():
    B = np.array([[2.0, 1.0], [1.0, 2.0]])
    b = np.array([-3.0, -3.0])
    result = solve_lcp(B, b)
    assert_lcp_solution(result, B, b)
    np.testing.assert_allclose(result.z, [1.0, 1.0], atol=1e-12)


def test_murty_cyclic_example():
    # Murty's example: z = (1/3, 1/3, 1/3) solves z1 + 2 z2 = 1, z2 + 2 z3 = 1, 2 z1 + z3 = 1.
    # Every ratio test here is a tie; breaking ties by lowest row index instead of the
    # lexicographic rule makes Lemke's method cycle on this problem (checked by mutation).
    b = -np.ones(3)
    result = solve_lcp(MURTY_B, b)
    assert_lcp_solution(result, MURTY_B, b)
    np.testing.assert_allclose(result.z, np.full(3, 1.0 / 3.0), atol=1e-12)
    np.testing.assert_allclose(result.w, np.zeros(3), atol=1e-12)


@pytest.mark.parametrize('b, z, w', [
    # w2 = z2 + 2 z3 = 0 at the solution: degenerate (both w2 and z2 zero).
    ((-1.0, 0.0, -1.0), (1.0, 0.0, 0.0), (0.0, 0.0, 1.0)),
    ((0.0, -1.0, 0.0), (0.0, 1.0, 0.0), (2.0, 0.0, 0.0)),
    ((0.0, 0.0, -1.0), (0.0, 0.0, 1.0), (0.0, 2.0, 0.0)),
])
def test_murty_cyclic_degenerate_right_hand_sides(b, z, w):
    b = np.array(b)
    result = solve_lcp(MURTY_B, b)
    assert_lcp_solution(result, MURTY_B, b)
    np.testing.assert_allclose(result.z, z, atol=1e-12)
    np.testing.assert_allclose(result.w, w, atol=1e-12)
    np.testing.assert_allclose(brute_force_lcp(MURTY_B, b), z, atol=1e-12)


@pytest.mark.parametrize('n', [2, 5, 8])
def test_murty_triangular_example(n):
    # Murty's triangular P-matrix (1 on the diagonal, 2 above) with b = -e: all first ratios
    # tie.  Back substitution gives z_n = 1, then w_i = z_i + 2 - 1 > 0 forces z_i = 0.
    B = np.eye(n) + np.triu(2.0 * np.ones((n, n)), 1)
    b = -np.ones(n)
    result = solve_lcp(B, b)
    assert_lcp_solution(result, B, b)
    np.testing.assert_allclose(result.z, np.eye(n)[-1], atol=1e-12)
    np.testing.assert_allclose(result.w, 1.0 - np.eye(n)[-1], atol=1e-12)


def test_degenerate_psd_nonunique():
    # B = [[1, 1], [1, 1]] is PSD; every z >= 0 with z1 + z2 = 1 solves LCP(B, -e).
    B = np.ones((2, 2))
    b = -np.ones(2)
    result = solve_lcp(B, b)
    assert_lcp_solution(result, B, b)
    assert result.z.sum() == pytest.approx(1.0, abs=1e-12)


@settings(derandomize=True, max_examples=100, deadline=None)
@given(n=st.integers(1, 6), seed=st.integers(0, 2**32 - 1))
def test_degenerate_integer_problems_match_brute_force(n, seed):
    # Small-integer data with b in {-1, 0}: exact ties in the ratio test are the rule.
    rng = np.random.default_rng(seed)
    A = rng.integers(-2, 3, size=(n, n)).astype(float)
    B = A @ A.T + np.eye(n)
    b = rng.choice([-1.0, 0.0], size=n)
    if b.min() == 0.0:
        b[0] = -1.0
    result = solve_lcp(B, b)
    assert_lcp_solution(result, B, b)
    np.testing.assert_allclose(result.z, brute_force_lcp(B, b), atol=1e-8)


# --- Random P-matrix problems ---------------------------------------------------------------


@st.composite
def pd_problems(draw):
    n = draw(st.integers(1, 8))
    entries = st.floats(-1.0, 1.0, allow_nan=False, allow_infinity=False)
    A = np.array(draw(st.lists(entries, min_size=n * n, max_size=n * n))).reshape(n, n)
    b = np.array(draw(st.lists(st.floats(-5.0, 5.0), min_size=n, max_size=n)))
    return A @ A.T + 0.1 * np.eye(n), b


@settings(derandomize=True, max_examples=200, deadline=None)
@given(problem=pd_problems())
def test_random_positive_definite_matches_brute_force(problem):
    # A positive definite B is a P-matrix, so the solution is unique and must coincide with
    # the one found by enumerating the 2^n complementary bases.
    B, b = problem
    result = solve_lcp(B, b)
    assert_lcp_solution(result, B, b, atol=1e-8)
    if b.shape[0] <= 6:
        z = brute_force_lcp(B, b)
        np.testing.assert_allclose(result.z, z, rtol=1e-6, atol=1e-7)


@settings(derandomize=True, max_examples=100, deadline=None)
@given(n=st.integers(1, 8), seed=st.integers(0, 2**32 - 1))
def test_random_nonsymmetric_p_matrix(n, seed):
    # B = A A^T + 0.1 I + (S - S^T): x^T B x = x^T (A A^T + 0.1 I) x > 0, so B is positive
    # definite (not symmetric) and hence a P-matrix: unique solution.
    rng = np.random.default_rng(seed)
    B, b = random_p_matrix_problem(rng, n, skew=True)
    result = solve_lcp(B, b)
    assert_lcp_solution(result, B, b)
    if n <= 6:
        np.testing.assert_allclose(result.z, brute_force_lcp(B, b), rtol=1e-6, atol=1e-7)


def test_random_covering_vector_same_solution():
    rng = np.random.default_rng(7)
    B, b = random_p_matrix_problem(rng, 6, skew=True)
    reference = solve_lcp(B, b)
    result = solve_lcp(B, b, covering=rng.uniform(0.1, 10.0, size=6))
    assert_lcp_solution(result, B, b)
    np.testing.assert_allclose(result.z, reference.z, rtol=1e-9, atol=1e-10)


def test_12x12_problem_and_timing():
    rng = np.random.default_rng(12)
    B, b = random_p_matrix_problem(rng, 12, skew=True)
    result = solve_lcp(B, b)
    assert_lcp_solution(result, B, b)
    seconds = timeit.timeit(lambda: solve_lcp(B, b), number=20) / 20
    assert seconds < 0.5  # generous: a few hundred microseconds is typical


# --- Limits and verification ---------------------------------------------------------------


def test_max_pivots():
    full = solve_lcp(COTTLE_B, COTTLE_b)
    assert full.ok and full.pivots > 1
    capped = solve_lcp(COTTLE_B, COTTLE_b, max_pivots=1)
    assert capped.status == 'max_pivots' and not capped.ok
    assert capped.z is None and capped.w is None and capped.residual == np.inf
    assert capped.pivots == 1
    assert solve_lcp(COTTLE_B, COTTLE_b, max_pivots=full.pivots - 1).status == 'max_pivots'
    assert solve_lcp(COTTLE_B, COTTLE_b, max_pivots=full.pivots).ok


def test_unverified_when_tolerance_unreachable():
    # No floating-point answer meets a 1e-30 relative tolerance: must not be reported solved.
    # All eight constraints are active at the solution (w = 0, z > 0), so w = B z + b carries
    # rounding error.
    rng = np.random.default_rng(3)
    B, _ = random_p_matrix_problem(rng, 8)
    b = -B @ rng.uniform(0.5, 2.0, size=8)
    assert solve_lcp(B, b).ok
    result = solve_lcp(B, b, tol=1e-30)
    assert result.status == 'unverified' and not result.ok
    assert result.z is None and result.w is None
    assert 0.0 < result.residual < 1e-10


def test_bad_refinement_falls_back_to_tableau(monkeypatch):
    # If the re-solve of the basic system were wrong, the tableau answer must be kept.
    from seating_planner.dynamics import lcp
    monkeypatch.setattr(lcp, '_refine', lambda B, b, basis: np.full(b.shape, 7.0))
    result = lcp.solve_lcp(COTTLE_B, COTTLE_b)
    assert_lcp_solution(result, COTTLE_B, COTTLE_b)
    np.testing.assert_allclose(result.z, [0.0, 1.0, 3.0], atol=1e-12)


def test_result_is_frozen():
    result = solve_lcp(COTTLE_B, COTTLE_b)
    with pytest.raises(AttributeError):
        result.status = 'ray'


# --- Input validation ----------------------------------------------------------------------


@pytest.mark.parametrize('kwargs, field', [
    (dict(B=np.eye(2), b=np.array([np.nan, -1.0])), 'b'),
    (dict(B=np.eye(2), b=np.array([np.inf, -1.0])), 'b'),
    (dict(B=np.array([[1.0, np.nan], [0.0, 1.0]]), b=-np.ones(2)), 'B'),
    (dict(B=np.ones((2, 3)), b=-np.ones(2)), 'B'),
    (dict(B=np.ones(3), b=-np.ones(3)), 'B'),
    (dict(B=np.ones((2, 2, 2)), b=-np.ones(2)), 'B'),
    (dict(B=np.zeros((0, 0)), b=np.zeros(0)), 'B'),
    (dict(B=np.array([['a', 'b'], ['c', 'd']]), b=-np.ones(2)), 'B'),
    (dict(B=np.eye(2) * 1j, b=-np.ones(2)), 'B'),
    (dict(B=np.eye(2), b=-np.ones(3)), 'b'),
    (dict(B=np.eye(2), b=-np.ones((2, 1))), 'b'),
    (dict(B=np.eye(2), b=-np.ones(2), covering=np.array([1.0, 0.0])), 'covering'),
    (dict(B=np.eye(2), b=-np.ones(2), covering=np.array([1.0, -2.0])), 'covering'),
    (dict(B=np.eye(2), b=-np.ones(2), covering=np.ones(3)), 'covering'),
    (dict(B=np.eye(2), b=-np.ones(2), covering=np.array([1.0, np.nan])), 'covering'),
    (dict(B=np.eye(2), b=-np.ones(2), max_pivots=0), 'max_pivots'),
    (dict(B=np.eye(2), b=-np.ones(2), max_pivots=2.5), 'max_pivots'),
    (dict(B=np.eye(2), b=-np.ones(2), tol=0.0), 'tol'),
    (dict(B=np.eye(2), b=-np.ones(2), tol=float('nan')), 'tol'),
])
def test_invalid_input_names_field(kwargs, field):
    with pytest.raises(InvalidInputError) as info:
        solve_lcp(**kwargs)
    assert info.value.field == field


def test_round_off_negative_b_is_the_trivial_solution():
    # A part at rest in contact: b is zero up to round-off.  Without the tolerance
    # Lemke's method ends on a secondary ray of this (copositive, not P) matrix.
    B = np.array([[0.0, 1.0], [-1.0, 0.0]])
    b = np.array([-1e-13, 0.0])
    result = solve_lcp(B, b)
    assert result.ok
    np.testing.assert_array_equal(result.z, [0.0, 0.0])
    assert result.residual == pytest.approx(1e-13)
    # A clearly negative entry is not round-off: the solver pivots.
    assert solve_lcp(B, np.array([-1e-3, 0.0])).pivots > 0
