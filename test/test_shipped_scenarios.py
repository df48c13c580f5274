"""Every shipped scenario end to end: certified region, coverage, pushes that seat, JSON."""

import functools
import json
import math

import numpy as np
from problems import SCENARIOS
import pytest
from seating_planner.cli import main
from seating_planner.dynamics.one_step import simulate_step
from seating_planner.planner import Planner
from seating_planner.pushing.push_region import sample_push_region, STATUSES
from seating_planner.scenario import load_scenario

SHIPPED = sorted(p.name for p in SCENARIOS.glob('*.yaml'))
WITH_BOUNDARY = [name for name in SHIPPED
                 if load_scenario(SCENARIOS / name).problem.part.boundary is not None
                 and load_scenario(SCENARIOS / name).problem.part.kind == 'body']


@functools.lru_cache(maxsize=None)
def planned(name):
    scenario = load_scenario(SCENARIOS / name)
    return scenario, Planner().plan(scenario)


def test_every_shipped_scenario_plans():
    assert len(SHIPPED) >= 5
    assert {'curved_bspline.yaml', 'l_bracket.yaml', 'rectangle_fixels.yaml'} <= set(SHIPPED)
    for name in SHIPPED:
        _, result = planned(name)
        assert result.status == 'ok', (name, result.message)


@pytest.mark.parametrize('name', WITH_BOUNDARY)
def test_ranked_pushes_seat_in_the_one_step_simulation(name):
    scenario, result = planned(name)
    points = result.push_points
    assert 1 <= len(points) <= scenario.push_region.max_push_points
    scores = [p.score for p in points]
    assert scores == sorted(scores, reverse=True)
    for p in points:
        # A push at the point along its direction, of the recommended magnitude, and the
        # magnitude itself is inside [min_impulse, max_impulse].
        magnitude = np.linalg.norm(p.impulse[:2])
        assert p.min_impulse - 1e-9 <= magnitude <= p.max_impulse + 1e-9
        r = np.asarray(p.position) - scenario.problem.part.pose[:2]
        d = np.asarray(p.direction)
        np.testing.assert_allclose(p.impulse, magnitude * np.array(
            [d[0], d[1], r[0] * d[1] - r[1] * d[0]]), atol=1e-9)
        step = simulate_step(scenario.problem, p.impulse)
        assert step.seated, (name, p)


@pytest.mark.parametrize('name', WITH_BOUNDARY)
def test_region_certified_and_covering_on_shipped_scenarios(name):
    scenario, result = planned(name)
    part, region = scenario.problem.part, result.push_region
    target = (result.seating.stable_seating_set if scenario.push_region.require_stability
              else result.seating.seating_set)
    resolution = scenario.push_region.resolution
    sampled = sample_push_region(part.boundary, part.pose, target, scenario.pusher.friction,
                                 resolution / 10)
    status = region.status_at(sampled.segments, sampled.taus)
    false_in = (status == STATUSES.index('in')) & ~sampled.passes
    false_out = (status == STATUSES.index('out')) & sampled.passes
    assert not false_in.any() and not false_out.any()
    assert sampled.passes.any()
    assert region.in_length >= 0.9 * sampled.passing_length


@pytest.mark.parametrize('name', WITH_BOUNDARY)
def test_json_region_covers_every_segment(name, capsys):
    assert main(['plan', str(SCENARIOS / name), '--json']) == 0
    doc = json.loads(capsys.readouterr().out)
    scenario, _ = planned(name)
    n_segments = scenario.problem.part.boundary.n_segments
    for seg in range(n_segments):
        own = [p for p in doc['push_region'] if p['segment'] == seg]
        assert own[0]['tau0'] == 0.0 and own[-1]['tau1'] == 1.0
        assert all(a['tau1'] == b['tau0'] for a, b in zip(own[:-1], own[1:]))
        assert {p['status'] for p in own} <= {'in', 'out', 'partial'}
    keys = {'position', 'direction', 'segment', 'tau', 'min_impulse', 'max_impulse',
            'angular_margin', 'magnitude_tolerance', 'position_tolerance', 'score'}
    for point in doc['push_points']:
        assert keys <= set(point)
        if point['max_impulse'] is None:
            assert point['magnitude_tolerance'] is None  # infinite: a half line
        else:
            assert math.isfinite(point['max_impulse'])
