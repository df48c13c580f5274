"""H- and V-representations of the small polyhedra of impulse space."""

from hypothesis import given, settings
from hypothesis import strategies as st
import numpy as np
import pytest
from scipy.optimize import linprog
from seating_planner.errors import DegenerateFixtureError
from seating_planner.polyhedra import cone_facets, ImpulseSet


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
        margin = np.min(normals @ x)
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
    # S contains lines along p_z: not pointed, no vertex, but not empty.
    box = ImpulseSet.from_h(np.array([[1.0, 0, 0], [0, 1.0, 0], [-1.0, 0, 0]]),
                            np.array([1.0, 0.0, -3.0]))
    assert not box.empty and len(box.vertices) == 0 and box.apex is None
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
