"""Tests of the held-push candidates (seating_planner.pushing.candidates) on known geometry."""

import math

import numpy as np
from problems import SCENARIOS
import pytest
from seating_planner.errors import InvalidInputError
from seating_planner.geometry import Boundary
from seating_planner.planner import Planner
from seating_planner.pushing.candidates import Candidate, generate_candidates
from seating_planner.scenario import load_scenario

RECT = Boundary('polygon', [[-1.0, -1.0], [1.5, -1.0], [1.5, 1.0], [-1.0, 1.0]])
L_BRACKET = Boundary('polygon', [[-0.75, -0.5], [1.25, -0.5], [1.25, 0.0], [-0.25, 0.0],
                                 [-0.25, 1.0], [-0.75, 1.0]])


def _edge_frame(vertices: np.ndarray, point: np.ndarray):
    """Return (edge index, arc length from vertex 0, inward normal) of a point on a polygon."""
    start = 0.0
    for i in range(len(vertices)):
        a, b = vertices[i], vertices[(i + 1) % len(vertices)]
        edge = b - a
        length = float(np.hypot(*edge))
        u = float(np.dot(point - a, edge)) / length
        off = abs(float(edge[0] * (point - a)[1] - edge[1] * (point - a)[0])) / length
        if -1e-12 <= u <= length + 1e-12 and off <= 1e-12:
            return i, start + u, np.array([-edge[1], edge[0]]) / length
        start += length
    raise AssertionError(f'{point} is not on the polygon')


def _angle(a, b) -> float:
    return math.atan2(a[0] * b[1] - a[1] * b[0], a[0] * b[0] + a[1] * b[1])


def test_rectangle_samples_evenly_spaced_with_inward_normals():
    """Frictionless: 64 samples at (k + 1/2) L / 64 of arc length, each pushed along its normal."""
    cands = generate_candidates(RECT, (0.0, 0.0, 0.0), 0.0)
    samples = [c for c in cands if c.source == 'boundary']
    assert len(samples) == 64
    verts = np.array(RECT.points)
    arcs = []
    for c in samples:
        edge, arc, normal = _edge_frame(verts, c.position)
        assert c.segment == edge
        np.testing.assert_allclose(c.direction, normal, atol=1e-12)
        arcs.append(arc)
    np.testing.assert_allclose(arcs, (np.arange(64) + 0.5) * 9.0 / 64, atol=1e-12)


def test_spacing_sets_the_number_of_samples():
    cands = generate_candidates(RECT, (0.0, 0.0, 0.0), 0.0, spacing=0.5)
    assert sum(c.source == 'boundary' for c in cands) == 18      # 9 m / 0.5 m


def test_friction_cone_directions():
    """With friction mu the directions span +-atan(mu) about the normal, the normal first."""
    mu = 0.2
    cands = generate_candidates(RECT, (0.0, 0.0, 0.0), mu, n_directions=5)
    samples = [c for c in cands if c.source == 'boundary']
    assert len(samples) == 64 * 5
    verts = np.array(RECT.points)
    for j in range(0, len(samples), 5):
        group = samples[j:j + 5]
        assert all(np.array_equal(c.position, group[0].position) for c in group)
        _, _, normal = _edge_frame(verts, group[0].position)
        angles = sorted(_angle(normal, c.direction) for c in group)
        np.testing.assert_allclose(angles, np.linspace(-math.atan(mu), math.atan(mu), 5),
                                   atol=1e-12)
        np.testing.assert_allclose(group[0].direction, normal, atol=1e-12)


def test_convex_vertex_directions_span_its_normal_cone():
    """The rectangle's upper-right corner: from (-1, 0) to (0, -1), the diagonal included."""
    cands = generate_candidates(RECT, (0.0, 0.0, 0.0), 0.0, n_directions=5)
    corner = [c for c in cands if c.source == 'vertex' and np.allclose(c.position, (1.5, 1.0))]
    assert len(corner) == 5
    assert all(c.segment == 2 and c.tau == 0.0 for c in corner)
    dirs = np.array([c.direction for c in corner])
    expect = np.array([(math.cos(a), math.sin(a))
                       for a in math.pi + np.linspace(0.0, math.pi / 2, 5)])
    np.testing.assert_allclose(dirs, expect, atol=1e-12)
    # and with pusher friction the cone widens by atan(mu) on both sides
    mu = 0.3
    wide = [c for c in generate_candidates(RECT, (0.0, 0.0, 0.0), mu, n_directions=3)
            if c.source == 'vertex' and np.allclose(c.position, (1.5, 1.0))]
    ang = [_angle((-1.0, 0.0), c.direction) for c in wide]
    np.testing.assert_allclose(ang, [-math.atan(mu), math.pi / 4,
                                     math.pi / 2 + math.atan(mu)], atol=1e-12)


def test_every_vertex_direction_is_a_nonnegative_combination_of_the_edge_normals():
    """Convex and reflex vertices of the L bracket (the reflex one at (-0.25, 0))."""
    cands = generate_candidates(L_BRACKET, (0.0, 0.0, 0.0), 0.0, n_directions=7)
    verts = np.array(L_BRACKET.points)
    seen = set()
    for c in cands:
        if c.source != 'vertex':
            continue
        i = c.segment
        seen.add(i)
        np.testing.assert_array_equal(c.position, verts[i])
        e_prev = verts[i] - verts[i - 1]
        e_next = verts[(i + 1) % 6] - verts[i]
        n_prev = np.array([-e_prev[1], e_prev[0]]) / np.hypot(*e_prev)
        n_next = np.array([-e_next[1], e_next[0]]) / np.hypot(*e_next)
        coef = np.linalg.solve(np.column_stack([n_prev, n_next]), c.direction)
        assert np.all(coef >= -1e-12), (i, c.direction, coef)
    assert seen == set(range(6))
    reflex = [c.direction for c in cands if c.source == 'vertex' and c.segment == 3]
    assert len(reflex) == 7
    assert all(d[0] <= 1e-12 and d[1] <= 1e-12 for d in reflex)   # into the notch's corner


def test_bspline_samples_lie_on_the_curve_evenly_spaced():
    """Curved part: points on a dense polyline of the curve, spaced by its arc length."""
    scenario = load_scenario(SCENARIOS / 'curved_bspline.yaml')
    boundary = scenario.problem.part.boundary
    cands = generate_candidates(boundary, (0.0, 0.0, 0.0), 0.0, spacing=boundary.perimeter / 40)
    assert not any(c.source == 'vertex' for c in cands)
    assert len(cands) == 40
    # an independent curve: the B-spline basis evaluated directly, densely sampled
    ctrl = np.array(boundary.points)
    n = len(ctrl)
    u = np.linspace(0.0, 1.0, 4001)[:-1]
    basis = np.stack([(1 - u) ** 3, 3 * u ** 3 - 6 * u ** 2 + 4,
                      -3 * u ** 3 + 3 * u ** 2 + 3 * u + 1, u ** 3], axis=1) / 6.0
    dense = np.concatenate([basis @ ctrl[[(i + k) % n for k in range(4)]] for i in range(n)])
    steps = np.linalg.norm(np.diff(np.vstack([dense, dense[:1]]), axis=0), axis=1)
    arc = np.concatenate([[0.0], np.cumsum(steps)])
    perimeter = arc[-1]
    found = []
    for c in cands:
        dist = np.linalg.norm(dense - c.position, axis=1)
        j = int(np.argmin(dist))
        assert dist[j] < perimeter / len(dense)          # within a sample step
        found.append(arc[j])
        tangent = dense[(j + 1) % len(dense)] - dense[j - 1]
        inward = np.array([-tangent[1], tangent[0]]) / np.hypot(*tangent)
        assert np.dot(inward, c.direction) > 1.0 - 1e-5
    np.testing.assert_allclose(found, (np.arange(40) + 0.5) * perimeter / 40,
                               atol=3 * perimeter / len(dense))


def test_seeds_become_region_candidates_in_the_part_frame():
    """Ranked pushes map back onto their boundary point with the part-frame inward normal."""
    scenario = load_scenario(SCENARIOS / 'rectangle_fixels.yaml')
    result = Planner().plan(scenario)
    assert result.push_points
    pose = scenario.problem.part.pose
    boundary = scenario.problem.part.boundary
    cands = generate_candidates(boundary, pose, 0.0, seeds=result.push_points)
    region = cands[:len(result.push_points)]
    assert all(c.source == 'region' for c in region)
    assert sum(c.source == 'region' for c in cands) == len(result.push_points)
    theta = float(pose[2])
    rot = np.array([[math.cos(theta), -math.sin(theta)], [math.sin(theta), math.cos(theta)]])
    for c, p in zip(region, result.push_points):
        assert (c.segment, c.tau) == (p.segment, p.tau)
        np.testing.assert_allclose(rot @ c.position + np.asarray(pose[:2]), p.position,
                                   atol=1e-12)
        np.testing.assert_allclose(rot @ c.direction, p.direction, atol=1e-12)
        _, _, normal = _edge_frame(np.array(boundary.points), c.position)
        np.testing.assert_allclose(c.direction, normal, atol=1e-9)


def test_duplicates_are_dropped_and_the_order_is_deterministic():
    """A seed equal to a boundary sample replaces it; a repeated seed appears once."""
    pose = (0.05, 0.06, -0.06)
    plain = generate_candidates(RECT, pose, 0.0)
    sample = next(c for c in plain if c.source == 'boundary')
    theta = pose[2]
    rot = np.array([[math.cos(theta), -math.sin(theta)], [math.sin(theta), math.cos(theta)]])

    class Seed:
        position = rot @ sample.position + np.asarray(pose[:2])
        direction = rot @ sample.direction
        segment = sample.segment
        tau = sample.tau

    seeded = generate_candidates(RECT, pose, 0.0, seeds=(Seed(), Seed()))
    assert len(seeded) == len(plain)
    assert seeded[0].source == 'region'
    assert [c.source for c in seeded[1:]].count('boundary') == \
        [c.source for c in plain].count('boundary') - 1
    again = generate_candidates(RECT, pose, 0.0, seeds=(Seed(), Seed()))
    assert all(np.array_equal(a.position, b.position) and np.array_equal(a.direction,
               b.direction) and a.source == b.source for a, b in zip(seeded, again))
    keys = {(tuple(c.position.round(12)), tuple(c.direction.round(12))) for c in seeded}
    assert len(keys) == len(seeded)


@pytest.mark.parametrize('kwargs, field', [
    ({'pusher_friction': -0.1}, 'pusher_friction'),
    ({'pusher_friction': float('nan')}, 'pusher_friction'),
    ({'spacing': 0.0}, 'spacing'),
    ({'spacing': 1e-9}, 'spacing'),
    ({'n_directions': 0}, 'n_directions'),
    ({'n_directions': 2.5}, 'n_directions'),
    ({'seeds': (object(),)}, 'seeds[0]'),
    ({'pose': (0.0, 0.0)}, 'pose'),
])
def test_bad_arguments_name_their_field(kwargs, field):
    args = {'boundary': RECT, 'pose': (0.0, 0.0, 0.0), 'pusher_friction': 0.0}
    args.update(kwargs)
    with pytest.raises(InvalidInputError) as info:
        generate_candidates(**args)
    assert info.value.field == field


def test_candidate_checks_its_fields():
    with pytest.raises(InvalidInputError) as info:
        Candidate(np.zeros(2), np.array([1.0, 1.0]), 0, 0.0, 'boundary')
    assert info.value.field == 'candidate.direction'
    with pytest.raises(InvalidInputError) as info:
        Candidate(np.zeros(2), np.array([1.0, 0.0]), 0, 0.0, 'elsewhere')
    assert info.value.field == 'candidate.source'
    c = Candidate([0.0, 1.0], [0.0, -1.0], 2, 0.5, 'boundary')
    with pytest.raises(ValueError):
        c.position[0] = 1.0
