"""Tests of the static jamming test (seating_planner.execution.jamming): known answers, NNLS."""

import itertools
import math

from hypothesis import assume, given, settings
from hypothesis import strategies as st
import numpy as np
from problems import EXAMPLE2_NORMALS, EXAMPLE2_POINTS, SCENARIOS
import pytest
from scipy.optimize import nnls
from seating_planner.errors import InvalidInputError
from seating_planner.execution import jamming
from seating_planner.execution.jamming import (
    can_hold, held_wrench, jam_friction_share, jamming_subset, predict_jam)
from seating_planner.pushing.candidates import Candidate
from seating_planner.scenario import load_scenario


def _wedge(beta: float):
    """
    Two walls of a channel widening downward by beta each, and an off-centre floor.

    Wall contacts at (-1, 0) and (1, 0) with inward normals (cos b, -sin b) and
    (-cos b, -sin b); a floor contact at (0.5, -1) with normal (0, 1).  Pushed
    down through the COM, the walls alone hold the part exactly when
    mu > tan(beta): a wall force lambda (n + s mu t), |s| <= 1, has the upward
    component lambda (-sin b + s mu cos b), and the two walls' symmetric forces
    cancel in x and in moment.  The floor fixel alone (moment arm 0.5) cannot.
    """
    points = [(-1.0, 0.0), (1.0, 0.0), (0.5, -1.0)]
    normals = [(math.cos(beta), -math.sin(beta)), (-math.cos(beta), -math.sin(beta)),
               (0.0, 1.0)]
    return points, normals


def test_rectangle_pushed_into_the_corner_fixel_pair():
    """Example 2's fixels, push (-1, -1) through the COM: the left and first floor fixels."""
    # -w = (1, 1, 0) = W_n,0 + W_n,1 exactly (both moments are zero), W_n,2 has moment 1
    for mu in (0.0, 0.1, 0.5):
        assert jamming_subset(EXAMPLE2_POINTS, EXAMPLE2_NORMALS, mu, (-1.0, -1.0, 0.0)) == (0, 1)


def test_push_over_one_fixel_is_held_by_it_alone():
    """Straight down over the floor fixel at (0, -1): that fixel alone balances (0, -1, 0)."""
    assert jamming_subset(EXAMPLE2_POINTS, EXAMPLE2_NORMALS, 0.1, (0.0, -1.0, 0.0)) == (1,)


@pytest.mark.parametrize('mu, expect', [(0.0, None), (0.05, None), (0.099, None),
                                        (0.101, (0, 1)), (0.3, (0, 1))])
def test_wedge_jams_exactly_above_its_friction_threshold(mu, expect):
    points, normals = _wedge(math.atan(0.1))
    assert jamming_subset(points, normals, mu, (0.0, -1.0, 0.0)) == expect


def test_frictionless_example2_needs_all_three():
    """-w = W_n (1, 1, 1): W_n is invertible, the coefficients are unique and all positive."""
    w_n = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 1.0], [0.0, 0.0, 1.0]])
    w = -w_n @ np.ones(3)
    assert jamming_subset(EXAMPLE2_POINTS, EXAMPLE2_NORMALS, 0.0, w) is None
    assert can_hold(EXAMPLE2_POINTS, EXAMPLE2_NORMALS, 0.0, w)
    assert not can_hold(EXAMPLE2_POINTS, EXAMPLE2_NORMALS, 0.0, -w)   # pulled away: none holds


def _contacts(draw, n: int):
    angles = [draw(st.floats(0.0, 2.0 * math.pi)) for _ in range(n)]
    tilts = [draw(st.floats(-0.8, 0.8)) for _ in range(n)]
    radius = draw(st.floats(0.2, 2.0))
    points = np.array([(radius * math.cos(a), radius * math.sin(a)) for a in angles])
    normals = np.array([(math.cos(a + math.pi + t), math.sin(a + math.pi + t))
                        for a, t in zip(angles, tilts)])
    return points, normals


def _oracle_generators(points, normals, mu):
    """Friction-cone edges written out from scratch: (f, r x f) for f = n +- mu t."""
    cols, owner = [], []
    for i, (r, n) in enumerate(zip(points, normals)):
        t = np.array([-n[1], n[0]])
        for s in ((1.0, -1.0) if mu[i] > 0 else (0.0,)):
            f = n + s * mu[i] * t
            cols.append([f[0], f[1], r[0] * f[1] - r[1] * f[0]])
            owner.append(i)
    return np.array(cols).T, np.array(owner)


@st.composite
def frictionless_problems(draw):
    points, normals = _contacts(draw, 3)
    w_n = np.vstack([normals.T, points[:, 0] * normals[:, 1] - points[:, 1] * normals[:, 0]])
    assume(np.linalg.cond(w_n) < 1e3)
    lam = np.array([draw(st.floats(0.05, 2.0)) for _ in range(3)])
    zero = draw(st.sampled_from([None, 0, 1, 2]))
    if zero is not None:
        lam[zero] = 0.0
    return points, normals, w_n, lam, zero


@settings(max_examples=150)
@given(frictionless_problems())
def test_frictionless_answer_is_the_support_of_the_unique_balance(problem):
    """With mu = 0 and W_n invertible, -w = W_n lambda is unique: its support is the answer."""
    points, normals, w_n, lam, zero = problem
    got = jamming_subset(points, normals, 0.0, -w_n @ lam)
    if zero is None:
        assert got is None
    else:
        assert got == tuple(i for i in range(3) if i != zero)


@st.composite
def friction_problems(draw):
    n = draw(st.sampled_from([2, 3, 4]))
    points, normals = _contacts(draw, n)
    mu = np.array([draw(st.sampled_from([0.0, 0.05, 0.2, 0.6])) for _ in range(n)])
    angle = draw(st.floats(0.0, 2.0 * math.pi))
    moment = draw(st.floats(-1.5, 1.5))
    wrench = np.array([math.cos(angle), math.sin(angle), moment])
    return points, normals, mu, wrench


def _nnls_residual(generators, target) -> float:
    _, residual = nnls(generators, target)
    return residual


@settings(max_examples=300)
@given(friction_problems())
def test_lp_answer_matches_an_nnls_oracle(problem):
    """Smallest, then lexicographically first subset by NNLS on independently built edges."""
    points, normals, mu, wrench = problem
    generators, owner = _oracle_generators(points, normals, mu)
    lever = np.max(np.linalg.norm(points, axis=1))
    generators = generators * np.array([1.0, 1.0, 1.0 / lever])[:, None]
    target = -wrench * np.array([1.0, 1.0, 1.0 / lever])
    target /= np.linalg.norm(target)
    n = len(points)
    expect = None
    for k in range(1, n):
        for subset in itertools.combinations(range(n), k):
            res = _nnls_residual(generators[:, np.isin(owner, subset)], target)
            # the LP accepts an L1 residual to 1e-7: L2 below 1e-9 is inside for both,
            # above 1e-5 outside for both; between, on the edge of a cone, either is right
            if 1e-9 < res < 1e-5:
                return
            if res <= 1e-9 and expect is None:
                expect = subset
    assert jamming_subset(points, normals, mu, wrench) == expect


@settings(max_examples=300)
@given(friction_problems())
def test_the_nnls_decision_is_the_lp_answer(problem):
    """Cone membership decided by NNLS first is the LP's answer, for every subset."""
    points, normals, mu, wrench = problem
    generators, owner, target = jamming._prepare(points, normals, mu, wrench)
    for k in range(1, len(points) + 1):
        for subset in itertools.combinations(range(len(points)), k):
            cols = np.isin(owner, subset)
            assert jamming._balances(generators[:, cols], target) == \
                jamming._balances_lp(generators[:, cols], target)


def test_a_target_on_the_surface_of_the_cone_is_left_to_the_lp(monkeypatch):
    """Residual (0, a, a), a = 6e-8: L2 8.5e-8 <= 1e-7 < L1 1.2e-7, so the LP decides."""
    generators = np.array([[1.0], [0.0], [0.0]])
    calls = []

    def lp(g, t):
        calls.append(t)
        return False
    monkeypatch.setattr(jamming, '_balances_lp', lp)
    a = 6e-8
    assert not jamming._balances(generators, np.array([1.0, -a, -a]))
    assert len(calls) == 1
    # clearly inside (residual 0) and clearly outside (L2 1e-3): NNLS alone
    assert jamming._balances(generators, np.array([2.0, 0.0, 0.0]))
    assert not jamming._balances(generators, np.array([1.0, 1e-3, 0.0]))
    assert len(calls) == 1
    # no columns: the LP (the empty cone holds only the origin)
    assert not jamming._balances(np.zeros((3, 0)), np.array([1.0, 0.0, 0.0]))
    assert len(calls) == 2


def test_between_the_two_residuals_the_lp_answers():
    """L2 8.5e-8 would say inside, L1 1.2e-7 says outside: the answer is outside."""
    generators = np.array([[1.0], [0.0], [0.0]])
    for a in (5.5e-8, 6e-8, 7e-8):
        target = np.array([1.0, -a, -a])
        assert not jamming._balances_lp(generators, target)
        assert not jamming._balances(generators, target)


def test_held_wrench_of_a_turned_part():
    """Point (1, 0), direction (0, 1) at theta = pi/2: r = (0, 1), F = (-f, 0), moment f."""
    cand = Candidate(np.array([1.0, 0.0]), np.array([0.0, 1.0]), 0, 0.0, 'boundary')
    w = held_wrench(cand, (0.3, -0.2, math.pi / 2), force=2.0)
    np.testing.assert_allclose(w, [-2.0, 0.0, 2.0], atol=1e-12)


def test_predict_jam_on_the_rectangle_scenario():
    """Seated rectangle pushed down at (0, 1), above the floor fixel at (0, -1): it holds alone."""
    scenario = load_scenario(SCENARIOS / 'rectangle_fixels.yaml')
    boundary = scenario.problem.part.boundary
    down = Candidate(np.array([0.0, 1.0]), np.array([0.0, -1.0]), 2, 0.6, 'boundary')
    assert predict_jam(boundary, scenario.fixels, down) == (1,)
    assert predict_jam(boundary, scenario.fixels, down, normal='surface') == (1,)
    corner = Candidate(np.array([1.5, 1.0]), np.array([-1.0, -1.0]) / math.sqrt(2.0), 2, 0.0,
                       'vertex')
    # moment 1.5 (-1) - 1 (-1) = -0.5: -w = (1, 1, 0.5) / sqrt 2 = W_n (1, 0.5, 0.5) / sqrt 2
    assert predict_jam(boundary, scenario.fixels, corner) is None


@pytest.mark.parametrize('args, field', [
    (([(0.0, 0.0)], [(1.0, 0.0)], 0.0, (0.0, 0.0, 0.0)), 'wrench'),
    (([(0.0, 0.0)], [(1.0, 0.0)], 0.0, (1.0, 0.0)), 'wrench'),
    (([(0.0, 0.0)], [(0.0, 0.0)], 0.0, (1.0, 0.0, 0.0)), 'normals'),
    (([(0.0, 0.0), (1.0, 0.0)], [(1.0, 0.0)], 0.0, (1.0, 0.0, 0.0)), 'normals'),
    (([(0.0, 0.0)], [(1.0, 0.0)], -0.1, (1.0, 0.0, 0.0)), 'friction'),
    (([(0.0, float('nan'))], [(1.0, 0.0)], 0.0, (1.0, 0.0, 0.0)), 'points'),
])
def test_bad_input_names_the_field(args, field):
    with pytest.raises(InvalidInputError) as info:
        jamming_subset(*args)
    assert info.value.field == field


@pytest.mark.parametrize('mu', [0.15, 0.2, 0.5])
def test_wedge_jam_needs_the_friction_share_tan_beta_over_mu(mu):
    """The wedge holds from mu' = tan(beta) = 0.1 on: share 0.1 / mu of the friction."""
    points, normals = _wedge(math.atan(0.1))
    share = jam_friction_share(points, normals, mu, (0.0, -1.0, 0.0), tol=1e-9)
    assert share == pytest.approx(0.1 / mu, abs=1e-5)   # the LP accepts residuals to 1e-7


def test_friction_share_of_a_geometric_jam_and_of_no_jam():
    """The corner pair holds (-1, -1, 0) without friction: 0; the frictionless fixture: None."""
    assert jam_friction_share(EXAMPLE2_POINTS, EXAMPLE2_NORMALS, 0.3, (-1.0, -1.0, 0.0)) == 0.0
    points, normals = _wedge(math.atan(0.1))
    assert jam_friction_share(points, normals, 0.05, (0.0, -1.0, 0.0)) is None


def test_predict_jam_with_the_wrench_fixed_at_the_start_pose():
    """Pushed down at (0, 1) from a turned start: the leftward share needs the floor friction."""
    scenario = load_scenario(SCENARIOS / 'rectangle_fixels.yaml')
    boundary = scenario.problem.part.boundary
    down = Candidate(np.array([0.5, 1.0]), np.array([0.0, -1.0]), 2, 0.4, 'boundary')
    # turned by -0.06 the push is (-sin 0.06, -cos 0.06): the floor pair holds it only with
    # friction tan 0.06 = 0.06 < 0.1 of the floor fixels
    start = (0.05, 0.06, -0.06)
    assert predict_jam(boundary, scenario.fixels, down, wrench_pose=start) == (1, 2)
    frictionless = [type(f)(f.position, f.normal, 0.0) for f in scenario.fixels]
    assert predict_jam(boundary, frictionless, down, wrench_pose=start) is None
