"""H- and V-representations of the small polyhedra of impulse space."""

from hypothesis import given, settings
from hypothesis import strategies as st
import numpy as np
import pytest
from scipy.optimize import linprog
from seating_planner.errors import DegenerateFixtureError
from seating_planner.sets.polyhedra import cone_facets, ImpulseSet


def _random_cone(seed: int, count: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    gens = axis + 0.6 * rng.normal(size=(count, 3))
    return gens


@pytest.mark.slow
@settings(derandomize=True, max_examples=80, deadline=None)
@given(seed=st.integers(0, 10**6), count=st.integers(3, 6))
def test_cone_facets_agree_with_lp_membership(seed, count):
    gens = _random_cone(seed, count)
    try:
        normals = cone_facets(gens)
    except DegenerateFixtureError:
        return
    rng = np.random.default_rng(seed + 1)
    for x in rng.normal(size=(20, 3)):
        inside_h = bool(np.all(normals @ x >= -1e-9))
        # x in cone(G) <=> G^T w = x, w >= 0 feasible.
        lp = linprog(np.zeros(count), A_eq=gens.T, b_eq=x, bounds=[(0, None)] * count,
                     method='highs')
        margin = np.min(normals @ x, initial=np.inf)    # +inf: the whole space
        if abs(margin) > 1e-6:
            assert inside_h == (lp.status == 0)


@settings(derandomize=True, max_examples=60, deadline=None)
@given(seed=st.integers(0, 10**6))
def test_intersection_is_the_conjunction_and_vertices_are_tight(seed):
    rng = np.random.default_rng(seed)
    a = ImpulseSet.translated_cone(rng.normal(size=3), _random_cone(seed, 3))
    b = ImpulseSet.translated_cone(np.zeros(3), _random_cone(seed + 7, 3))
    both = a.intersect(b)
    points = rng.normal(scale=3.0, size=(400, 3))
    expected = a.contains(points) & b.contains(points)
    if both.empty:
        assert not expected.any()
        return
    got = both.contains(points)
    margins = np.minimum(a.margin(points), b.margin(points))
    clear = np.abs(margins) > 1e-7
    assert np.array_equal(got[clear], expected[clear])
    for v in both.vertices:
        assert a.contains(v, tol=1e-8) and b.contains(v, tol=1e-8)
        assert np.sum(np.abs(both.A @ v - both.b) <= 1e-7) >= 3
    for r in both.generators:
        assert np.all(both.A @ r >= -1e-9)


def test_ray_intervals_known_answers():
    # S = {p : p_x >= 1, p_y >= 0, p_x <= 3}: along (1, 0, 0) t in [1, 3]; along (1, 1, 0)
    # t in [1, 3]; along (0, 1, 0) empty; with the upper bound removed a half line.
    # S contains lines along p_z: not pointed, no vertex, but not empty; its V-representation
    # is the slab's section at p_z = 0 (two points) with the rays (0, 1, 0) and +-(0, 0, 1).
    box = ImpulseSet.from_h(np.array([[1.0, 0, 0], [0, 1.0, 0], [-1.0, 0, 0]]),
                            np.array([1.0, 0.0, -3.0]))
    assert not box.empty and not box.pointed and not box.whole_space
    np.testing.assert_allclose(box.vertices, [[1.0, 0, 0], [3.0, 0, 0]], atol=1e-12)
    np.testing.assert_allclose(np.abs(box.generators), [[0, 1.0, 0], [0, 0, 1.0], [0, 0, 1.0]],
                               atol=1e-12)
    assert sorted(box.generators[:, 2].round(12)) == [-1.0, 0.0, 1.0]
    t_min, t_max = box.ray_intervals(np.array([[1.0, 0, 0], [1.0, 1.0, 0], [0, 1.0, 0]]))
    np.testing.assert_allclose(t_min[:2], [1.0, 1.0])
    np.testing.assert_allclose(t_max[:2], [3.0, 3.0])
    assert t_min[2] > t_max[2]
    half = ImpulseSet.from_h(np.array([[1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0]]),
                             np.array([1.0, 0.0, 0.0]))
    t_min, t_max = half.ray_intervals(np.array([1.0, 0.5, 0.5]))
    assert t_min == pytest.approx(1.0) and np.isinf(t_max)


def test_redundant_and_duplicate_rows_are_removed():
    a_mat = np.array([[1.0, 0, 0], [2.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0], [1.0, 1.0, 0]])
    b_vec = np.array([0.0, 0.0, 0.0, 0.0, -1.0])
    s = ImpulseSet.from_h(a_mat, b_vec)
    assert len(s.A) == 3
    np.testing.assert_allclose(s.vertices, [[0.0, 0.0, 0.0]])
    assert len(s.generators) == 3


def test_flat_cone_is_degenerate():
    with pytest.raises(DegenerateFixtureError, match='not full-dimensional'):
        cone_facets(np.array([[1.0, 0, 0], [0, 1.0, 0], [1.0, 1.0, 0]]))


def _in_v_rep(points: np.ndarray, vertices: np.ndarray, rays: np.ndarray) -> np.ndarray:
    """LP membership in conv(vertices) + cone(rays), for each point (independent of A, b)."""
    nv, nr = len(vertices), len(rays)
    a_eq = np.vstack([np.hstack([vertices.T, rays.T.reshape(3, nr)]),
                      np.concatenate([np.ones(nv), np.zeros(nr)])[None, :]])
    out = []
    for x in points:
        res = linprog(np.zeros(nv + nr), A_eq=a_eq, b_eq=np.append(x, 1.0),
                      bounds=[(0, None)] * (nv + nr), method='highs')
        out.append(res.status == 0)
    return np.array(out)


# The unusual cones: (generators, number of facets, pointed).
UNUSUAL_CONES = {
    'whole space (6 edges positively spanning)': (
        [[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], 0, False),
    'whole space (4 generators, a simplex around 0)': (
        [[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]], 0, False),
    'half-space z >= 0': (
        [[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0.3, 0.2, 1]], 1, False),
    'wedge x >= 0, y >= 0 containing the z axis': (
        [[1, 0, 0], [0, 1, 0], [0, 0, 1], [0, 0, -1]], 2, False),
    'pointed, 5 generators (one redundant)': (
        [[1, 0, 1], [0, 1, 1], [-1, 0, 1], [0, -1, 1], [0.1, 0.1, 1]], 4, True),
}


@pytest.mark.parametrize('name', sorted(UNUSUAL_CONES))
def test_unusual_cones_are_represented_exactly(name):
    gens, facets, pointed = UNUSUAL_CONES[name]
    gens = np.array(gens, dtype=float)
    apex = np.array([0.3, -0.2, 0.5])
    s = ImpulseSet.translated_cone(apex, gens)
    assert len(s.A) == facets and s.pointed == pointed and s.whole_space == (facets == 0)
    np.testing.assert_array_equal(s.apex, apex)
    rng = np.random.default_rng(3)
    points = apex + rng.normal(size=(60, 3))
    expected = _in_v_rep(points, apex[None, :], gens)
    margin = s.margin(points)
    clear = np.abs(margin) > 1e-6
    assert np.array_equal(s.contains(points)[clear], expected[clear])
    # Ray intervals: the whole space meets every ray from t = 0 on, without bound.
    t_min, t_max = s.ray_intervals(rng.normal(size=(10, 3)))
    if facets == 0:
        assert np.all(t_min == 0.0) and np.all(np.isinf(t_max))
    # The same set from its inequalities: same membership, and a V-representation whose
    # LP membership (no use of A, b) agrees with the inequalities.
    again = ImpulseSet.from_h(s.A, s.b)
    assert not again.empty and again.pointed == pointed and len(again.A) == facets
    assert np.array_equal(again.contains(points)[clear], expected[clear])
    assert np.array_equal(_in_v_rep(points[clear], again.vertices, again.generators),
                          expected[clear])


@settings(derandomize=True, max_examples=60, deadline=None)
@given(seed=st.integers(0, 10**6), rank=st.integers(0, 3), rows=st.integers(1, 5))
def test_from_h_with_lines_inside_agrees_with_its_v_representation(seed, rank, rows):
    # Random H-representations whose rows span `rank` dimensions (0: the whole space):
    # sets with a line, slabs, wedges, half-spaces, empty ones.
    rng = np.random.default_rng(seed)
    basis = np.linalg.qr(rng.normal(size=(3, 3)))[0][:, :rank]
    a_mat = rng.normal(size=(rows, rank)) @ basis.T if rank else np.zeros((0, 3))
    b_vec = rng.normal(size=len(a_mat))
    s = ImpulseSet.from_h(a_mat, b_vec)
    points = rng.normal(scale=2.0, size=(40, 3))
    raw = np.min(a_mat @ points.T - b_vec[:, None], axis=0, initial=np.inf)
    norms = np.linalg.norm(a_mat, axis=1)
    dist = np.min((a_mat @ points.T - b_vec[:, None]) / norms[:, None], axis=0,
                  initial=np.inf) if len(a_mat) else raw
    clear = np.abs(dist) > 1e-6
    expected = raw >= 0
    feasible = linprog(np.zeros(3), A_ub=-a_mat.reshape(-1, 3), b_ub=-b_vec,
                       bounds=[(None, None)] * 3, method='highs').status == 0
    assert s.empty == (not feasible)
    if s.empty:
        return
    assert s.pointed == (np.linalg.matrix_rank(a_mat) == 3)
    assert np.array_equal(s.contains(points)[clear], expected[clear])
    assert np.array_equal(_in_v_rep(points[clear], s.vertices, s.generators), expected[clear])
