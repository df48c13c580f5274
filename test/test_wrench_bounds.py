"""Tests of seating_planner.sets.wrench_bounds: conservative wrench cones of boundary pieces."""

import math

from hypothesis import given, settings
from hypothesis import strategies as st
import numpy as np
import pytest
from scipy.optimize import nnls

from seating_planner.errors import InvalidInputError
from seating_planner.geometry import bezier_derivative_ctrl, bezier_eval, bezier_restrict, rotate
from seating_planner.sets.wrench_bounds import cross2, piece_wrench_cones, point_wrenches

SAMPLES_PER_PIECE = 250


def in_cone(rays, wrenches):
    """Return the largest relative nnls residual of ``wrenches (m, 3)`` in cone(rays (4, 3))."""
    worst = 0.0
    for w in wrenches:
        _, residual = nnls(rays.T, w)
        worst = max(worst, residual / max(1.0, np.linalg.norm(w)))
    return worst


def sample_contact_wrenches(piece, mu, rng, m, edge=None):
    """
    Exact contact wrenches of ``m`` random points/directions of a Bezier piece (r frame).

    ``edge`` -1 or +1: only the clockwise or counter-clockwise friction-cone edge of
    each point (the ends of the piece included).
    """
    tau = np.concatenate([[0.0, 1.0], rng.uniform(0, 1, m - 2)])
    spin = rng.uniform(-1, 1, m) * math.atan(mu)
    spin[:2] = [-math.atan(mu), math.atan(mu)]    # friction-cone edges at the ends
    if edge is not None:
        spin[:] = edge * math.atan(mu)
    tangent = bezier_eval(bezier_derivative_ctrl(piece), tau)
    speed = np.linalg.norm(tangent, axis=1)
    keep = speed > 1e-9 * np.max(speed)           # drop cusps (no normal there)
    tau, spin, tangent, speed = tau[keep], spin[keep], tangent[keep], speed[keep]
    normal = np.stack([-tangent[:, 1], tangent[:, 0]], axis=1) / speed[:, None]
    c, s = np.cos(spin), np.sin(spin)
    d = np.stack([c * normal[:, 0] - s * normal[:, 1], s * normal[:, 0] + c * normal[:, 1]],
                 axis=1)
    r = bezier_eval(piece, tau)
    return np.concatenate([d, cross2(r, d)[:, None]], axis=1)


coordinate = st.floats(-2.0, 2.0, allow_nan=False)


def run_property(degree, max_examples):
    """Run the containment property for pieces of ``degree``; return the wrench count."""
    counts = {'wrenches': 0, 'valid': 0}

    @settings(derandomize=True, deadline=None, max_examples=max_examples)
    @given(ctrl=st.lists(coordinate, min_size=2 * (degree + 1), max_size=2 * (degree + 1)),
           interval=st.tuples(st.floats(0, 1), st.floats(0, 1)),
           mu=st.floats(0.0, 0.5),
           angle=st.floats(-math.pi, math.pi),
           offset=st.tuples(coordinate, coordinate),
           seed=st.integers(0, 2 ** 31))
    def check(ctrl, interval, mu, angle, offset, seed):
        base = np.array(ctrl).reshape(degree + 1, 2)
        lo, hi = sorted(interval)
        if hi - lo < 1e-3:
            lo, hi = 0.0, 1.0
        # Piece of the curve, rotated by the pose, expressed relative to the COM.
        piece = rotate(angle, bezier_restrict(base[None], lo, hi)[0]) + np.array(offset)
        cone = piece_wrench_cones(piece[None], mu)
        if not cone.valid[0]:
            assert np.all(np.isnan(cone.rays[0]))
            return
        rays = cone.rays[0]
        np.testing.assert_allclose(np.linalg.norm(rays[:, :2], axis=1), 1.0)
        assert cone.theta_width[0] < math.pi
        rng = np.random.default_rng(seed)
        wrenches = sample_contact_wrenches(piece, mu, rng, SAMPLES_PER_PIECE)
        assert in_cone(rays, wrenches) <= 1e-9
        counts['wrenches'] += len(wrenches)
        counts['valid'] += 1

    check()
    return counts


def test_cubic_piece_cones_contain_all_sampled_contact_wrenches():
    counts = run_property(3, max_examples=150)
    assert counts['valid'] >= 40
    assert counts['wrenches'] >= 10_000


def test_polygon_piece_cones_contain_all_sampled_contact_wrenches():
    counts = run_property(1, max_examples=60)
    assert counts['wrenches'] >= 10_000


def edge_family_cones(cone, i=0):
    """Return the cones ``(4, 3)`` of the clockwise and counter-clockwise edges of piece i."""
    rays, edge = cone.rays[i], cone.edge_rays[i]
    return np.vstack([rays[:2], edge[:2]]), np.vstack([edge[2:], rays[2:]])


@settings(derandomize=True, deadline=None, max_examples=120)
@given(ctrl=st.lists(coordinate, min_size=8, max_size=8),
       interval=st.tuples(st.floats(0, 1), st.floats(0, 1)),
       mu=st.floats(0.01, 0.5),
       angle=st.floats(-math.pi, math.pi),
       seed=st.integers(0, 2 ** 31))
def test_edge_family_cones_contain_every_edge_wrench_of_their_side(ctrl, interval, mu, angle,
                                                                   seed):
    lo, hi = sorted(interval)
    if hi - lo < 1e-3:
        lo, hi = 0.0, 1.0
    piece = rotate(angle, bezier_restrict(np.array(ctrl).reshape(1, 4, 2), lo, hi)[0])
    cone = piece_wrench_cones(piece[None], mu)
    if not cone.valid[0]:
        assert np.all(np.isnan(cone.edge_rays[0]))
        return
    minus, plus = edge_family_cones(cone)
    np.testing.assert_allclose(np.linalg.norm(cone.edge_rays[0, :, :2], axis=1), 1.0)
    rng = np.random.default_rng(seed)
    assert in_cone(minus, sample_contact_wrenches(piece, mu, rng, 100, edge=-1)) <= 1e-9
    assert in_cone(plus, sample_contact_wrenches(piece, mu, rng, 100, edge=+1)) <= 1e-9
    # Inside the piece cone (of which they are the two sides).
    assert in_cone(cone.rays[0], np.vstack([minus, plus])) <= 1e-9


def test_edge_family_cones_of_a_straight_edge_are_its_edge_wrenches():
    a, b = np.array([0.3, -1.0]), np.array([-0.4, 2.0])
    mu = 0.2
    cone = piece_wrench_cones(np.array([[a, b]]), mu)
    minus, plus = edge_family_cones(cone)
    r = np.linspace(0, 1, 11)[:, None] * (b - a) + a
    normal = np.tile(rotate(0.5 * math.pi, (b - a) / np.linalg.norm(b - a)), (11, 1))
    edges = point_wrenches(r, normal, mu)                    # (11, 2, 3)
    assert in_cone(minus, edges[:, 0]) <= 1e-12
    assert in_cone(plus, edges[:, 1]) <= 1e-12
    # Tight: a straight edge turns no tangent, so each family misses the other's edges.
    for w in edges[:, 1]:
        assert in_cone(minus, w[None]) > 1e-3
    for w in edges[:, 0]:
        assert in_cone(plus, w[None]) > 1e-3
    frictionless = piece_wrench_cones(np.array([[a, b]]), 0.0)
    np.testing.assert_allclose(edge_family_cones(frictionless)[0], frictionless.rays[0],
                               atol=1e-15)


def test_straight_edge_frictionless_is_tight():
    a, b = np.array([0.3, -1.0]), np.array([-0.4, 2.0])
    cone = piece_wrench_cones(np.array([[a, b]]), 0.0)
    assert cone.valid[0] and cone.theta_width[0] == pytest.approx(0.0, abs=1e-15)
    ends = point_wrenches(np.array([a, b]), np.tile([-(b - a)[1], (b - a)[0]], (2, 1)), 0.0)
    moments = ends[:, 0, 2]
    rays = cone.rays[0]
    np.testing.assert_allclose(rays[:, :2], np.tile(ends[0, 0, :2], (4, 1)), atol=1e-15)
    np.testing.assert_allclose(rays[[0, 2], 2], min(moments), atol=1e-15)
    np.testing.assert_allclose(rays[[1, 3], 2], max(moments), atol=1e-15)
    # The same cubic (a straight line in Bezier form) gives the same cone.
    cubic = np.array([[a, (2 * a + b) / 3, (a + 2 * b) / 3, b]])
    np.testing.assert_allclose(piece_wrench_cones(cubic, 0.0).rays, cone.rays, atol=1e-14)


def test_straight_edge_with_friction_uses_friction_cone_edges():
    a, b = np.array([1.0, 0.0]), np.array([1.0, 1.0])   # tangent +y, inward normal -x
    mu = 0.3
    cone = piece_wrench_cones(np.array([[a, b]]), mu)
    assert cone.theta_start[0] == pytest.approx(math.pi - math.atan(mu))
    assert cone.theta_width[0] == pytest.approx(2 * math.atan(mu))
    ends = point_wrenches(np.array([a, b]), np.array([[-1.0, 0.0], [-1.0, 0.0]]), mu)
    rays = cone.rays[0]
    np.testing.assert_allclose(rays[0, :2], ends[0, 0, :2], atol=1e-15)
    np.testing.assert_allclose(rays[2, :2], ends[0, 1, :2], atol=1e-15)
    np.testing.assert_allclose(rays[0, 2], min(ends[:, 0, 2]), atol=1e-15)
    np.testing.assert_allclose(rays[1, 2], max(ends[:, 0, 2]), atol=1e-15)
    np.testing.assert_allclose(rays[2, 2], min(ends[:, 1, 2]), atol=1e-15)
    np.testing.assert_allclose(rays[3, 2], max(ends[:, 1, 2]), atol=1e-15)


def test_tangent_turning_pi_or_more_is_invalid_and_halves_are_valid():
    half_turn = np.array([[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]])  # exactly pi
    more = np.array([[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [-0.5, 0.5]]])     # > pi
    loop = np.array([[[0.0, 0.0], [1.0, 1.0], [0.0, 1.0], [0.0, -1.0]]])    # 270 degrees
    for piece in (half_turn, more, loop):
        cone = piece_wrench_cones(piece, 0.0)
        assert not cone.valid[0]
        assert np.all(np.isnan(cone.rays))
    halves = bezier_restrict(np.repeat(half_turn, 2, axis=0), [0.0, 0.5], [0.5, 1.0])
    assert np.all(piece_wrench_cones(halves, 0.0).valid)


def test_friction_widening_can_invalidate():
    quarter = np.array([[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]])     # quadratic, 90 degrees
    assert piece_wrench_cones(quarter, 0.99).valid[0]
    assert not piece_wrench_cones(quarter, 1.0).valid[0]        # width exactly pi
    assert not piece_wrench_cones(quarter, 1.5).valid[0]


def test_degenerate_piece_is_invalid():
    cone = piece_wrench_cones(np.zeros((1, 4, 2)) + 0.5, 0.1)
    assert not cone.valid[0] and np.isnan(cone.theta_start[0])


def test_batch_matches_single_pieces():
    rng = np.random.default_rng(3)
    ctrl = rng.uniform(-1, 1, (50, 4, 2))
    cones = piece_wrench_cones(ctrl, 0.2)
    assert cones.rays.shape == (50, 4, 3) and cones.valid.shape == (50,)
    for i in range(50):
        one = piece_wrench_cones(ctrl[i:i + 1], 0.2)
        assert one.valid[0] == cones.valid[i]
        np.testing.assert_array_equal(one.rays[0], cones.rays[i])
    assert piece_wrench_cones(np.zeros((0, 4, 2)), 0.1).rays.shape == (0, 4, 3)


def test_point_wrenches():
    r = np.array([[1.0, 2.0], [-0.5, 0.0]])
    n = np.array([[0.0, 2.0], [1.0, 0.0]])
    w = point_wrenches(r, n, 0.0)
    assert w.shape == (2, 2, 3)
    np.testing.assert_array_equal(w[:, 0], w[:, 1])
    np.testing.assert_allclose(w[0, 0], [0.0, 1.0, 1.0])
    np.testing.assert_allclose(w[1, 0], [1.0, 0.0, 0.0])
    w = point_wrenches(r, n, 0.5)
    phi = math.atan(0.5)
    np.testing.assert_allclose(w[0, 0, :2], rotate(-phi, [0.0, 1.0]))
    np.testing.assert_allclose(w[0, 1, :2], rotate(phi, [0.0, 1.0]))
    np.testing.assert_allclose(w[..., 2], cross2(r[:, None, :], w[..., :2]))


@pytest.mark.parametrize('ctrl, mu, field', [
    (np.zeros((2, 4)), 0.1, 'ctrl'),
    (np.full((1, 2, 2), np.nan), 0.1, 'ctrl'),
    (np.zeros((1, 2, 2)), -0.1, 'pusher.friction'),
    (np.zeros((1, 2, 2)), np.inf, 'pusher.friction'),
])
def test_invalid_inputs(ctrl, mu, field):
    with pytest.raises(InvalidInputError) as err:
        piece_wrench_cones(ctrl, mu)
    assert err.value.field == field
