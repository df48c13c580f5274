"""
The robot's tip: its settings, its line's geometry (against the oracle's), and its model.

The first contact of a swept tip is checked against ``mujoco_oracle.first_contact``
(its own construction: a densified outline and the tip's front profile) on random
lines; the rest are known answers of the shipped scenarios.
"""

from dataclasses import replace

import mujoco_oracle
import numpy as np
from problems import SCENARIOS
import pytest
from seating_planner.errors import InvalidInputError, ScenarioError
from seating_planner.execution.mujoco_model import outline
from seating_planner.execution.tip import plan_line, sweep, TipConfig, TipExecution
from seating_planner.execution.verification import (
    draw_perturbations, hold_force, PushSpec, RolloutEngine)
from seating_planner.execution.verified_plan import push_line, scenario_tip
from seating_planner.geometry import pose_matrix
from seating_planner.pushing.candidates import (
    Candidate, generate_candidates, reflex_vertices, spread_order)
from seating_planner.scenario import load_scenario, PusherConfig, scenario_from_dict
import yaml

BRACKET = SCENARIOS / 'verified' / 'l_bracket.yaml'
RECTANGLE = SCENARIOS / 'verified' / 'rectangle_fixels.yaml'


def _placed(scenario):
    part = scenario.problem.part
    pose = np.asarray(part.pose, dtype=float)
    rot, _ = pose_matrix(pose)
    return pose, rot, outline(part.boundary) @ rot.T + pose[:2]


@pytest.mark.parametrize('shape, size', [('round', 0.0125), ('flat', 0.3125)])
def test_first_contact_agrees_with_the_oracle(shape, size):
    doc = yaml.safe_load(BRACKET.read_text(encoding='utf-8'))
    _, _, poly = _placed(load_scenario(BRACKET))
    tip = {'shape': 'round', 'radius': size} if shape == 'round' else \
        {'shape': 'flat', 'width': size}
    rng = np.random.default_rng(7)
    compared = 0
    for _ in range(150):
        point = rng.uniform([-1.0, -0.8], [1.5, 1.3])
        angle = rng.uniform(-np.pi, np.pi)
        d = np.array([np.cos(angle), np.sin(angle)])
        origin = point - size * d if shape == 'round' else point
        t, hit, _ = sweep(shape, size, origin, d, poly)
        s, contact = mujoco_oracle.first_contact(doc, point, d, tip)
        assert np.isfinite(t) == np.isfinite(s), (point, d)
        if not np.isfinite(t):
            continue
        compared += 1
        assert t == pytest.approx(s, abs=1.5e-3), (point, d, t, s)
        if shape == 'round':   # a plate flush with a face touches a whole segment at once
            assert np.linalg.norm(hit - contact) <= 5e-3, (point, d, hit, contact)
    assert compared > 50


def test_a_line_through_a_fixel_is_blocked():
    # the rectangle's left face pushed from the left, along the line through the left stop
    # (fixture frame: the stop at (-1, 0), the part's face about 5 cm to its right)
    scenario = load_scenario(RECTANGLE)
    pose, rot, poly = _placed(scenario)
    tip = scenario_tip(scenario)
    t, hit, _ = sweep('round', tip.size, np.array([-3.0, 0.0]), np.array([1.0, 0.0]), poly)
    line = plan_line(tip, 1.5, hit, np.array([1.0, 0.0]), poly, scenario.fixels)
    assert line.blocked == 'fixel 1'
    # the same face a little higher, clear of the stop
    point = pose[:2] + rot @ np.array([-1.0, 0.6])
    line = plan_line(tip, 1.5, point, rot @ np.array([1.0, 0.0]), poly, scenario.fixels)
    assert line.blocked == ''
    assert np.linalg.norm(line.start - point) > tip.reach      # it starts clear


def test_a_plate_cannot_reach_the_bracket_notch():
    scenario = load_scenario(BRACKET)
    pose, rot, poly = _placed(scenario)
    corner = pose[:2] + rot @ np.array([-0.25, 0.0])
    d = rot @ (np.array([-0.748, -0.663]) / np.hypot(0.748, 0.663))
    plate = TipExecution('flat', 0.3125, 0.3, None, 0.04)
    disc = TipExecution('round', 0.0125, 0.3, None, 0.04)
    assert plan_line(plate, 1.25, corner, d, poly, scenario.fixels).blocked == 'part'
    assert plan_line(disc, 1.25, corner, d, poly, scenario.fixels).blocked == ''


def test_tip_settings_default_and_refuse():
    assert PusherConfig().tip_for('hold') == TipConfig('round')
    assert PusherConfig().tip_for('strike') == TipConfig('applied_force')
    assert TipConfig('round').size_for(2.0) == pytest.approx(0.02)
    assert TipConfig('flat').size_for(2.0) == pytest.approx(0.5)
    with pytest.raises(InvalidInputError) as info:
        TipConfig('round', width=0.1)
    assert info.value.field == 'pusher.tip.width'
    doc = yaml.safe_load(RECTANGLE.read_text(encoding='utf-8'))
    doc['execution']['mode'] = 'strike'
    with pytest.raises(InvalidInputError) as info:
        scenario_from_dict(doc)                 # a strike with a round tip: not modelled
    assert info.value.field == 'pusher.tip.shape'
    doc['pusher']['tip'] = {'shape': 'square'}
    with pytest.raises(InvalidInputError) as info:
        scenario_from_dict(doc)
    assert info.value.field == 'pusher.tip.shape'
    doc['pusher']['tip'] = {'shape': 'round', 'radius': 0.01, 'colour': 'red'}
    with pytest.raises(ScenarioError) as info:
        scenario_from_dict(doc)
    assert info.value.field == 'pusher.tip.colour'


@pytest.mark.parametrize('stiffness', [None, 200.0])
def test_the_tip_stays_on_its_line_unless_the_robot_is_compliant(stiffness):
    # a push at 20 degrees to the top face's normal: the tip slides along the face, so the
    # face pushes it sideways; a rigid line keeps it there, a spring lets it give
    scenario = load_scenario(RECTANGLE)
    part = scenario.problem.part
    tip = TipExecution('round', 0.015, 0.375, stiffness, 0.03)
    turn = np.radians(20.0)
    spec = PushSpec(np.array([0.3, 1.0]), np.array([np.sin(turn), -np.cos(turn)]),
                    hold_force(part))
    with RolloutEngine(part, scenario.fixels, 'hold', 1.5e-3, nthread=1, tip=tip) as engine:
        assert engine.nv == (4 if stiffness is None else 5)
        line = engine.line(spec)
        outcomes, paths = engine.run([(spec, 0, np.asarray(part.pose), [0.15] * 3, 0.5)],
                                     record=True)
        tips = engine.tip_position(line, paths[0])
    across = np.array([-line.direction[1], line.direction[0]])
    off_line = np.abs((tips - line.start) @ across)
    if stiffness is None:
        assert off_line.max() < 1e-12
    else:
        assert off_line.max() > 1e-4
    assert outcomes[0] is not None and np.all(np.isfinite(outcomes[0].tip))


def _batch(engine, scenario, specs, n, seed):
    part, verify = scenario.problem.part, scenario.verify
    draws = draw_perturbations(part, scenario.fixels, n, verify.pose_uncertainty,
                               verify.friction_uncertainty, seed, scenario.pusher.friction,
                               verify.pusher_friction_uncertainty)
    jobs = [(spec, j, draws.poses[j], draws.friction[j], draws.pusher_friction[j])
            for spec in specs for j in range(n)]
    outcomes, _ = engine.run(jobs)
    return [(o.kind, o.time, tuple(o.pose)) for o in outcomes]


def test_a_batch_ends_each_rollout_where_a_check_of_every_rollout_would():
    """The batch-wide test of which rollouts may have ended, and the reused model copies."""
    scenario = load_scenario(RECTANGLE)
    part = scenario.problem.part
    force = hold_force(part)
    specs = [PushSpec(np.array([0.9, 1.0]), np.array([0.0, -1.0]), force),
             PushSpec(np.array([1.5, -0.09]), np.array([-1.0, 0.0]), force),
             PushSpec(np.array([-0.6, 1.0]), np.array([0.6, -0.8]), force)]
    # the second batch sets every field of a copy to another value: line, force (the
    # damping), each draw's fixel and pusher friction
    other = [replace(spec, magnitude=spec.magnitude * k)
             for spec, k in zip(specs[::-1], (1.4, 0.8, 1.2))]
    tip = scenario_tip(scenario)
    tol = 1e-3 * part.boundary.scale

    def every_row(engine):
        engine._may_end = lambda out, start, contact: np.ones(len(out), dtype=bool)
        return engine

    with RolloutEngine(part, scenario.fixels, 'hold', tol, nthread=2, tip=tip) as engine:
        first = _batch(engine, scenario, specs, 6, seed=5)
        second = _batch(engine, scenario, other, 6, seed=7)     # on the copies of the first
    with RolloutEngine(part, scenario.fixels, 'hold', tol, nthread=2, tip=tip) as engine:
        assert first == _batch(every_row(engine), scenario, specs, 6, seed=5)
    with RolloutEngine(part, scenario.fixels, 'hold', tol, nthread=2, tip=tip) as engine:
        assert second == _batch(every_row(engine), scenario, other, 6, seed=7)
    assert len({kind for kind, _, _ in first + second}) >= 2


def test_notches_and_the_spread_order():
    scenario = load_scenario(BRACKET)
    boundary = scenario.problem.part.boundary
    assert reflex_vertices(boundary) == [3]          # the inner corner (-0.25, 0)
    cands = spread_order(generate_candidates(boundary, scenario.problem.part.pose, 0.1))
    samples = [c for c in cands if c.source == 'boundary']
    assert all(isinstance(c, Candidate) for c in samples)
    # the first 16 boundary candidates are spread along the whole boundary
    lengths = boundary.segment_lengths()
    starts = np.concatenate([[0.0], np.cumsum(lengths)])
    arc = sorted(starts[c.segment] + c.tau * lengths[c.segment] for c in samples[:16])
    gaps = np.diff(arc + [arc[0] + boundary.perimeter])
    assert gaps.max() <= 2.5 * boundary.perimeter / 16


def test_a_reported_push_has_its_tip_line():
    scenario = load_scenario(RECTANGLE)
    pose, rot, _ = _placed(scenario)

    class Point:
        position = pose[:2] + rot @ np.array([0.5, 1.0])
        direction = rot @ np.array([0.0, -1.0])
    line = push_line(scenario, Point())
    assert line.blocked == ''
    np.testing.assert_allclose(line.direction, Point.direction)
    # the start lies on the line through the point, behind it
    rel = line.start - Point.position
    assert abs(rel @ np.array([-line.direction[1], line.direction[0]])) < 1e-12
    assert rel @ line.direction < 0
