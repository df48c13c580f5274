"""Verification of pushes in MuJoCo: scenario sections, statistics, model, rollouts, planner."""

from dataclasses import replace
import math
import re
import subprocess
import sys

import numpy as np
from problems import ROOT, SCENARIOS
import pytest
from scipy.stats import binomtest
from seating_planner.errors import InvalidInputError, ScenarioError
from seating_planner.execution.verification import (
    draw_perturbations, hold_force, PushSpec, simulate_push, verify_pushes, wilson_lower)
from seating_planner.planner import Planner
from seating_planner.scenario import (
    ExecutionConfig, load_scenario, scenario_from_dict)
import yaml

VERIFIED = SCENARIOS / 'verified_small'
RECTANGLE = SCENARIOS / 'rectangle_fixels.yaml'


def _doc(path=RECTANGLE):
    return yaml.safe_load(path.read_text(encoding='utf-8'))


# ------------------------------------------------------------------------- scenario format

def test_defaults_are_hold_and_verification_off():
    scenario = load_scenario(RECTANGLE)
    assert scenario.execution == ExecutionConfig(mode='hold', seat_tolerance=1e-3)
    assert scenario.verify.rollouts == 0


@pytest.mark.parametrize('folder, pose, angle, friction, pusher, tip', [
    # a real cell's errors with a round tip (issue 20), and the small setting kept as it was
    ('verified', 0.01, 0.02, 0.3, 0.3, 'round'),
    ('verified_small', 0.003, 0.003, 0.2, 0.0, 'applied_force')])
def test_verified_scenarios_load_with_the_issue_settings(folder, pose, angle, friction, pusher,
                                                         tip):
    for name in ('rectangle_fixels', 'curved_bspline', 'l_bracket'):
        scenario = load_scenario(SCENARIOS / folder / f'{name}.yaml')
        size = scenario.problem.part.boundary.scale
        assert scenario.execution.mode == 'hold'
        assert scenario.verify.rollouts == 32
        np.testing.assert_allclose(scenario.verify.pose_uncertainty,
                                   (pose * size, pose * size, angle), rtol=1e-5)
        assert scenario.verify.friction_uncertainty == friction
        assert scenario.verify.pusher_friction_uncertainty == pusher
        assert scenario.pusher.tip_for('hold').shape == tip
        assert scenario.verify.time_budget == 300.0     # the default covers verification
        # the same part and fixels as the shipped scenario
        plain = load_scenario(SCENARIOS / f'{name}.yaml')
        assert scenario.problem.part.boundary == plain.problem.part.boundary
        for a, b in zip(scenario.fixels, plain.fixels, strict=True):
            np.testing.assert_array_equal(a.position, b.position)
            np.testing.assert_array_equal(a.normal, b.normal)
            assert a.friction == b.friction
        np.testing.assert_array_equal(scenario.problem.part.pose, plain.problem.part.pose)


@pytest.mark.parametrize('section, values, field', [
    ('execution', {'mode': 'shove'}, 'execution.mode'),
    ('execution', {'seat_tolerance': 0.0}, 'execution.seat_tolerance'),
    ('execution', {'seat_tolerance': 0.9}, 'execution.seat_tolerance'),
    ('execution', {'speed': 1}, 'execution.speed'),
    ('verify', {'rollouts': -1}, 'verify.rollouts'),
    ('verify', {'rollouts': 2.5}, 'verify.rollouts'),
    ('verify', {'rollouts': True}, 'verify.rollouts'),
    ('verify', {'pose_uncertainty': [0.1, 0.1]}, 'verify.pose_uncertainty'),
    ('verify', {'pose_uncertainty': [0.1, -0.1, 0.0]}, 'verify.pose_uncertainty[1]'),
    ('verify', {'pose_uncertainty': 'big'}, 'verify.pose_uncertainty'),
    ('verify', {'friction_uncertainty': 1.5}, 'verify.friction_uncertainty'),
    ('verify', {'friction_uncertainty': float('nan')}, 'verify.friction_uncertainty'),
    ('verify', {'candidates': 0}, 'verify.candidates'),
    ('verify', {'seed': -3}, 'verify.seed'),
    ('verify', {'threads': 0}, 'verify.threads'),
    ('verify', {'rolouts': 3}, 'verify.rolouts'),
])
def test_bad_sections_name_the_field(section, values, field):
    doc = _doc()
    doc[section] = values
    with pytest.raises(InvalidInputError) as info:
        scenario_from_dict(doc)
    assert info.value.field == field


def test_verification_needs_a_boundary():
    doc = yaml.safe_load((SCENARIOS / 'paper_example1.yaml').read_text(encoding='utf-8'))
    doc['verify'] = {'rollouts': 4}
    with pytest.raises(ScenarioError) as info:
        scenario_from_dict(doc)
    assert info.value.field == 'verify.rollouts'


# ------------------------------------------------------------------------------ statistics

@pytest.mark.parametrize('k, n', [(0, 10), (3, 10), (8, 10), (32, 32), (58, 64), (1, 1)])
def test_wilson_lower_matches_scipy(k, n):
    expected = binomtest(k, n).proportion_ci(confidence_level=0.95, method='wilson').low
    assert wilson_lower(k, n) == pytest.approx(expected, abs=1e-12)


def test_wilson_lower_without_rollouts_is_nan():
    assert math.isnan(wilson_lower(0, 0))


# --------------------------------------------------------------------- model and rollouts

def test_fixel_spheres_touch_the_part_at_the_goal_pose():
    import mujoco
    from seating_planner.execution.mujoco_model import build_mujoco_model
    for name in ('rectangle_fixels', 'curved_bspline', 'l_bracket'):
        scenario = load_scenario(SCENARIOS / f'{name}.yaml')
        part = scenario.problem.part
        built = build_mujoco_model(part.boundary, part.mass, part.inertia, scenario.fixels)
        data = mujoco.MjData(built.model)
        mujoco.mj_forward(built.model, data)     # qpos = 0: the goal pose
        mass = np.zeros((3, 3))
        mujoco.mj_fullM(built.model, data, mass)
        np.testing.assert_allclose(mass, np.diag([part.mass, part.mass, part.inertia]),
                                   rtol=1e-12)
        size = part.boundary.scale
        for geom in built.fixel_geoms:
            # distance from each fixel sphere to the part's geoms (none is farther than
            # the chord error of the outline, none overlaps)
            dist = min(mujoco.mj_geomDistance(built.model, data, geom, g, 0.1 * size, None)
                       for g in range(built.model.ngeom) if g not in built.fixel_geoms)
            assert -1e-9 * size <= dist <= 2e-4 * size, (name, geom, dist)


def test_perturbations_stay_in_bounds_keep_fixels_outside_and_repeat_for_a_seed():
    scenario = load_scenario(SCENARIOS / 'l_bracket.yaml')
    part, fixels = scenario.problem.part, scenario.fixels
    bounds = (0.01, 0.02, 0.03)
    one = draw_perturbations(part, fixels, 50, bounds, 0.2, seed=4)
    two = draw_perturbations(part, fixels, 50, bounds, 0.2, seed=4)
    other = draw_perturbations(part, fixels, 50, bounds, 0.2, seed=5)
    np.testing.assert_array_equal(one.poses, two.poses)
    assert not np.allclose(one.poses, other.poses)
    assert np.all(np.abs(one.poses - part.pose) <= np.array(bounds) + 1e-15)
    mu = np.array([f.friction for f in fixels])
    assert np.all(np.abs(one.friction / mu - 1.0) <= 0.2 + 1e-12)
    for pose in one.poses:
        c, s = math.cos(pose[2]), math.sin(pose[2])
        for f in fixels:
            local = np.array([[c, s], [-s, c]]) @ (np.asarray(f.position) - pose[:2])
            assert not part.boundary.contains(local)


def _corner_push(part):
    return PushSpec(np.array([1.5, 1.0]), np.array([-0.75, -0.66]) / np.hypot(0.75, 0.66),
                    hold_force(part))


@pytest.mark.parametrize('threads', [2, 1])
def test_rollouts_are_deterministic_for_a_seed_whatever_the_threads(threads):
    # the node rolls out on one thread (verify.threads), the library on two: same results
    scenario = load_scenario(RECTANGLE)
    part, fixels = scenario.problem.part, scenario.fixels
    specs = [_corner_push(part), PushSpec(np.array([0.0, 1.0]), np.array([0.0, -1.0]),
                                          hold_force(part))]
    runs = [verify_pushes(part, fixels, specs, 6, (0.004, 0.004, 0.003), 0.2, 'hold', 1.5e-3,
                          keep=2, seed=9, threads=n) for n in (2, threads)]
    for a, b in zip((t.stats for t in runs[0].trials), (t.stats for t in runs[1].trials)):
        assert [o.kind for o in a.outcomes] == [o.kind for o in b.outcomes]
        np.testing.assert_array_equal([o.pose for o in a.outcomes],
                                      [o.pose for o in b.outcomes])


def test_a_held_push_ends_at_rest_with_the_gaps_it_reports():
    # the independent oracle's gap computation agrees with the reported end
    sys.path.insert(0, str(ROOT / 'test'))
    import mujoco_oracle
    scenario = load_scenario(RECTANGLE)
    part, fixels = scenario.problem.part, scenario.fixels
    outcome, poses = simulate_push(part, fixels, _corner_push(part), 'hold', 1.5e-3)
    assert outcome.kind == 'seated'
    np.testing.assert_allclose(poses[-1], outcome.pose)
    gaps = mujoco_oracle.gaps(mujoco_oracle.read(RECTANGLE), outcome.pose)
    np.testing.assert_allclose(gaps, outcome.gaps, atol=1e-9)
    assert np.all(gaps <= 1.5e-3)
    assert outcome.time == pytest.approx(len(poses) * 1e-3, abs=0.3)


def test_a_jam_names_the_contacts_that_hold_and_the_open_gap():
    # pushing straight down at the middle of the top edge: the part stops on the left
    # stop and the middle floor fixel, the right floor fixel's gap open by centimetres
    sys.path.insert(0, str(ROOT / 'test'))
    import mujoco_oracle
    from seating_planner.execution.verification import describe_failure
    scenario = load_scenario(RECTANGLE)
    part, fixels = scenario.problem.part, scenario.fixels
    spec = PushSpec(np.array([0.0, 1.0]), np.array([0.0, -1.0]), hold_force(part))
    outcome, _ = simulate_push(part, fixels, spec, 'hold', 1.5e-3)
    assert outcome.kind == 'jammed'
    gaps = mujoco_oracle.gaps(mujoco_oracle.read(RECTANGLE), outcome.pose)
    closed = [i + 1 for i in range(3) if gaps[i] <= 1.5e-3]
    opened = [i + 1 for i in range(3) if gaps[i] > 1.5e-3]
    assert closed == [1, 2] and opened == [3]
    text = describe_failure([outcome], 1.5e-3)
    width = f'{gaps[2] * 1e3:.3g}'
    assert text == f'jammed: contacts 1, 2 hold, gap 3 open {width} mm (1 of 1 rollouts)'


def test_a_push_that_turns_the_part_away_has_left_the_fixture():
    from seating_planner.execution.verification import describe_failure
    scenario = load_scenario(RECTANGLE)
    part, fixels = scenario.problem.part, scenario.fixels
    spec = PushSpec(np.array([-0.9, 1.0]), np.array([0.0, -1.0]), hold_force(part))
    outcome, poses = simulate_push(part, fixels, spec, 'hold', 1.5e-3)
    assert outcome.kind == 'left'
    # it ends well away from the goal (the origin): more than twice as far, or turned
    # more than twice as much, as at the start, and no fixel touches it
    end, start = poses[-1], part.pose
    assert (np.hypot(*end[:2]) > 2 * np.hypot(*start[:2])
            or abs(end[2]) > 2 * abs(start[2]))
    sys.path.insert(0, str(ROOT / 'test'))
    import mujoco_oracle
    assert not np.any(mujoco_oracle.gaps(mujoco_oracle.read(RECTANGLE), end) <= 1.5e-3)
    assert describe_failure([outcome], 1.5e-3) == 'left the fixture (1 of 1 rollouts)'


def test_strike_pushes_report_no_force():
    scenario = load_scenario(VERIFIED / 'rectangle_fixels.yaml')
    strike = replace(scenario, execution=ExecutionConfig(mode='strike'),
                     verify=replace(scenario.verify, rollouts=4, candidates=3))
    result = Planner().plan(strike)
    assert result.verified
    for p in result.push_points:
        assert p.execution == 'strike' and np.all(np.isnan(p.force))
        if p.rollouts:
            assert 0.0 <= p.success_rate <= 1.0


# ------------------------------------------------------------------------------- planner

def test_verification_off_imports_no_mujoco():
    probe = ('import sys\n'
             'from seating_planner.planner import Planner\n'
             'from seating_planner.scenario import load_scenario\n'
             f'Planner().plan(load_scenario({str(RECTANGLE)!r}))\n'
             "print(sorted(m for m in sys.modules if m.split('.')[0] == 'mujoco'))\n")
    out = subprocess.run([sys.executable, '-c', probe], cwd=ROOT, check=True,
                         capture_output=True, text=True).stdout
    assert out.strip() == '[]'


def test_unverified_plan_is_unchanged_by_the_new_fields():
    result = Planner().plan(load_scenario(RECTANGLE))
    assert not result.verified and not result.verification_cancelled
    assert all(p.rollouts == 0 and p.outcome == '' and p.source == 'region'
               for p in result.push_points)


def test_progress_reports_and_should_stop_cancels():
    scenario = load_scenario(VERIFIED / 'rectangle_fixels.yaml')
    reports = []

    def stop():
        return len(reports) >= 1

    result = Planner().plan(scenario, progress=reports.append, should_stop=stop)
    assert result.verified and result.verification_cancelled
    assert 'cancelled' in result.message
    first = reports[0]
    assert first.rollouts_total > 0 and 0 <= first.rollouts_done < first.rollouts_total
    assert first.candidates_total > 0
    done = sum(p.rollouts for p in result.push_points)
    assert done < first.rollouts_total


def test_a_verification_stopped_before_any_rollout_says_none_was_verified():
    """The summary counts candidates that got a rollout, not those scheduled."""
    scenario = load_scenario(VERIFIED / 'rectangle_fixels.yaml')
    result = Planner().plan(scenario, should_stop=lambda: True)
    assert result.verified and result.verification_cancelled
    found = re.search(r'verified (\d+) of (\d+) candidate pushes with (\d+) MuJoCo rollouts',
                      result.message)
    assert found, result.message
    screened, candidates, rollouts = map(int, found.groups())
    assert candidates > 0 and rollouts == 0 and screened == 0, result.message
    assert all(p.rollouts == 0 for p in result.push_points)


def test_time_budget_stops_verification():
    scenario = load_scenario(VERIFIED / 'rectangle_fixels.yaml')
    tight = replace(scenario, verify=replace(scenario.verify, time_budget=0.5))
    result = Planner().plan(tight)
    assert result.time_budget_reached
    assert 'time budget' in result.message
    # stopped early: far fewer rollouts than a full verification (10 x 32 plus confirmation)
    assert sum(p.rollouts for p in result.push_points) < 10 * 32


def test_verified_plan_ranks_by_success_lower_and_fills_the_fields():
    scenario = load_scenario(VERIFIED / 'l_bracket.yaml')
    result = Planner().plan(scenario)
    assert result.verified and result.status == 'ok'
    points = result.push_points
    lowers = [p.success_lower for p in points if p.rollouts]
    assert lowers == sorted(lowers, reverse=True)
    top = points[0]
    assert top.rollouts == 64       # N, then N more on fresh draws (confirmation)
    assert top.success_lower == pytest.approx(
        wilson_lower(round(top.success_rate * 64), 64))
    assert top.execution == 'hold' and top.hold_time > 0
    np.testing.assert_allclose(np.linalg.norm(top.force), hold_force(scenario.problem.part))
    np.testing.assert_allclose(top.force / np.linalg.norm(top.force), top.direction)
    assert top.source == 'notch'        # the bracket's inner corner: a reflex vertex
    assert {p.source for p in points} - {'region', 'boundary', 'vertex', 'notch'} == set()


def test_too_few_rollouts_to_show_a_robust_push_says_so():
    # with one rollout (and one more to confirm) the Wilson bound of a push that always
    # seats is 0.34 < 0.5: no push can be shown robust, and the plan says so plainly
    scenario = load_scenario(VERIFIED / 'l_bracket.yaml')
    few = replace(scenario, verify=replace(scenario.verify, rollouts=1, candidates=2))
    result = Planner().plan(few)
    assert result.verified and result.status == 'no_robust_push'
    assert 'no robust push: the best seats in' in result.message
    top = result.push_points[0]
    assert top.rollouts <= 2 and top.success_lower < 0.5
    assert f'{top.success_lower:.2f} < 0.5' in result.message


def test_json_has_the_verification_fields(tmp_path, capsys):
    import json
    from seating_planner.cli import main
    doc = yaml.safe_load((VERIFIED / 'rectangle_fixels.yaml').read_text(encoding='utf-8'))
    doc['verify'].update(rollouts=4, candidates=2)
    path = tmp_path / 'few.yaml'
    path.write_text(yaml.safe_dump(doc), encoding='utf-8')
    assert main(['plan', str(path), '--json']) == 0
    out = json.loads(capsys.readouterr().out)
    assert out['verified'] is True and out['verification_cancelled'] is False
    top = out['push_points'][0]
    for key in ('execution', 'force', 'hold_time', 'success_rate', 'success_lower',
                'rollouts', 'outcome', 'source'):
        assert key in top
    assert top['execution'] == 'hold' and len(top['force']) == 2
    assert top['rollouts'] >= 4 and 0.0 <= top['success_rate'] <= 1.0
    unverified = [p for p in out['push_points'] if p['rollouts'] == 0]
    assert all(p['success_rate'] is None and p['outcome'] == '' for p in unverified)


def test_outline_gaps_agree_with_the_exact_geometry():
    # the engine's vectorised gaps against the modelled outline, checked against the
    # project's exact ray casting: equal on polygons, within the chord error on a B-spline
    from seating_planner.execution.mujoco_model import outline, outline_gaps
    from seating_planner.dynamics.rigid_multistep import fixel_state
    rng = np.random.default_rng(3)
    for name, atol in (('rectangle_fixels', 1e-12), ('l_bracket', 1e-12),
                       ('curved_bspline', 1e-4)):
        scenario = load_scenario(SCENARIOS / f'{name}.yaml')
        boundary = scenario.problem.part.boundary
        positions = np.array([f.position for f in scenario.fixels])
        normals = np.array([f.normal for f in scenario.fixels])
        for _ in range(50):
            pose = scenario.problem.part.pose + rng.uniform(-0.05, 0.05, 3)
            expected = fixel_state(boundary, pose, scenario.fixels).gaps
            got = outline_gaps(outline(boundary), pose, positions, normals)
            np.testing.assert_allclose(got, expected, atol=atol)


def test_a_push_below_ninety_percent_is_not_robust(monkeypatch):
    # 28 of 32 (0.875, lower bound 0.72): an honest rate, not one a sensorless cell can rely
    # on; 29 of 32 (0.906, lower bound 0.76) is robust
    from seating_planner.execution import verified_plan
    scenario = load_scenario(VERIFIED / 'l_bracket.yaml')
    plan = verified_plan.verify_plan

    def rated(seated):
        def fake(scenario, points, fixels, **kwargs):
            out = plan(replace(scenario, verify=replace(scenario.verify, rollouts=1,
                                                        candidates=1)), points, fixels,
                       **kwargs)
            top = replace(out.points[0], success_rate=seated / 32, rollouts=32,
                          success_lower=wilson_lower(seated, 32))
            return replace(out, points=(top,) + out.points[1:])
        return fake
    monkeypatch.setattr(verified_plan, 'verify_plan', rated(28))
    result = Planner().plan(scenario)
    assert result.status == 'no_robust_push', result.message
    assert 'the best seats in 88% of 32 rollouts (95 % lower bound 0.72; a robust push ' \
        'seats in at least 90%)' in result.message
    monkeypatch.setattr(verified_plan, 'verify_plan', rated(29))
    result = Planner().plan(scenario)
    assert result.status == 'ok', result.message
