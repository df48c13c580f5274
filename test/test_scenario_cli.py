"""Scenario loading, model validation and the command line: answers and one-line errors."""

import dataclasses
import json
import os
from pathlib import Path
import re
import subprocess
import sys

import numpy as np
from problems import EXAMPLE2_MINUS_KINV_A, ROOT, SCENARIOS
import pytest
from seating_planner.cli import main
from seating_planner.dynamics.model import Contact, Part, Problem
from seating_planner.errors import (DegenerateFixtureError, GeometryError, InvalidInputError,
                                    ScenarioError)
from seating_planner.scenario import load_scenario, scenario_from_dict
import yaml

EXAMPLE2 = SCENARIOS / 'paper_example2.yaml'


def _example2_dict() -> dict:
    return yaml.safe_load(EXAMPLE2.read_text())


def test_shipped_paper_scenarios_load():
    ex2 = load_scenario(EXAMPLE2)
    assert ex2.problem.n_contacts == 3
    assert [c.gap for c in ex2.problem.contacts] == [0.10, 0.05, 0.20]
    ex1 = load_scenario(SCENARIOS / 'paper_example1.yaml')
    assert ex1.problem.part.kind == 'point' and ex1.problem.part.dof == 2


def test_cli_json_example2(capsys):
    assert main(['plan', str(EXAMPLE2), '--json']) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc['status'] == 'ok'
    np.testing.assert_allclose(doc['paper_form']['minus_Kinv_a'], EXAMPLE2_MINUS_KINV_A,
                               atol=5e-5)
    assert len(doc['seating_set']['A']) == len(doc['seating_set']['b']) == 3
    np.testing.assert_allclose(doc['seating_set']['apex'], [-0.1, -0.05, -0.15], atol=1e-12)
    assert len(doc['seating_set']['generators']) == 3
    assert doc['stable_seating_set']['empty'] is False
    np.testing.assert_allclose(doc['min_effort_impulse'], [-0.1, -0.05, -0.15], atol=1e-7)
    assert doc['paper_form']['rows'][3] == 'p_n(1)'


def test_cli_summary_example1(capsys):
    assert main(['plan', str(SCENARIOS / 'paper_example1.yaml')]) == 0
    out = capsys.readouterr().out
    assert 'apex        (-0.2000, -0.1000)' in out


def _write(tmp_path: Path, data) -> Path:
    path = tmp_path / 'scenario.yaml'
    path.write_text(data if isinstance(data, str) else yaml.safe_dump(data))
    return path


def _mutate(path_keys, value):
    data = _example2_dict()
    target = data
    for key in path_keys[:-1]:
        target = target[key]
    if value is KeyError:
        del target[path_keys[-1]]
    else:
        target[path_keys[-1]] = value
    return data


BAD_INPUTS = [
    (('part', 'mass'), 0.0, 'part.mass'),
    (('part', 'mass'), float('nan'), 'part.mass'),
    (('part', 'inertia'), -1.0, 'part.inertia'),
    (('time_step',), 0.0, 'time_step'),
    (('time_step',), float('inf'), 'time_step'),
    (('part', 'velocity'), [0.0, 0.0], 'part.velocity'),
    (('part', 'velocity'), [0.0, float('nan'), 0.0], 'part.velocity'),
    (('contacts', 1, 'normal'), [0.0, 2.0], 'contacts[1].normal'),
    (('contacts', 1, 'normal'), [0.0, 0.0], 'contacts[1].normal'),
    (('contacts', 0, 'friction'), -0.1, 'contacts[0].friction'),
    (('contacts', 2, 'gap'), -0.01, 'contacts[2].gap'),
    (('contacts', 2, 'point'), [1.0, 2.0, 3.0], 'contacts[2].point'),
    (('contacts', 2, 'colour'), 'red', 'contacts[2].colour'),
    (('contacts', 2, 'gap'), KeyError, 'contacts[2].gap'),
    (('part', 'mass'), 'heavy', 'part.mass'),
    (('pusher',), {'friction': -1.0}, 'pusher.friction'),
    (('push_region',), {'resolution': 0.0}, 'push_region.resolution'),
    (('push_region',), {'max_push_points': 0}, 'push_region.max_push_points'),
    (('wobble',), 1, 'wobble'),
]


@pytest.mark.parametrize('keys, value, field', BAD_INPUTS)
def test_bad_scenario_values_name_the_field(keys, value, field):
    with pytest.raises(InvalidInputError) as info:
        scenario_from_dict(_mutate(keys, value))
    assert info.value.field == field
    assert field in str(info.value)


def test_contacts_count_must_match_degrees_of_freedom():
    data = _example2_dict()
    data['contacts'] = data['contacts'][:2]
    with pytest.raises(InvalidInputError, match='exactly 3 contacts'):
        scenario_from_dict(data)


def test_singular_fixture_from_yaml_is_degenerate():
    data = _example2_dict()
    for c in data['contacts']:
        c['normal'] = [0.0, 1.0]
    with pytest.raises(DegenerateFixtureError):
        from seating_planner.planner import plan
        plan(scenario_from_dict(data))


def test_empty_and_broken_files(tmp_path):
    with pytest.raises(ScenarioError, match='empty'):
        load_scenario(_write(tmp_path, ''))
    with pytest.raises(ScenarioError, match='not valid YAML'):
        load_scenario(_write(tmp_path, 'part: [1, 2\n'))
    with pytest.raises(ScenarioError, match='cannot read'):
        load_scenario(tmp_path / 'missing.yaml')
    with pytest.raises(ScenarioError, match='expected a mapping'):
        load_scenario(_write(tmp_path, '- 1\n- 2\n'))


def test_model_rejects_wrong_shapes_directly():
    with pytest.raises(InvalidInputError, match='contact.normal'):
        Contact((0.0, 0.0), (1.0, 0.0, 0.0), 0.0, 0.0)
    with pytest.raises(InvalidInputError, match='part.kind'):
        Part(1.0, 1.0, kind='rigid')
    with pytest.raises(InvalidInputError, match='contacts'):
        Problem(Part(1.0, 1.0), [Contact((0, 0), (1, 0))] * 4)
    with pytest.raises(InvalidInputError, match='part.inertia'):
        Part(1.0, 1.0, velocity=(0, 0), kind='point')
    for velocity in (0.5, [[1.0, 2.0], [3.0]]):
        with pytest.raises(InvalidInputError, match='part.velocity'):
            Part(1.0, None, velocity=velocity, kind='point')


def test_fixels_without_boundary_is_an_error():
    data = _example2_dict()
    del data['part']['boundary']
    data['fixels'] = [{'position': c['point'], 'normal': c['normal'], 'friction': 0.1}
                      for c in data.pop('contacts')]
    with pytest.raises(GeometryError, match='part.boundary'):
        scenario_from_dict(data)


def _run_cli(*args):
    env = dict(os.environ)
    return subprocess.run([sys.executable, '-m', 'seating_planner.cli', *args],
                          capture_output=True, text=True, env=env, cwd=ROOT, timeout=120)


def test_cli_bad_input_exits_2_with_one_line(tmp_path):
    path = _write(tmp_path, _mutate(('contacts', 1, 'normal'), [0.0, 2.0]))
    proc = _run_cli('plan', str(path))
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert 'contacts[1].normal' in lines[0]
    assert 'Traceback' not in proc.stderr
    proc = _run_cli('plan', str(path), '--json')
    assert proc.returncode == 2
    assert json.loads(proc.stdout)['status'] == 'invalid_input'


def test_cli_missing_file_exits_2(tmp_path):
    proc = _run_cli('plan', str(tmp_path / 'nope.yaml'))
    assert proc.returncode == 2
    assert 'cannot read' in proc.stderr and 'Traceback' not in proc.stderr


@pytest.mark.slow
def test_verify_reports_both_simulations_and_writes_an_animation(tmp_path, capsys):
    gif = tmp_path / 'motion.gif'
    code = main(['verify', str(SCENARIOS / 'l_bracket.yaml'), '--push', '1', '--substeps', '40',
                 '--engine', 'multistep', '--animate', str(gif)])
    out = capsys.readouterr().out
    assert code in (0, 3)
    assert ('NOT seated' in out.split('multi-step')[1]) == (code == 3)
    assert 'one-step model (eq 16): seated' in out
    assert gif.read_bytes()[:6] in (b'GIF87a', b'GIF89a')


def test_verify_in_mujoco_prints_the_outcome_and_animates_the_held_push(tmp_path, capsys):
    gif = tmp_path / 'held.gif'
    code = main(['verify', str(SCENARIOS / 'verified_small' / 'rectangle_fixels.yaml'),
                 '--animate', str(gif)])
    out = capsys.readouterr().out
    assert 'claimed: seats in' in out
    line = next(t for t in out.splitlines() if 'MuJoCo (hold' in t)
    assert ('NOT seated' in line) == (code == 3)
    assert code == 0 and 'seated and at rest' in line
    assert gif.read_bytes()[:6] in (b'GIF87a', b'GIF89a')


def test_verify_in_mujoco_explains_a_failure(capsys):
    # today's third push on the bracket, held from the start pose, in MuJoCo
    code = main(['verify', str(SCENARIOS / 'l_bracket.yaml'), '--push', '3'])
    out = capsys.readouterr().out
    line = next(t for t in out.splitlines() if 'MuJoCo (hold' in t)
    assert code == 3
    assert 'NOT seated: jammed: contacts 2, 3 hold, gap 1 open' in line
    gap = float(line.split('end gaps (')[1].split(',')[0])
    assert gap > 0.00125       # the open gap it names is open beyond the tolerance


@pytest.mark.slow
def test_verify_replays_a_claim_on_the_draws_it_was_claimed_on(capsys):
    # the bracket's second verified push (issue 19: its claim once belonged to another push)
    code = main(['verify', str(SCENARIOS / 'verified_small' / 'l_bracket.yaml'), '--push', '2',
                 '--replay'])
    out = capsys.readouterr().out
    claim = re.search(r'claimed: seats in (\d+) of (\d+) perturbed rollouts', out)
    assert claim, out
    seated, n = claim.groups()
    assert f'on the first {n} draws of verify.seed 0: start pose' in out
    assert f'{seated} of {n} seated, the same as claimed' in out
    assert code in (0, 3)


def test_verify_replay_says_when_a_claim_does_not_reproduce(monkeypatch, capsys):
    # a plan whose top claim is not its push's own: the replay exits 4 and says so
    from seating_planner import cli

    real = cli.Planner.plan

    def doctored(self, scenario, *args, **kwargs):
        result = real(self, scenario, *args, **kwargs)
        top = result.push_points[0]
        wrong = dataclasses.replace(top, success_rate=top.success_rate - 0.5)
        return dataclasses.replace(result, push_points=(wrong,) + result.push_points[1:])

    monkeypatch.setattr(cli.Planner, 'plan', doctored)
    code = main(['verify', str(SCENARIOS / 'verified_small' / 'rectangle_fixels.yaml'),
                 '--replay'])
    out = capsys.readouterr().out
    assert code == 4
    assert 'NOT the claimed' in out


@pytest.mark.parametrize('extra', [[], ['--engine', 'multistep']])
def test_verify_replay_needs_a_verified_push_in_mujoco(extra, capsys):
    assert main(['verify', str(SCENARIOS / 'rectangle_fixels.yaml'), '--replay'] + extra) == 2
    assert '--replay' in capsys.readouterr().err


@pytest.mark.slow
def test_verify_and_plot_draw_the_robots_tip(tmp_path, capsys):
    # the shipped verified rectangle: a round tip under a real cell's errors
    path = SCENARIOS / 'verified' / 'rectangle_fixels.yaml'
    gif, png = tmp_path / 'tip.gif', tmp_path / 'plan.png'
    code = main(['verify', str(path), '--animate', str(gif)])
    out = capsys.readouterr().out
    assert code in (0, 3)
    assert 'round tip, radius 15 mm along the line from' in out
    assert 'pusher friction +-30%' in out
    assert gif.read_bytes()[:6] in (b'GIF87a', b'GIF89a')
    assert main(['plan', str(path), '--plot', str(png)]) == 0
    out = capsys.readouterr().out
    assert 'Verified pushes (hold, round tip, radius 15 mm;' in out
    assert png.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'


def test_verify_rejects_a_push_index_out_of_range(capsys):
    assert main(['verify', str(SCENARIOS / 'l_bracket.yaml'), '--push', '99']) == 2
    assert '--push' in capsys.readouterr().err


def test_cli_output_into_a_closed_pipe_ends_quietly():
    # stdout is a pipe whose reader is already gone: the first write fails (EPIPE)
    read_end, write_end = os.pipe()
    os.close(read_end)
    try:
        proc = subprocess.run(
            [sys.executable, '-m', 'seating_planner.cli', 'plan', '--json', str(EXAMPLE2)],
            stdout=write_end, stderr=subprocess.PIPE, text=True, cwd=ROOT, timeout=120)
    finally:
        os.close(write_end)
    assert proc.returncode == 1
    assert proc.stderr == ''


ISSUE10_FIXTURE = """time_step: 0.1
part: {mass: 1.0, inertia: 0.01, velocity: [0.0, 0.0, 0.0]}
contacts:
  - {point: [-0.1, 0.0], normal: [1.0, 0.0], gap: GAP, friction: MU}
  - {point: [0.0, -0.1], normal: [0.0, 1.0], gap: GAP, friction: MU}
  - {point: [0.08, 0.06], normal: [-0.6, -0.8], gap: GAP, friction: MU}
"""


@pytest.mark.parametrize('mu, closure', [(0.1, False), (0.2, True), (1.0, True)])
def test_cli_plans_a_fixture_in_force_closure(tmp_path, capsys, mu, closure):
    # Issue 10: from friction 0.2 on the seated friction cones span R^3; this used to exit 2
    # with 'the cone has no facet: it is the whole space'.
    path = tmp_path / 'fixture.yaml'
    path.write_text(ISSUE10_FIXTURE.replace('GAP', '0.002').replace('MU', str(mu)))
    assert main(['plan', str(path), '--json']) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc['status'] == 'ok' and doc['force_closure'] is closure
    assert (doc['frictional_stable_seating_set'] == doc['seating_set']) is closure
    assert doc['seating_set']['pointed'] and not doc['seating_set']['whole_space']
    assert main(['plan', str(path)]) == 0
    assert ('force closure: the friction cones balance every wrench' in
            capsys.readouterr().out) is closure


def test_cli_plans_a_seated_part_whose_seating_set_is_the_whole_space(tmp_path, capsys):
    path = tmp_path / 'seated.yaml'
    path.write_text(ISSUE10_FIXTURE.replace('GAP', '0.0').replace('MU', '2.0'))
    assert main(['plan', str(path), '--json']) == 0
    doc = json.loads(capsys.readouterr().out)
    s = doc['seating_set']
    assert doc['status'] == 'ok' and s['whole_space'] and not s['pointed']
    assert s['A'] == [] and s['apex'] == [0.0, 0.0, 0.0] and len(s['generators']) == 6
    assert doc['min_effort_impulse'] == [0.0, 0.0, 0.0] and doc['min_effort_cost'] == 0.0
    assert main(['plan', str(path)]) == 0
    assert 'seating set with 0 facets' in capsys.readouterr().out


@pytest.mark.parametrize('name, size', [('curved_bspline.yaml', (1100, 1000)),
                                        ('paper_example1.yaml', (1100, 500))])
def test_plot_writes_a_png_of_the_documented_layout(tmp_path, name, size):
    """``--plot`` writes the README picture: two rows for a body, one row for a point."""
    from matplotlib import image
    out = tmp_path / 'plan.png'
    assert main(['plan', str(SCENARIOS / name), '--plot', str(out)]) == 0
    height, width = image.imread(out).shape[:2]
    assert (width, height) == size


def test_a_plan_without_the_frictional_stable_set_reports_and_serialises():
    """The node's lean planner leaves the frictional stable set out: JSON null, one line."""
    from seating_planner.cli import format_summary, plan_to_dict
    from seating_planner.planner import Planner
    scenario = load_scenario(ROOT / 'config' / 'scenarios' / 'curved_bspline.yaml')
    lean = Planner(frictional_stability=False).plan(scenario)
    full = Planner().plan(scenario)
    doc = json.loads(json.dumps(plan_to_dict(lean)))
    assert doc['frictional_stable_seating_set'] is None
    assert doc['seating_set'] == json.loads(json.dumps(plan_to_dict(full)))['seating_set']
    assert json.loads(json.dumps(plan_to_dict(full)))['frictional_stable_seating_set']
    text = format_summary(lean)
    assert 'Stable seating set (frictional)\n  not computed' in text
