"""The planner: statuses, the certainty check of ranked pushes, the stability option."""

import math

import numpy as np
from problems import ambiguous_fixture, SCENARIOS
from seating_planner.dynamics.model import build_model
from seating_planner.planner import check_certainty, Planner
from seating_planner.pushing.ranking import PushPoint
from seating_planner.scenario import load_scenario, scenario_from_dict
from seating_planner.sets.nonuniqueness import classify_impulse
from seating_planner.sets.seating_set import compute_seating_set
import yaml


def _push_for(p: np.ndarray, score: float) -> PushPoint:
    """Return a push whose wrench direction is that of ``p`` (part at the origin)."""
    t = float(np.linalg.norm(p[:2]))
    d = p[:2] / t
    r = (p[2] / t) * np.array([d[1], -d[0]])      # r x d = p_theta / t
    return PushPoint(position=r, direction=d, segment=0, tau=0.5, min_impulse=0.9 * t,
                     max_impulse=1.1 * t, impulse=np.array(p, dtype=float),
                     angular_margin=0.1, magnitude_tolerance=math.log(1.1 / 0.9),
                     position_tolerance=0.1, score=score)


def test_certain_pushes_are_ranked_before_ambiguous_ones():
    problem = ambiguous_fixture()
    model = build_model(problem)
    s = compute_seating_set(problem, model, stability=False).seating_set
    ambiguous = s.apex + np.ones(3) @ s.generators
    certain = s.apex + np.full(3, 10.0) @ s.generators
    assert classify_impulse(problem, ambiguous, model=model).label == 'ambiguous'
    ranked = check_certainty(problem, [_push_for(ambiguous, 0.9), _push_for(certain, 0.5)],
                             model=model)
    assert [p.certainty for p in ranked] == ['certain', 'ambiguous']
    assert ranked[0].score == 0.5
    low, high = ranked[0].certain_min_impulse, ranked[0].certain_max_impulse
    t = np.linalg.norm(certain[:2])
    assert 0.9 * t - 1e-9 <= low <= t <= high <= 1.1 * t + 1e-9


def test_check_certainty_on_the_curved_part():
    data = yaml.safe_load((SCENARIOS / 'curved_bspline.yaml').read_text())
    data['push_region'].update(check_certainty=True, max_push_points=3)
    result = Planner().plan(scenario_from_dict(data))
    assert len(result.push_points) == 3
    for p in result.push_points:
        # The shipped scenarios have no ambiguous impulse (see the README).
        assert p.certainty == 'certain'
        assert p.min_impulse - 1e-9 <= p.certain_min_impulse <= p.certain_max_impulse
    assert 'certainty' in result.timings


def test_no_push_region_status_keeps_the_sets():
    data = yaml.safe_load((SCENARIOS / 'rectangle_fixels.yaml').read_text())
    # Both gaps along the axis-aligned fixel normals open: no single edge push closes both.
    data['part']['pose'] = [0.1, 0.05, 0.02]
    result = Planner().plan(scenario_from_dict(data))
    assert result.status == 'no_push_region'
    assert 'no boundary point seats the part' in result.message
    assert result.push_points == ()
    assert not result.seating.seating_set.empty
    assert result.push_region.in_length == 0.0


def test_require_stability_uses_the_stable_set():
    scenario = load_scenario(SCENARIOS / 'curved_bspline.yaml')
    data = yaml.safe_load((SCENARIOS / 'curved_bspline.yaml').read_text())
    data['push_region']['require_stability'] = True
    stable = Planner().plan(scenario_from_dict(data))
    plain = Planner().plan(scenario)
    assert stable.push_region.in_length <= plain.push_region.in_length + 1e-12
    target = stable.seating.stable_seating_set
    for p in stable.push_points:
        assert target.contains(p.impulse, tol=1e-7)


def test_planner_logs_timings_through_an_injected_logger():
    messages = []

    class Logger:
        def debug(self, msg):
            messages.append(msg)

    Planner(logger=Logger()).plan(load_scenario(SCENARIOS / 'paper_example2.yaml'))
    assert len(messages) == 1 and 'seating_set' in messages[0] and 'ms' in messages[0]


def test_simulated_pushes_seat_in_the_multistep_simulator_and_come_first():
    from seating_planner.dynamics.rigid_multistep import simulate_multistep
    data = yaml.safe_load((SCENARIOS / 'rectangle_fixels.yaml').read_text())
    # No time budget: on a loaded machine the simulations outlast the default 2 s and the
    # later pushes stay 'unchecked' (a timing-dependent result; budgets have their own tests).
    data['push_region'].update(require_stability=True, simulate_substeps=60, max_push_points=6,
                               time_budget=None)
    scenario = scenario_from_dict(data)
    result = Planner().plan(scenario)
    assert not result.time_budget_reached
    labels = [p.simulated for p in result.push_points]
    assert 'seats' in labels
    assert labels == sorted(labels, key=lambda s: s != 'seats')   # seats first
    for p in result.push_points:
        if p.simulated == 'fails':
            assert np.all(np.isnan(p.simulated_impulse))
            continue
        magnitude = np.linalg.norm(p.simulated_impulse[:2])
        assert p.min_impulse - 1e-9 <= magnitude <= p.max_impulse
        # Along the push: a positive multiple of the recommended impulse.
        ratio = magnitude / np.linalg.norm(p.impulse[:2])
        np.testing.assert_allclose(p.simulated_impulse, ratio * p.impulse, atol=1e-12)
        motion = simulate_multistep(scenario.problem.part, scenario.fixels, p.simulated_impulse,
                                    scenario.problem.time_step, 60)
        assert motion.seated
    assert 'simulation' in result.timings


def test_planner_without_the_frictional_stable_set_plans_the_same():
    scenario = load_scenario(SCENARIOS / 'rectangle_fixels.yaml')
    full = Planner().plan(scenario)
    lean = Planner(frictional_stability=False).plan(scenario)
    assert full.seating.frictional_stable_seating_set is not None
    assert lean.seating.frictional_stable_seating_set is None
    assert np.array_equal(lean.seating.stable_seating_set.A, full.seating.stable_seating_set.A)
    assert np.array_equal(lean.seating.stable_seating_set.vertices,
                          full.seating.stable_seating_set.vertices)
    assert lean.push_region.pieces == full.push_region.pieces
    assert [(p.segment, p.tau, p.score) for p in lean.push_points] == \
        [(p.segment, p.tau, p.score) for p in full.push_points]
    assert all(np.array_equal(p.impulse, q.impulse)
               for p, q in zip(lean.push_points, full.push_points))


def test_planners_in_threads_share_the_memoised_geometry_safely():
    import concurrent.futures
    from dataclasses import replace
    from seating_planner.pushing import push_region, ranking
    from seating_planner.dynamics.model import problem_from_fixels
    base = load_scenario(SCENARIOS / 'curved_bspline.yaml')
    part = base.problem.part
    poses = [tuple(np.asarray(part.pose) + 1e-3 * np.array([i % 5, i % 3, -(i % 4)]))
             for i in range(12)]

    def plan_all(offset):
        planner = Planner()
        out = []
        for k in range(len(poses)):
            pose = poses[(k + offset) % len(poses)]
            problem = problem_from_fixels(replace(part, pose=pose), base.fixels,
                                          base.problem.time_step)
            result = planner.plan(replace(base, problem=problem))
            out.append((pose, result.push_region.pieces,
                        [(p.segment, p.tau, p.score) for p in result.push_points]))
        return out
    push_region._piece_levels.cache_clear()
    ranking._pose_free_candidates.cache_clear()
    with concurrent.futures.ThreadPoolExecutor(max_workers=4) as pool:
        threaded = [r for rs in pool.map(plan_all, range(4)) for r in rs]
    push_region._piece_levels.cache_clear()
    ranking._pose_free_candidates.cache_clear()
    alone = {pose: (pieces, points) for pose, pieces, points in plan_all(0)}
    assert len(threaded) == 48
    for pose, pieces, points in threaded:
        assert (pieces, points) == alone[pose]
