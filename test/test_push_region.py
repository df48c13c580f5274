"""The recursive pushing-region search (§5) against dense point sampling and an LP oracle."""

import functools
import math

from hypothesis import assume, given, HealthCheck, settings
from hypothesis import strategies as st
import numpy as np
from problems import egg_fixel_problem, example2_fixel_problem, l_bracket_fixel_problem
import pytest
from scipy.optimize import linprog
from seating_planner.errors import DegenerateFixtureError, GeometryError, InvalidInputError
from seating_planner.pushing.push_region import (
    ArcLengthTable, compute_push_region, point_passes, sample_push_region, search,
    separated_from_cone, STATUSES, target_cone)
from seating_planner.sets.polyhedra import ImpulseSet
from seating_planner.sets.seating_set import compute_seating_set

SCENARIOS = {
    'rectangle': example2_fixel_problem,
    'egg': egg_fixel_problem,
    'l_bracket': l_bracket_fixel_problem,
}
RESOLUTION = 0.01
DETERMINISTIC = settings(derandomize=True, deadline=None, max_examples=12,
                         suppress_health_check=[HealthCheck.filter_too_much,
                                                HealthCheck.too_slow])


@functools.lru_cache(maxsize=None)
def scenario(name):
    """Return the problem and its seating-set result at the scenario's default pose."""
    problem = SCENARIOS[name]()
    return problem, compute_seating_set(problem)


def targets(result):
    return {'seating': result.seating_set, 'stable': result.stable_seating_set}


def check_against_samples(region, sampled):
    """Return the sampled points that contradict a reported in or out piece."""
    status = region.status_at(sampled.segments, sampled.taus)
    false_in = (status == STATUSES.index('in')) & ~sampled.passes
    false_out = (status == STATUSES.index('out')) & sampled.passes
    return int(np.count_nonzero(false_in)), int(np.count_nonzero(false_out))


def check_cover(region, boundary):
    pieces = region.pieces
    assert pieces, 'no pieces'
    assert all(p.status in STATUSES for p in pieces)
    for seg in range(boundary.n_segments):
        own = [p for p in pieces if p.segment == seg]
        assert own, f'segment {seg} is not covered'
        assert own[0].tau0 == 0.0 and own[-1].tau1 == 1.0
        for a, b in zip(own[:-1], own[1:]):
            assert a.tau1 == b.tau0, 'gap or overlap'
            assert a.status != b.status, 'adjacent pieces of one status were not merged'
        assert all(p.tau0 < p.tau1 for p in own)
    keys = [(p.segment, p.tau0) for p in pieces]
    assert keys == sorted(keys)
    total = region.in_length + region.out_length + region.partial_length
    assert total == pytest.approx(boundary.perimeter, rel=1e-9)
    assert sum(p.arc_length for p in pieces) == pytest.approx(boundary.perimeter, rel=1e-9)


# ----------------------------------------------------------------------------------------------
# Certification against dense sampling
# ----------------------------------------------------------------------------------------------

@pytest.mark.parametrize('name', sorted(SCENARIOS))
@pytest.mark.parametrize('which', ['seating', 'stable'])
@pytest.mark.parametrize('mu', [0.0, 0.1, 0.3])
def test_certified_by_dense_sampling(name, which, mu):
    problem, result = scenario(name)
    boundary, pose = problem.part.boundary, problem.part.pose
    target = targets(result)[which]
    region = compute_push_region(boundary, pose, target, mu, RESOLUTION)
    check_cover(region, boundary)
    sampled = sample_push_region(boundary, pose, target, mu, RESOLUTION / 10)
    assert check_against_samples(region, sampled) == (0, 0)
    # Not vacuous: both statuses are present where the sampled truth has both.
    if sampled.passes.any():
        assert region.in_length > 0
    assert region.out_length > 0


def test_scenarios_have_a_push_region():
    for name in SCENARIOS:
        problem, result = scenario(name)
        assert min(c.gap for c in problem.contacts) > 0
        sampled = sample_push_region(problem.part.boundary, problem.part.pose,
                                     result.seating_set, 0.0, RESOLUTION)
        assert sampled.passing_length > 0.1, name


@st.composite
def random_cases(draw):
    name = draw(st.sampled_from(sorted(SCENARIOS)))
    pose = (draw(st.floats(0.005, 0.08)), draw(st.floats(0.01, 0.12)),
            draw(st.floats(-0.06, 0.08)))
    fixel_mu = draw(st.floats(0.0, 0.3))
    pusher_mu = draw(st.floats(0.0, 0.3))
    stable = draw(st.booleans())
    try:
        problem = SCENARIOS[name](pose=pose, friction=fixel_mu)
        result = compute_seating_set(problem)
    except (GeometryError, DegenerateFixtureError):
        assume(False)
    assume(min(c.gap for c in problem.contacts) > 1e-3)
    target = result.stable_seating_set if stable else result.seating_set
    return problem, target, pusher_mu


@DETERMINISTIC
@given(random_cases())
def test_certified_random_poses_and_frictions(case):
    problem, target, mu = case
    boundary, pose = problem.part.boundary, problem.part.pose
    region = compute_push_region(boundary, pose, target, mu, RESOLUTION)
    check_cover(region, boundary)
    sampled = sample_push_region(boundary, pose, target, mu, RESOLUTION / 10)
    assert check_against_samples(region, sampled) == (0, 0)


@pytest.mark.parametrize('name', sorted(SCENARIOS))
@pytest.mark.parametrize('which', ['seating', 'stable'])
@pytest.mark.parametrize('mu', [0.0, 0.1])
def test_coverage_of_the_sampled_truth(name, which, mu):
    problem, result = scenario(name)
    boundary, pose = problem.part.boundary, problem.part.pose
    target = targets(result)[which]
    region = compute_push_region(boundary, pose, target, mu, RESOLUTION)
    truth = sample_push_region(boundary, pose, target, mu, RESOLUTION / 10).passing_length
    assert region.in_length >= 0.9 * truth
    in_pieces = sum(p.status == 'in' for p in region.pieces)
    assert region.in_length <= truth + 2 * in_pieces * RESOLUTION / 10


def test_a_mistaken_classifier_is_caught():
    """The certification check fails for a region whose statuses are swapped."""
    problem, result = scenario('egg')
    boundary, pose = problem.part.boundary, problem.part.pose
    region = compute_push_region(boundary, pose, result.seating_set, 0.0, RESOLUTION)
    sampled = sample_push_region(boundary, pose, result.seating_set, 0.0, RESOLUTION / 10)
    swapped = sampled.__class__(**{**sampled.__dict__, 'passes': ~sampled.passes})
    bad_in, bad_out = check_against_samples(region, swapped)
    assert bad_in > 0 and bad_out > 0


# ----------------------------------------------------------------------------------------------
# Monotonicity, special targets, counts
# ----------------------------------------------------------------------------------------------

@pytest.mark.parametrize('name', sorted(SCENARIOS))
def test_in_length_shrinks_with_pusher_friction(name):
    problem, result = scenario(name)
    boundary, pose = problem.part.boundary, problem.part.pose
    lengths = [compute_push_region(boundary, pose, result.seating_set, mu, RESOLUTION).in_length
               for mu in np.arange(11) * 0.05]
    assert lengths[0] > 0
    assert all(b <= a + 1e-12 for a, b in zip(lengths[:-1], lengths[1:])), lengths
    assert lengths[-1] < lengths[0]


@pytest.mark.parametrize('name', sorted(SCENARIOS))
def test_stable_region_lies_in_the_seating_region(name):
    problem, result = scenario(name)
    boundary, pose = problem.part.boundary, problem.part.pose
    full = compute_push_region(boundary, pose, result.seating_set, 0.0, RESOLUTION)
    stable = compute_push_region(boundary, pose, result.stable_seating_set, 0.0, RESOLUTION)
    assert stable.in_length <= full.in_length + 1e-12
    seg = np.repeat(np.arange(boundary.n_segments), 200)
    tau = np.tile((np.arange(200) + 0.5) / 200, boundary.n_segments)
    in_stable = stable.status_at(seg, tau) == STATUSES.index('in')
    assert not np.any(in_stable & (full.status_at(seg, tau) == STATUSES.index('out')))


def test_empty_target_is_all_out():
    problem, _ = scenario('egg')
    empty = ImpulseSet.from_h(np.array([[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]]),
                              np.array([1.0, 1.0]))
    assert empty.empty
    region = compute_push_region(problem.part.boundary, problem.part.pose, empty, 0.1,
                                 RESOLUTION)
    assert region.in_length == 0 and region.partial_length == 0
    assert {p.status for p in region.pieces} == {'out'}
    assert len(region.pieces) == problem.part.boundary.n_segments
    assert not point_passes(problem.part.boundary, problem.part.pose, empty, 0.0,
                            [0, 1], [0.5, 0.5]).any()


def test_target_around_the_origin_is_all_in():
    """When the origin is inside S, cone(S) is the whole space: nothing is out."""
    problem, _ = scenario('l_bracket')
    around = ImpulseSet.translated_cone(-np.ones(3), np.eye(3))
    assert around.contains(np.zeros(3))
    region = compute_push_region(problem.part.boundary, problem.part.pose, around, 0.2,
                                 RESOLUTION)
    assert {p.status for p in region.pieces} == {'in'}


def test_pushes_meeting_the_set_only_at_infinity_are_out():
    """
    Frictionless fixels, axis-aligned: edge pushes lie in a facet plane of cone(S).

    With the L-bracket at theta = 0 the wrench of a push on an edge parallel
    to a fixel normal has a zero component along that facet normal (whose
    b_k > 0), so its rays reach S only at infinity; the blocking-facet
    certificate classifies those edges out instead of partial.
    """
    problem = l_bracket_fixel_problem(pose=(0.01, 0.02, 0.0), friction=0.0)
    result = compute_seating_set(problem)
    boundary, pose = problem.part.boundary, problem.part.pose
    region = compute_push_region(boundary, pose, result.seating_set, 0.0, RESOLUTION)
    assert region.partial_length <= RESOLUTION
    assert target_cone(result.seating_set).blocking.shape[0] >= 1
    sampled = sample_push_region(boundary, pose, result.seating_set, 0.0, RESOLUTION / 10)
    assert check_against_samples(region, sampled) == (0, 0)


def test_fewer_cone_tests_than_samples():
    """The benchmark's figure of merit, checked on counts (deterministic, not timed)."""
    problem, result = scenario('egg')
    boundary, pose = problem.part.boundary, problem.part.pose
    resolution = 0.001 * boundary.perimeter
    region = compute_push_region(boundary, pose, result.seating_set, 0.0, resolution)
    sampled = sample_push_region(boundary, pose, result.seating_set, 0.0, resolution)
    assert 5 * region.cone_tests <= sampled.tests
    assert region.levels >= 2


def test_max_pieces_bounds_the_work():
    problem, result = scenario('egg')
    boundary, pose = problem.part.boundary, problem.part.pose
    region = compute_push_region(boundary, pose, result.seating_set, 0.1, 1e-6, max_pieces=64)
    check_cover(region, boundary)
    assert region.cone_tests <= 64 * region.levels
    assert region.partial_length > 0


def test_invalid_inputs():
    problem, result = scenario('rectangle')
    boundary, pose = problem.part.boundary, problem.part.pose
    with pytest.raises(InvalidInputError):
        compute_push_region(boundary, pose, result.seating_set, 0.0, 0.0)
    with pytest.raises(InvalidInputError):
        compute_push_region(boundary, pose, result.seating_set, -0.1, RESOLUTION)
    flat = ImpulseSet.translated_cone(np.zeros(2), np.eye(2))
    with pytest.raises(InvalidInputError):
        compute_push_region(boundary, pose, flat, 0.0, RESOLUTION)


def test_arc_length_table_round_trip():
    problem, _ = scenario('egg')
    boundary = problem.part.boundary
    table = ArcLengthTable.build(boundary)
    assert table.perimeter == pytest.approx(boundary.perimeter, rel=1e-10)
    seg = np.repeat(np.arange(boundary.n_segments), 7)
    tau = np.tile(np.linspace(0.05, 0.95, 7), boundary.n_segments)
    exact = np.array([boundary.arc_length(int(s), 0.0, float(t)) for s, t in zip(seg, tau)])
    np.testing.assert_allclose(table.within(seg, tau), exact, rtol=1e-9, atol=1e-12)
    back = table.locate(seg, np.zeros_like(tau), np.ones_like(tau), exact)
    np.testing.assert_allclose(back, tau, atol=1e-9)


# ----------------------------------------------------------------------------------------------
# The cone tests themselves
# ----------------------------------------------------------------------------------------------

def _unit_vectors(draw, count):
    vecs = np.array([[draw(st.floats(-1.0, 1.0)) for _ in range(3)] for _ in range(count)])
    norms = np.linalg.norm(vecs, axis=1)
    assume(np.all(norms > 0.2))
    return vecs / norms[:, None]


@st.composite
def cone_pairs(draw):
    """Draw a 4-ray cone C and a 3- or 4-ray cone K, their axes at a random angle."""
    count = draw(st.sampled_from([3, 4]))
    k_axis = _unit_vectors(draw, 1)[0]
    gens = k_axis + draw(st.floats(0.2, 0.9)) * _unit_vectors(draw, count)
    gens /= np.linalg.norm(gens, axis=1)[:, None]
    assume(abs(np.linalg.det(gens[:3])) > 1e-2)
    offset = _unit_vectors(draw, 1)[0]
    axis = k_axis + draw(st.floats(0.0, 3.0)) * offset
    assume(np.linalg.norm(axis) > 0.1)
    axis /= np.linalg.norm(axis)
    rays = axis + draw(st.floats(0.05, 0.8)) * _unit_vectors(draw, 4)
    assume(np.all(np.linalg.norm(rays, axis=1) > 0.05))
    return rays, gens


def _lp_margin(rays, gens):
    """Largest e with h.c_i <= -e |c_i|, h.s_j >= 0, |h|_inf <= 1 (linprog)."""
    cu = rays / np.linalg.norm(rays, axis=1)[:, None]
    a_ub = np.vstack([np.hstack([cu, np.ones((4, 1))]), np.hstack([-gens, np.zeros((len(gens),
                                                                                    1))])])
    b_ub = np.zeros(len(a_ub))
    res = linprog(c=[0, 0, 0, -1], A_ub=a_ub, b_ub=b_ub,
                  bounds=[(-1, 1)] * 3 + [(None, 1)], method='highs')
    assert res.status == 0
    return -res.fun


@pytest.mark.slow
@settings(derandomize=True, deadline=None, max_examples=300,
          suppress_health_check=[HealthCheck.filter_too_much])
@given(cone_pairs())
def test_separation_matches_lp(pair):
    """Separated exactly when a linear program finds a separating plane with a clear margin."""
    rays, gens = pair
    facets = target_cone(ImpulseSet.translated_cone(np.zeros(3), gens)).facets
    found = bool(separated_from_cone(rays[None], gens, facets)[0])
    margin = _lp_margin(rays, gens)
    if found:
        assert margin > 0
    if margin > 1e-6:
        assert found
    if margin <= 0:
        assert not found


def _single_candidate_separates(rays, gens, facets):
    """Run the separating-axis test one candidate at a time (what the sum improves on)."""
    cu = rays / np.linalg.norm(rays, axis=1)[:, None]
    cands = [np.cross(cu[i], cu[j]) for i in range(4) for j in range(i + 1, 4)]
    cands += [np.cross(c, s) for c in cu for s in gens] + list(facets)
    for h in cands:
        if np.linalg.norm(h) < 1e-12:
            continue
        for sign in (1.0, -1.0):
            unit = sign * h / np.linalg.norm(h)
            if np.all(cu @ unit < -1e-7) and np.all(gens @ unit >= -1e-12):
                return True
    return False


def test_separation_needs_the_sum_of_candidates():
    """A clearly separated pair that no single separating-axis candidate separates strictly."""
    rays = np.array([[-0.62, -0.39, 0.74], [-0.43, 0.3, 0.73], [-0.64, -0.52, 0.64],
                     [0.12, 0.06, 0.48]])
    gens = np.array([[0.86, 0.38, 0.34], [0.24, 0.11, -0.97], [-0.1, 0.14, -0.99]])
    gens /= np.linalg.norm(gens, axis=1)[:, None]
    facets = target_cone(ImpulseSet.translated_cone(np.zeros(3), gens)).facets
    assert _lp_margin(rays, gens) > 0.5
    assert not _single_candidate_separates(rays, gens, facets)
    assert separated_from_cone(rays[None], gens, facets)[0]
    # Flipping C into K: never separated.
    inside = gens[[0, 1, 2, 0]] + 0.1 * gens[[1, 2, 0, 2]]
    assert not separated_from_cone(inside[None], gens, facets)[0]


def _summed_candidates_separate(rays, gens, facets, margin=1e-7):
    """Run the separating-plane test of one cone plainly, a loop over the candidates."""
    cu = rays / np.linalg.norm(rays, axis=1)[:, None]
    cands = [np.cross(cu[i], cu[j]) for i in range(4) for j in range(i + 1, 4)]
    cands += [np.cross(c, s) for c in cu for s in gens] + list(facets)
    h = np.zeros(3)
    for cand in cands:
        norm = np.linalg.norm(cand)
        if norm <= 1e-12:
            continue
        unit = cand / norm
        feasible = np.all(cu @ unit <= 1e-12) and np.all(gens @ unit >= -1e-12)
        flipped = np.all(cu @ unit >= -1e-12) and np.all(gens @ unit <= 1e-12)
        h += (float(feasible) - float(flipped)) * unit
    size = np.linalg.norm(h)
    return bool(size > 1e-12 and np.all(cu @ h / size < -margin)
                and np.all(gens @ h / size >= -1e-9))


@pytest.mark.parametrize('seed', range(3))
def test_separation_of_a_batch_is_the_plain_test_of_each_cone(seed):
    """Batches of any size (one cone too) give the one-cone-at-a-time loop's answers."""
    rng = np.random.default_rng(seed)
    gens = rng.normal(size=(3 + seed, 3))
    gens /= np.linalg.norm(gens, axis=1)[:, None]
    facets = target_cone(ImpulseSet.translated_cone(np.zeros(3), gens)).facets
    rays = rng.normal(size=(200, 4, 3))
    rays[::3] = rays[::3, :1] + 0.2 * rays[::3]          # narrow cones: more of them separated
    plain = np.array([_summed_candidates_separate(r, gens, facets) for r in rays])
    assert 10 < np.count_nonzero(plain) < len(rays) - 10
    assert np.array_equal(separated_from_cone(rays, gens, facets), plain)
    for size in (1, 2, 7):
        assert np.array_equal(separated_from_cone(rays[:size], gens, facets), plain[:size])


@pytest.mark.parametrize('seed', range(5))
def test_touching_cones_are_not_separated(seed):
    """C shares one ray with K: a weak separating plane exists, a strict one does not."""
    gens = np.eye(3)
    rays = np.array([[1.0, 0.0, 0.0], [1.0, -1.0, 0.0], [1.0, 0.0, -1.0], [1.0, -1.0, -1.0]])
    rot = np.linalg.qr(np.random.default_rng(seed).normal(size=(3, 3)))[0]
    gens, rays = gens @ rot.T, rays @ rot.T
    facets = target_cone(ImpulseSet.translated_cone(np.zeros(3), gens)).facets
    assert not separated_from_cone(rays[None], gens, facets)[0]
    # Moved off the shared ray by a small angle, C is separated.
    away = rays.copy()
    away[0] = (np.array([1.0, -0.01, -0.01]) @ rot.T)
    assert separated_from_cone(away[None], gens, facets)[0]


@settings(derandomize=True, deadline=None, max_examples=60)
@given(st.lists(st.floats(0.0, 1.0), min_size=4, max_size=4), st.integers(0, 2))
def test_in_piece_rays_meet_the_set(weights, name_index):
    """
    Every nonnegative combination of the four rays of an in piece meets S (convexity).

    The in pieces are unions of dyadic leaves; the dyadic sub-pieces of width
    2^-12 inside them descend from in leaves, and their cones lie in the
    leaves' cones (the control points and directions of a sub-piece lie in
    those of the piece).
    """
    name = sorted(SCENARIOS)[name_index]
    problem, result = scenario(name)
    boundary, pose = problem.part.boundary, problem.part.pose
    target = result.seating_set
    region = compute_push_region(boundary, pose, target, 0.0, RESOLUTION)
    assert region.levels < 12
    from seating_planner.geometry import bezier_restrict, pose_matrix
    from seating_planner.sets.wrench_bounds import piece_wrench_cones
    rot, _ = pose_matrix(pose)
    assume(sum(weights) > 1e-3)
    width = 2.0 ** -12
    seg, t0 = [], []
    for piece in region.pieces:
        if piece.status == 'in':
            starts = np.arange(piece.tau0, piece.tau1, width)
            seg.append(np.full(len(starts), piece.segment))
            t0.append(starts)
    seg, t0 = np.concatenate(seg), np.concatenate(t0)
    ctrl = bezier_restrict(boundary.bezier()[seg], t0, t0 + width) @ rot.T
    cones = piece_wrench_cones(ctrl, 0.0)
    assert cones.valid.all()
    t_min, t_max = target.ray_intervals(cones.rays)
    assert np.all(t_min <= t_max)
    lo, hi = target.ray_intervals(np.asarray(weights) @ cones.rays)
    assert np.all(lo <= hi)


def test_point_passes_is_the_two_edge_test():
    problem, result = scenario('egg')
    boundary, pose = problem.part.boundary, problem.part.pose
    target = result.seating_set
    seg = np.repeat(np.arange(boundary.n_segments), 50)
    tau = np.tile((np.arange(50) + 0.5) / 50, boundary.n_segments)
    frictionless = point_passes(boundary, pose, target, 0.0, seg, tau)
    frictional = point_passes(boundary, pose, target, 0.2, seg, tau)
    assert frictionless.any() and not frictionless.all()
    assert not np.any(frictional & ~frictionless)
    # Directions strictly inside the friction cone pass when both edges do.
    from seating_planner.geometry import pose_matrix
    rot, _ = pose_matrix(pose)
    idx = np.flatnonzero(frictional)
    r = boundary.evaluate(seg[idx], tau[idx]) @ rot.T
    n = boundary.inward_normal(seg[idx], tau[idx]) @ rot.T
    for angle in np.linspace(-math.atan(0.2), math.atan(0.2), 7):
        c, s = math.cos(angle), math.sin(angle)
        d = np.stack([c * n[:, 0] - s * n[:, 1], s * n[:, 0] + c * n[:, 1]], axis=1)
        w = np.concatenate([d, (r[:, 0] * d[:, 1] - r[:, 1] * d[:, 0])[:, None]], axis=1)
        lo, hi = target.ray_intervals(w)
        assert np.all(lo <= hi)


def edge_margins_by_lp(boundary, pose, target, mu, seg, tau):
    r"""
    Return the LP margins ``(k, 2)`` of each point's two friction edges.

    For the clockwise and the counter-clockwise edge w of each point,
    :math:`\max_{0 \le t \le T} \min_k (t A_k w - b_k)` by linprog (> 0: the edge's ray
    meets S with room to spare, < 0: it misses S).  Built from the boundary and the
    inequalities of S alone, not from the wrench or cone code of the package.
    """
    from seating_planner.geometry import pose_matrix
    rot, _ = pose_matrix(pose)
    r = boundary.evaluate(seg, tau) @ rot.T
    n = boundary.inward_normal(seg, tau) @ rot.T
    a_mat, b_vec = np.asarray(target.A, float), np.asarray(target.b, float)
    big = 1e3 * (1.0 + np.max(np.abs(b_vec)))
    margins = np.empty((len(seg), 2))
    for j, angle in enumerate((-math.atan(mu), math.atan(mu))):
        c, s = math.cos(angle), math.sin(angle)
        d = np.stack([c * n[:, 0] - s * n[:, 1], s * n[:, 0] + c * n[:, 1]], axis=1)
        w = np.concatenate([d, (r[:, 0] * d[:, 1] - r[:, 1] * d[:, 0])[:, None]], axis=1)
        for i, aw in enumerate(w @ a_mat.T):
            # Variables (t, e): maximise e subject to e - t A_k w <= -b_k, 0 <= t <= big.
            res = linprog(c=[0.0, -1.0], A_ub=np.stack([-aw, np.ones(len(aw))], axis=1),
                          b_ub=-b_vec, bounds=[(0.0, big), (None, None)], method='highs')
            assert res.status == 0
            margins[i, j] = -res.fun
    return margins


@pytest.mark.parametrize('name', sorted(SCENARIOS))
@pytest.mark.parametrize('mu', [0.1, 0.3])
def test_points_passing_for_one_friction_edge_only_are_certified_out(name, mu):
    """
    Check the edge-family certificate against an LP per friction edge.

    A point whose one friction edge meets S and the other does not fails the point
    test, and the search reports it *out* (not *partial*).  No point of the grid may
    contradict a certified piece.
    """
    problem, result = scenario(name)
    boundary, pose = problem.part.boundary, problem.part.pose
    target = result.seating_set
    region = compute_push_region(boundary, pose, target, mu, RESOLUTION)
    seg = np.repeat(np.arange(boundary.n_segments), 100)
    tau = np.tile((np.arange(100) + 0.5) / 100, boundary.n_segments)
    margin = edge_margins_by_lp(boundary, pose, target, mu, seg, tau)
    clear = np.all(np.abs(margin) > 1e-6, axis=1)           # not borderline for the LP
    passes = np.all(margin > 0, axis=1)
    mixed = clear & np.any(margin > 0, axis=1) & ~passes
    status = region.status_at(seg, tau)
    assert not np.any(clear & passes & (status == STATUSES.index('out')))
    assert not np.any(clear & ~passes & (status == STATUSES.index('in')))
    assert np.count_nonzero(mixed) >= 10                  # there are such points
    # They are out, except within the resolution of where a region ends.
    partial = status[mixed] == STATUSES.index('partial')
    assert np.count_nonzero(partial) <= 0.1 * np.count_nonzero(mixed)


def test_rays_meet_is_ray_intervals_to_the_last_bit():
    from seating_planner.pushing.push_region.cones import _rays_meet
    rng = np.random.default_rng(3)
    sets = [t for name in SCENARIOS for t in targets(scenario(name)[1]).values()]
    sets += [ImpulseSet.translated_cone(np.array(apex, float), np.array(gens, float))
             for gens, apex in UNUSUAL_TARGETS.values()]
    for target in sets:
        a_mat = np.asarray(target.A, float)
        g = rng.normal(size=(3000, 3)) * rng.uniform(1e-6, 1e3, size=(3000, 1))
        g[::9] = 0.0
        # Rays parallel to a facet, to its tolerance and just beyond it.
        k = rng.integers(0, len(a_mat), 600)
        along = np.cross(a_mat[k], rng.normal(size=(600, 3)))
        g[1::5] = along + a_mat[k] * rng.choice([0.0, 5e-10, 2e-9, -2e-9], (600, 1)) \
            * np.linalg.norm(along, axis=1, keepdims=True)
        t_min, t_max = target.ray_intervals(g)
        meets = _rays_meet(g, target, target_cone(target))
        assert np.array_equal(meets, t_min <= t_max)
        assert meets.any() and not meets.all()


def test_deadline_stops_the_refinement_with_partial_pieces():
    import time
    problem, result = scenario('egg')
    boundary, pose = problem.part.boundary, problem.part.pose
    # A deadline already past: the first level is classified, nothing is split.
    region = compute_push_region(boundary, pose, result.seating_set, 0.1, 1e-6,
                                 deadline=time.perf_counter())
    assert region.budget_reached and region.levels == 1
    check_cover(region, boundary)
    assert region.partial_length > 0
    free = compute_push_region(boundary, pose, result.seating_set, 0.1, 0.05)
    assert not free.budget_reached and free.levels > 1


# ----------------------------------------------------------------------------------------------
# Warm start: re-certifying the previous subdivision equals subdividing from scratch
# ----------------------------------------------------------------------------------------------

def _region_at(name, pose, which, warm=None, mu=0.1, resolution=RESOLUTION):
    problem = SCENARIOS[name](pose=pose)
    target = targets(compute_seating_set(problem))[which]
    part = problem.part
    return compute_push_region(part.boundary, part.pose, target, mu, resolution,
                               warm_start=warm)


def _pose_walk(name, which, mu):
    """Walk 30 small steps (1e-5) then 5 large ones (1e-2); return (steps, warm, changed)."""
    base = np.array(SCENARIOS[name].__defaults__[0], dtype=float)
    rng = np.random.default_rng(3)
    previous = _region_at(name, tuple(base), which, mu=mu)
    assert previous.tree is not None and not previous.warm_started
    steps = [1e-5] * 30 + [1e-2] * 5
    warm_count = changed = 0
    pose = base.copy()
    for step in steps:
        pose = pose + step * rng.standard_normal(3)
        cold = _region_at(name, tuple(pose), which, mu=mu)
        warm = _region_at(name, tuple(pose), which, warm=previous, mu=mu)
        assert warm.pieces == cold.pieces
        assert (warm.cone_tests, warm.levels) == (cold.cone_tests, cold.levels)
        assert warm.in_length == pytest.approx(cold.in_length, rel=1e-12, abs=1e-15)
        if cold.pieces != previous.pieces:
            changed += 1
            assert not warm.warm_started        # a new partition cannot be a reused one
        warm_count += warm.warm_started
        previous = warm
    return len(steps), warm_count, changed


@pytest.mark.parametrize('name', sorted(SCENARIOS))
@pytest.mark.parametrize('which', ['seating', 'stable'])
@pytest.mark.parametrize('mu', [0.0, 0.1, 0.3])
def test_warm_start_equals_cold_subdivision_along_a_pose_walk(name, which, mu):
    steps, warm_count, _ = _pose_walk(name, which, mu)
    assert warm_count >= 20        # most small steps keep every certificate


def test_warm_start_is_refused_where_the_partition_changes():
    steps, warm_count, changed = _pose_walk('rectangle', 'seating', 0.1)
    assert changed >= 1 and warm_count <= steps - changed


def test_a_failed_warm_start_seeds_the_search_and_changes_nothing(monkeypatch):
    """The statuses a failed re-certification found are not classified again."""
    import seating_planner.pushing.push_region.search as search_module
    classified = []
    original = search_module._classify_ahead

    def counting(levels, level, index, *args):
        before = args[-1].known
        before = 0 if before is None else int(np.count_nonzero(before >= 0))
        result = original(levels, level, index, *args)
        classified.append(int(np.count_nonzero(args[-1].known >= 0)) - before)
        return result
    monkeypatch.setattr(search_module, '_classify_ahead', counting)
    base = np.array(SCENARIOS['egg'].__defaults__[0], dtype=float)
    first = _region_at('egg', tuple(base), 'seating')
    for step in ((0.01, -0.005, 0.02), (-0.01, 0.01, -0.02), (0.005, 0.01, 0.03)):
        pose = tuple(base + step)
        classified.clear()
        cold = _region_at('egg', pose, 'seating')
        cold_work = sum(classified)
        classified.clear()
        seeded = _region_at('egg', pose, 'seating', warm=first)
        assert not seeded.warm_started           # the partition changed: searched again
        assert seeded.pieces == cold.pieces
        assert (seeded.cone_tests, seeded.levels) == (cold.cone_tests, cold.levels)
        for name in ('status', 'rows', 'length'):
            assert np.array_equal(getattr(seeded.tree, name), getattr(cold.tree, name))
        assert sum(classified) < cold_work       # the seed spared classifications


def test_a_failed_warm_start_after_the_piece_cache_was_dropped_changes_nothing():
    """
    A tree's rows seed a fresh piece cache whose deep levels are not built yet.

    The memo keeps 8 boundaries: a warm start older than that meets a new cache
    (this raised IndexError before the seed grew the statuses to its rows).
    """
    import seating_planner.pushing.push_region.pieces as pr    # where the piece cache lives
    base = np.array(SCENARIOS['egg'].__defaults__[0], dtype=float)
    first = _region_at('egg', tuple(base), 'seating')
    assert first.levels > 2 and first.tree.rows.max() >= len(first.tree.rows) // 2
    pose = tuple(base + (0.01, -0.005, 0.02))
    cold = _region_at('egg', pose, 'seating')
    pr._piece_levels.cache_clear()
    seeded = _region_at('egg', pose, 'seating', warm=first)
    assert not seeded.warm_started           # the partition changed: searched again
    assert seeded.pieces == cold.pieces
    assert (seeded.cone_tests, seeded.levels) == (cold.cone_tests, cold.levels)


def test_threads_that_miss_the_piece_cache_at_once_share_one():
    import concurrent.futures
    import seating_planner.pushing.push_region.pieces as pr    # where the piece cache lives
    problem, _ = scenario('egg')
    boundary = problem.part.boundary
    for _ in range(20):
        pr._piece_levels.cache_clear()
        with concurrent.futures.ThreadPoolExecutor(max_workers=4) as pool:
            got = list(pool.map(lambda _: pr._piece_levels(boundary, 0.1), range(8)))
        assert all(g is got[0] for g in got)
    pr._piece_levels.cache_clear()


def test_warm_start_needs_the_same_subdivision_parameters():
    pose = (0.1, 0.05, 0.1)
    first = _region_at('rectangle', pose, 'seating')
    again = _region_at('rectangle', pose, 'seating', warm=first)
    assert again.warm_started and again.pieces == first.pieces
    finer = _region_at('rectangle', pose, 'seating', warm=first, resolution=RESOLUTION / 2)
    assert not finer.warm_started
    assert finer.pieces == _region_at('rectangle', pose, 'seating',
                                      resolution=RESOLUTION / 2).pieces
    other_mu = _region_at('rectangle', pose, 'seating', warm=first, mu=0.0)
    assert not other_mu.warm_started


def test_a_subdivision_cut_short_by_max_pieces_is_never_reused():
    problem, result = scenario('egg')
    part = problem.part
    cut = compute_push_region(part.boundary, part.pose, result.seating_set, 0.1, 1e-4,
                              max_pieces=8)
    assert cut.tree is None
    again = compute_push_region(part.boundary, part.pose, result.seating_set, 0.1, 1e-4,
                                max_pieces=8, warm_start=cut)
    assert not again.warm_started


@pytest.mark.parametrize('cap', [1, 16, 64])
def test_piece_cache_levels_equal_pieces_built_during_the_search(cap, monkeypatch):
    import seating_planner.pushing.push_region.pieces as pr    # where the piece cache lives
    problem, result = scenario('egg')
    part = problem.part

    def region():
        pr._piece_levels.cache_clear()
        return compute_push_region(part.boundary, part.pose, result.seating_set, 0.1, 0.002)
    cached = region()
    monkeypatch.setattr(pr, 'MAX_CACHED_LEVEL_PIECES', cap)
    built = region()
    pr._piece_levels.cache_clear()
    assert built.pieces == cached.pieces
    assert (built.cone_tests, built.levels) == (cached.cone_tests, cached.levels)
    assert np.array_equal(built.tree.rays, cached.tree.rays)
    assert cached.levels > 4       # the search went past every cap tried here


# Sets that contain a line (issue 10): a wedge, a half-space, and a pointed cone of five
# generators, each translated so that the origin is outside (so cone(S) is not the whole
# space and the out certificates run on a non-pointed K).
UNUSUAL_TARGETS = {
    'wedge': ([[1, 0, 0], [0, 1, 0], [0, 0, 1], [0, 0, -1]], [0.3, 0.5, 0.0]),
    'half-space': ([[1, 0, 0], [-1, 0, 0], [0, 0, 1], [0, 0, -1], [0.2, 1, 0.1]],
                   [0.0, 0.4, 0.0]),
    'five generators': ([[1, 0, 1], [0, 1, 1], [-1, 0, 1], [0, -1, 1], [0.1, 0.1, 1]],
                        [0.1, 0.1, 0.3]),
}


@pytest.mark.parametrize('name', sorted(UNUSUAL_TARGETS))
@pytest.mark.parametrize('mu', [0.0, 0.3])
def test_unusual_targets_are_certified_by_dense_sampling(name, mu):
    gens, apex = UNUSUAL_TARGETS[name]
    target = ImpulseSet.translated_cone(np.array(apex, float), np.array(gens, float))
    assert not target.contains(np.zeros(3))
    assert target.pointed == (name == 'five generators')
    problem, _ = scenario('l_bracket')
    boundary, pose = problem.part.boundary, problem.part.pose
    region = compute_push_region(boundary, pose, target, mu, RESOLUTION)
    check_cover(region, boundary)
    sampled = sample_push_region(boundary, pose, target, mu, RESOLUTION / 10)
    assert check_against_samples(region, sampled) == (0, 0)
    # Not vacuous: out pieces, and in pieces where the sampled truth has passing points.
    assert region.out_length > 0
    assert region.in_length > 0 or not sampled.passes.any()


def test_whole_space_target_is_all_in():
    # A seated part in force closure whose contacts all stick: S is the whole space.
    spanning = np.vstack([np.eye(3), -np.eye(3)])
    whole = ImpulseSet.translated_cone(np.zeros(3), spanning)
    assert whole.whole_space and target_cone(whole).whole
    problem, _ = scenario('egg')
    region = compute_push_region(problem.part.boundary, problem.part.pose, whole, 0.5,
                                 RESOLUTION)
    assert {p.status for p in region.pieces} == {'in'}
    assert region.in_length == pytest.approx(problem.part.boundary.perimeter, rel=1e-12)


# ----------------------------------------------------------------------------------------------
# Look-ahead: classifying a level with its descendants equals classifying level by level
# ----------------------------------------------------------------------------------------------

@pytest.mark.parametrize('name', sorted(SCENARIOS))
@pytest.mark.parametrize('mu', [0.0, 0.1, 0.15])
def test_lookahead_equals_the_level_by_level_search(name, mu, monkeypatch):
    problem, result = scenario(name)
    boundary = problem.part.boundary
    rng = np.random.default_rng(12)
    poses = [np.asarray(problem.part.pose) + rng.normal(0.0, 0.02, 3) for _ in range(4)]
    resolution = 0.002 * boundary.perimeter
    fast = [compute_push_region(boundary, p, t, mu, resolution)
            for p in poses for t in targets(result).values()]
    monkeypatch.setattr(search, 'LOOKAHEAD_PIECES', 0)       # one level per batch
    slow = [compute_push_region(boundary, p, t, mu, resolution)
            for p in poses for t in targets(result).values()]
    assert any(r.levels > 3 for r in slow)
    for a, b in zip(fast, slow):
        assert a.pieces == b.pieces
        assert (a.cone_tests, a.levels, a.in_length, a.out_length, a.partial_length) == \
            (b.cone_tests, b.levels, b.in_length, b.out_length, b.partial_length)
