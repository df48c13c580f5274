"""Ranked push points: scores, margins, and seating in the one-step simulator."""

import functools
import math

import numpy as np
from problems import egg_fixel_problem, example2_fixel_problem, l_bracket_fixel_problem
import pytest
from seating_planner.dynamics.one_step import simulate_step
from seating_planner.errors import InvalidInputError
from seating_planner.geometry import to_fixture
from seating_planner.pushing.push_region import (
    ArcLengthTable, compute_push_region, point_passes, RegionPiece, STATUSES)
from seating_planner.pushing.ranking import (
    GRID_POINTS, MAGNITUDE_FLOOR, rank_push_points, score_push_point)
from seating_planner.sets.polyhedra import ImpulseSet
from seating_planner.sets.seating_set import compute_seating_set

SCENARIOS = {
    'rectangle': example2_fixel_problem,
    'egg': egg_fixel_problem,
    'l_bracket': l_bracket_fixel_problem,
}
RESOLUTION = 0.01
CASES = [(name, which, mu) for name in sorted(SCENARIOS) for which in ('seating', 'stable')
         for mu in (0.0, 0.1)]


@functools.lru_cache(maxsize=None)
def planned(name, which, mu, max_points=10):
    """Return problem, target, region and ranked points of one case."""
    problem = SCENARIOS[name]()
    result = compute_seating_set(problem)
    target = result.seating_set if which == 'seating' else result.stable_seating_set
    boundary, pose = problem.part.boundary, problem.part.pose
    region = compute_push_region(boundary, pose, target, mu, RESOLUTION)
    points = rank_push_points(boundary, pose, target, region, mu, max_points)
    return problem, target, region, points


def nonempty_cases():
    return [case for case in CASES if planned(*case)[3]]


def test_most_cases_have_points():
    assert len(nonempty_cases()) >= 8
    for name in SCENARIOS:
        assert planned(name, 'seating', 0.0)[3], name


# ----------------------------------------------------------------------------------------------
# Score
# ----------------------------------------------------------------------------------------------

def test_middle_of_long_half_line_run_beats_edge_of_short_narrow_run():
    perimeter = 8.0
    # Middle of a 2 m run (1 m to each end), half line; edge of a 0.1 m run, t in [1, 1.1].
    middle = score_push_point(0.15, math.inf, 2.0, perimeter)
    edge = score_push_point(0.15, math.log(1.1), 0.01, perimeter)
    assert middle > edge
    # Even when the edge point has twice the angular margin.
    assert middle > score_push_point(0.3, math.log(1.1), 0.01, perimeter)
    assert 0.0 <= edge < middle <= 1.0


def test_score_increases_in_each_margin():
    base = score_push_point(0.1, 1.0, 0.4, 8.0)
    assert score_push_point(0.2, 1.0, 0.4, 8.0) > base
    assert score_push_point(0.1, 2.0, 0.4, 8.0) > base
    assert score_push_point(0.1, 1.0, 0.8, 8.0) > base
    assert score_push_point(math.pi / 2, math.inf, 8.0, 8.0) == pytest.approx(1.0, abs=1e-2)
    assert score_push_point(0.0, 0.0, 0.0, 8.0) == 0.0


def test_ranking_prefers_the_middle_of_long_half_line_runs():
    """On the egg: the best point has a half line and sits well inside its run."""
    problem, target, region, points = planned('egg', 'seating', 0.0)
    best, worst = points[0], points[-1]
    assert best.max_impulse == math.inf
    assert best.position_tolerance > 0.5 * max(p.position_tolerance for p in points)
    assert best.score >= worst.score
    scores = [p.score for p in points]
    assert scores == sorted(scores, reverse=True)


# ----------------------------------------------------------------------------------------------
# Seating in simulation
# ----------------------------------------------------------------------------------------------

@pytest.mark.parametrize('case', CASES, ids=['-'.join(map(str, c)) for c in CASES])
def test_every_ranked_point_seats_the_part(case):
    problem, target, _, points = planned(*case)
    for point in points:
        assert target.contains(point.impulse)
        step = simulate_step(problem, point.impulse)
        assert step.seated, (point, step.gaps_next)


@pytest.mark.parametrize('case', CASES, ids=['-'.join(map(str, c)) for c in CASES])
def test_misaligned_pushes_within_the_margin_seat(case):
    """A push turned by 0.9 times the angular margin, with a magnitude in its interval, seats."""
    problem, target, _, points = planned(*case)
    pose = problem.part.pose
    for point in points[:4]:
        r = point.position - np.asarray(pose[:2])
        for sign in (-1.0, 1.0):
            angle = sign * 0.9 * point.angular_margin
            c, s = math.cos(angle), math.sin(angle)
            d = np.array([c * point.direction[0] - s * point.direction[1],
                          s * point.direction[0] + c * point.direction[1]])
            w = np.array([d[0], d[1], r[0] * d[1] - r[1] * d[0]])
            lo, hi = target.ray_intervals(w)
            assert lo <= hi
            mag = 2.0 * lo if math.isinf(hi) else math.sqrt(max(lo, 1e-3 * hi) * hi)
            assert simulate_step(problem, mag * w).seated


def test_unseating_impulse_is_detected():
    """The seating check can fail: half the least magnitude of a push does not seat."""
    problem, target, _, points = planned('egg', 'seating', 0.0)
    point = next(p for p in points if p.min_impulse > 0)
    r = point.position - np.asarray(problem.part.pose[:2])
    d = point.direction
    weak = 0.5 * point.min_impulse * np.array([d[0], d[1], r[0] * d[1] - r[1] * d[0]])
    assert not target.contains(weak)
    assert not simulate_step(problem, weak).seated


# ----------------------------------------------------------------------------------------------
# Fields
# ----------------------------------------------------------------------------------------------

def test_point_fields_are_consistent():
    for case in nonempty_cases():
        problem, target, region, points = planned(*case)
        boundary, pose = problem.part.boundary, problem.part.pose
        mu = case[2]
        for p in points:
            on_curve = to_fixture(pose, boundary.evaluate(p.segment, p.tau))[0]
            np.testing.assert_allclose(p.position, on_curve, atol=1e-12)
            assert np.linalg.norm(p.direction) == pytest.approx(1.0)
            r = p.position - np.asarray(pose[:2])
            w = np.array([*p.direction, r[0] * p.direction[1] - r[1] * p.direction[0]])
            lo, hi = target.ray_intervals(w)
            assert (p.min_impulse, p.max_impulse) == pytest.approx((float(lo), float(hi)))
            assert p.min_impulse <= p.max_impulse
            assert np.cross(p.impulse, w) == pytest.approx(np.zeros(3), abs=1e-12)
            assert p.impulse @ w > 0
            assert math.atan(mu) - 1e-9 <= p.angular_margin <= math.pi / 2
            assert region.status_at([p.segment], [p.tau])[0] == STATUSES.index('in')
            if math.isinf(p.max_impulse):
                assert p.magnitude_tolerance == math.inf
                np.testing.assert_allclose(p.impulse, 2.0 * p.min_impulse * w)
            else:
                floor = max(p.min_impulse, MAGNITUDE_FLOOR * p.max_impulse)
                assert p.magnitude_tolerance == pytest.approx(math.log(p.max_impulse / floor))
                np.testing.assert_allclose(p.impulse, math.sqrt(floor * p.max_impulse) * w)


def test_half_line_reported_as_inf():
    points = planned('l_bracket', 'seating', 0.0)[3]
    half = [p for p in points if p.max_impulse == math.inf]
    assert half
    assert all(p.magnitude_tolerance == math.inf for p in half)
    finite = [p for c in nonempty_cases() for p in planned(*c)[3] if p.max_impulse < math.inf]
    assert finite and all(math.isfinite(p.magnitude_tolerance) for p in finite)


def test_angular_margin_is_the_largest():
    """Point test with pusher friction tan(0.99 delta) passes; with a wider cone it fails."""
    for case in nonempty_cases():
        problem, target, _, points = planned(*case)
        boundary, pose = problem.part.boundary, problem.part.pose
        for p in points:
            inside = math.tan(0.99 * p.angular_margin)
            assert point_passes(boundary, pose, target, inside, [p.segment], [p.tau])[0]
            wider = min(1.01 * p.angular_margin + 1e-4, math.pi / 2 - 1e-6)
            if wider > p.angular_margin:
                assert not point_passes(boundary, pose, target, math.tan(wider), [p.segment],
                                        [p.tau])[0]


def test_position_tolerance_is_an_in_interval_centred_on_the_point():
    for case in nonempty_cases():
        problem, target, region, points = planned(*case)
        boundary = problem.part.boundary
        table = ArcLengthTable.build(boundary)
        seg, t0, t1, code = region.arrays()
        for p in points:
            if p.position_tolerance <= 1e-9:
                continue
            s = table.position([p.segment], [p.tau])[0]
            half = 0.5 * p.position_tolerance * (1.0 - 1e-6)
            probe = np.mod(s + np.linspace(-half, half, 41), table.perimeter)
            idx = np.clip(np.searchsorted(table.starts, probe, side='right') - 1, 0,
                          boundary.n_segments - 1)
            tau = table.locate(idx, np.zeros(len(idx)), np.ones(len(idx)),
                               probe - table.starts[idx])
            status = region.status_at(idx, tau)
            assert np.all(status == STATUSES.index('in')), (case, p)


def test_max_points_respected_and_spread():
    from seating_planner.pushing.ranking import _runs
    for max_points in (1, 3, 10, 40):
        problem, target, region, points = planned('egg', 'seating', 0.0, max_points)
        boundary = problem.part.boundary
        assert 1 <= len(points) <= max_points
        keys = {(p.segment, round(p.tau, 12)) for p in points}
        assert len(keys) == len(points)
        table = ArcLengthTable.build(boundary)
        s = np.sort(table.position([p.segment for p in points], [p.tau for p in points]))
        shortest = min(run.length for run in _runs(region, boundary.n_segments))
        if len(s) > 1:
            gaps = np.diff(np.concatenate([s, [s[0] + table.perimeter]]))
            assert gaps.min() >= 3.0 * shortest / (GRID_POINTS - 1) * (1 - 1e-6)
    assert len(planned('egg', 'seating', 0.0, 40)[3]) > 10
    assert len(planned('egg', 'seating', 0.0, 1)[3]) == 1
    best = planned('egg', 'seating', 0.0, 10)[3][0]
    only = planned('egg', 'seating', 0.0, 1)[3][0]
    assert (only.segment, only.tau, only.score) == (best.segment, best.tau, best.score)
    problem, target, region, _ = planned('egg', 'seating', 0.0)
    with pytest.raises(InvalidInputError):
        rank_push_points(problem.part.boundary, problem.part.pose, target, region, 0.0, 0)


def test_empty_target_gives_no_points():
    problem = egg_fixel_problem()
    empty = ImpulseSet.from_h(np.array([[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]]),
                              np.array([1.0, 1.0]))
    boundary, pose = problem.part.boundary, problem.part.pose
    region = compute_push_region(boundary, pose, empty, 0.0, RESOLUTION)
    assert rank_push_points(boundary, pose, empty, region, 0.0, 10) == ()


def test_zero_lower_bound_is_floored_and_whole_boundary_run():
    """With the origin inside S every point is in, t_min = 0, and the run is the boundary."""
    problem = l_bracket_fixel_problem()
    boundary, pose = problem.part.boundary, problem.part.pose
    around = ImpulseSet.from_h(np.vstack([np.eye(3), -np.eye(3)[:1]]),
                               np.array([-1.0, -1.0, -1.0, -2.0]))
    region = compute_push_region(boundary, pose, around, 0.0, RESOLUTION)
    assert {p.status for p in region.pieces} == {'in'}
    points = rank_push_points(boundary, pose, around, region, 0.0, 5)
    assert len(points) == 5
    for p in points:
        assert p.min_impulse == 0.0
        assert p.angular_margin == pytest.approx(math.pi / 2)
        assert p.position_tolerance == pytest.approx(boundary.perimeter)
        if math.isfinite(p.max_impulse):
            assert p.magnitude_tolerance == pytest.approx(-math.log(MAGNITUDE_FLOOR))


def test_only_the_longest_runs_are_ranked_when_there_are_very_many():
    import dataclasses
    from seating_planner.pushing import ranking
    problem, target, region, _ = planned('egg', 'seating', 0.0)
    boundary, pose = problem.part.boundary, problem.part.pose
    # Cut every IN piece into 240 sub-pieces, every other one kept IN (subsets of IN are IN),
    # with lengths growing along the piece: many more runs than MAX_RANKED_RUNS.
    pieces, runs = [], []
    for piece in region.pieces:
        if piece.status != 'in':
            pieces.append(piece)
            continue
        edges = piece.tau0 + (piece.tau1 - piece.tau0) * np.linspace(0.0, 1.0, 241) ** 2
        for k in range(240):
            sub = RegionPiece(piece.segment, float(edges[k]), float(edges[k + 1]),
                              'in' if k % 2 else 'out',
                              boundary.arc_length(piece.segment, edges[k], edges[k + 1]))
            pieces.append(sub)
            if sub.status == 'in':
                runs.append(sub)
    many = dataclasses.replace(region, pieces=tuple(pieces), tree=None)
    assert len(runs) > ranking.MAX_RANKED_RUNS
    points = rank_push_points(boundary, pose, target, many, 0.0, 10 ** 6)
    longest = sorted(runs, key=lambda p: -p.arc_length)[:ranking.MAX_RANKED_RUNS]
    shortest_kept = min(p.arc_length for p in longest)
    assert points
    for point in points:
        [home] = [p for p in runs if p.segment == point.segment and p.tau0 <= point.tau <= p.tau1]
        assert home.arc_length >= shortest_kept
