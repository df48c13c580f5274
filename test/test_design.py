"""Fixture design (seating_planner.design): sites, fixel sets, pruning, engines, CLI."""

import copy
import json
from pathlib import Path

import numpy as np
import pytest
from seating_planner import ScenarioError
from seating_planner.design.engines import make_engine
from seating_planner.design.enumerate import count_sets, fixel_sets, locates
from seating_planner.design.report import design_to_dict, ranking
from seating_planner.design.search import design_fixtures, load_design
from seating_planner.design.sites import admissible_sites
from seating_planner.design.spec import parse_design
from seating_planner.input.scenario import scenario_from_dict
from seating_planner.planner import Planner

ROOT = Path(__file__).resolve().parents[1]
DESIGNS = ROOT / 'config' / 'designs'

SQUARE = [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]]


def square_doc(**design):
    """Return a design document of a 2 m square on a plate of pitch 0.55 (25 holes)."""
    plate = {'pitch': 0.55, 'pin_radius': 0.1, 'extent': [[-1.1, -1.1], [1.1, 1.1]],
             'tolerance': 0.01}
    plate.update(design.pop('plate', {}))
    return {
        'name': 'square', 'time_step': 1.0,
        'part': {'mass': 1.0, 'inertia': 0.6667, 'velocity': [0.0, 0.0, 0.0],
                 'pose': [0.03, 0.04, -0.03],
                 'boundary': {'kind': 'polygon', 'points': SQUARE}},
        'pusher': {'friction': 0.1, 'tip': {'shape': 'round'}},
        'push_region': {'resolution': 0.02, 'max_push_points': 5},
        'execution': {'mode': 'hold', 'seat_tolerance': 0.001},
        'verify': {'rollouts': 8, 'pose_uncertainty': [0.01, 0.01, 0.01],
                   'friction_uncertainty': 0.3, 'pusher_friction_uncertainty': 0.3,
                   'candidates': 2, 'seed': 0},
        'design': {'fixels': 3, 'friction': 0.1, 'plate': plate, **design}}


def square_sites(tolerance=0.01):
    """Return the square's sites and hole counts on its plate."""
    from seating_planner import Boundary
    doc = square_doc(plate={'tolerance': tolerance})
    boundary = Boundary(kind='polygon', points=SQUARE)
    spec = parse_design(doc['design'], boundary.scale)
    return boundary, admissible_sites(boundary, spec.holes, spec.pin_radius, spec.tolerance)


def test_square_sites_by_hand():
    # Holes at -1.1, -0.55, 0, 0.55, 1.1 in x and y.  The 9 with |x|, |y| <= 0.55 are in the
    # part; on each side the 3 holes 0.1 from the edge at -0.55, 0, 0.55 are sites; the 4
    # plate corners are 0.141 from the part's corners: too far for a pin of 0.1 + 0.01.
    _, (sites, counts) = square_sites()
    assert counts == {'holes': 25, 'inside': 9, 'intersects': 0, 'far': 4, 'corner': 0,
                      'sites': 12}
    holes = {tuple(np.round(s.hole, 9)) for s in sites}
    expected = {(x, y) for x in (-1.1, 1.1) for y in (-0.55, 0.0, 0.55)} | \
        {(x, y) for y in (-1.1, 1.1) for x in (-0.55, 0.0, 0.55)}
    assert holes == expected
    for s in sites:
        assert s.radius == pytest.approx(0.1, abs=1e-12)
        # the normal points from the pin into the part, the contact is on the edge
        assert np.dot(s.normal, np.asarray(s.contact) - s.hole) > 0
        assert max(abs(s.contact[0]), abs(s.contact[1])) == pytest.approx(1.0, abs=1e-12)
        fixel = s.fixel(0.2)
        assert fixel['friction'] == 0.2
        # the fixel is 1 um outside the outline, towards the pin
        assert np.linalg.norm(np.asarray(fixel['position']) - s.contact) == \
            pytest.approx(1e-6, rel=1e-6)


def test_corner_and_intersecting_holes():
    # With a tolerance of 0.05 the plate's corner holes (0.141 from a corner) touch only a
    # corner of the part: excluded as 'corner'.
    _, (sites, counts) = square_sites(tolerance=0.05)
    assert counts['corner'] == 4 and counts['sites'] == 12
    from seating_planner import Boundary
    boundary = Boundary(kind='polygon', points=SQUARE)
    sites, counts = admissible_sites(boundary, [[-1.05, 0.0], [-1.1, 0.3], [0.0, 0.0]], 0.1,
                                     0.01)
    assert counts == {'holes': 3, 'inside': 1, 'intersects': 1, 'far': 0, 'corner': 0,
                      'sites': 1}
    assert sites[0].hole == (-1.1, 0.3) and sites[0].normal == pytest.approx((1.0, 0.0))


def test_bspline_sites_touch_the_curve():
    doc = load_design(DESIGNS / 'curved_bspline.yaml')
    from seating_planner import Boundary
    b = doc['part']['boundary']
    boundary = Boundary(kind=b['kind'], points=b['points'])
    spec = parse_design(doc['design'], boundary.scale)
    sites, counts = admissible_sites(boundary, spec.holes, spec.pin_radius, spec.tolerance)
    assert counts['sites'] == len(sites) > 10
    dense = boundary.polyline(4096)[:-1]
    for s in sites:
        on = boundary.evaluate(s.segment, s.tau)[0]
        assert np.allclose(on, s.contact, atol=1e-12)
        nearest = np.min(np.linalg.norm(dense - s.hole, axis=1))
        assert s.radius <= nearest + 1e-9 and nearest - s.radius < 1e-5
        assert spec.pin_radius <= s.radius <= spec.pin_radius + spec.tolerance + 1e-12


def test_fixel_sets_and_the_rank_test():
    boundary, (sites, _) = square_sites()
    assert count_sets(12, 3) == 220 == len(list(fixel_sets(12, 3)))
    degenerate = [ids for ids in fixel_sets(12, 3)
                  if not locates([sites[i] for i in ids], boundary.scale)]
    # By hand: 3 pins whose normals are all along x (20 of the 6 x-sites) or all along y
    # (20); and a pin pair facing each other on one line (3 such pairs per axis) with any
    # of the 6 pins of the other axis (36).
    assert len(degenerate) == 76


def test_one_step_stage_counts_every_set():
    result = design_fixtures(square_doc(screen=0))
    st = design_to_dict(result)
    assert st['stages']['fixel_sets'] == 220 and st['stages']['located'] == 144
    rejected = st['rejected']
    assert rejected['degenerate']['count'] == 76
    total = sum(entry['count'] for entry in rejected.values())
    assert total == 220 and st['designs'] == []
    assert st['stages']['one_step_passed'] == rejected['not_screened']['count']
    assert set(rejected) <= {'pins_overlap', 'degenerate', 'blocks_start', 'no_seating_set',
                             'not_stable',
                             'no_reachable_push', 'not_screened'}
    # every reason comes with a message and example site sets
    for entry in rejected.values():
        assert entry['message'] and entry['fixtures']
    json.dumps(st, allow_nan=False)


def test_serial_and_process_pool_agree_on_the_one_step_stage():
    doc = square_doc(screen=0)
    serial = design_fixtures(copy.deepcopy(doc))
    engine = make_engine('process', 2)
    try:
        pooled = design_fixtures(copy.deepcopy(doc), engine)
    finally:
        engine.close()
    assert pooled.rejected == serial.rejected and pooled.stages == serial.stages


@pytest.mark.parametrize('change, field', [
    (lambda d: d['design']['plate'].update(pitch=-1), 'design.plate.pitch'),
    (lambda d: d['design']['plate'].update(pitch='fine'), 'design.plate.pitch'),
    (lambda d: d['design']['plate'].update(pitch=1e-3, pin_radius=1e-4), 'design.plate.pitch'),
    (lambda d: d['design']['plate'].update(pin_radius=0.3), 'design.plate.pin_radius'),
    (lambda d: d['design']['plate'].pop('extent'), 'design.plate.extent'),
    (lambda d: d['design']['plate'].update(extent=[[1, 1], [0, 0]]), 'design.plate.extent'),
    (lambda d: d['design']['plate'].update(holes=3), 'design.plate.holes'),
    (lambda d: d['design'].update(fixels=2), 'design.fixels'),
    (lambda d: d['design'].update(sites=[[0, 0]]), 'design.plate'),
    (lambda d: d['design'].pop('plate'), 'design.plate'),
    (lambda d: d['design'].update(screen=-1), 'design.screen'),
    (lambda d: d['design'].update(max_fixtures=10), 'design.max_fixtures'),
    (lambda d: d.pop('design'), 'design'),
    (lambda d: d.update(fixels=[]), 'fixels'),
    (lambda d: d['verify'].update(rollouts=0), 'verify.rollouts'),
    (lambda d: d['part']['boundary'].update(kind='circle'), 'part.boundary.kind'),
])
def test_bad_design_input_names_the_field(change, field):
    doc = square_doc()
    change(doc)
    with pytest.raises(ScenarioError if field != 'part.boundary.kind' else Exception) as err:
        design_fixtures(doc)
    assert getattr(err.value, 'field', None) == field, str(err.value)


def test_sites_list_instead_of_a_plate():
    doc = square_doc(screen=0)
    del doc['design']['plate']
    doc['design']['sites'] = {'pin_radius': 0.1,
                              'points': [[-1.1, 0.5], [0.0, -1.1], [0.5, -1.1], [0.0, 0.0]]}
    result = design_fixtures(doc)
    assert result.stages['holes']['sites'] == 3 and result.stages['holes']['inside'] == 1
    assert result.stages['fixel_sets'] == 1 and result.stages['located'] == 1


def test_cli_bad_input_one_line(tmp_path, capsys):
    from seating_planner.cli import main
    doc = square_doc()
    doc['design']['plate']['pitch'] = 0
    path = tmp_path / 'bad.yaml'
    import yaml
    path.write_text(yaml.safe_dump(doc))
    assert main(['design', str(path), '--engine', 'serial']) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and 'design.plate.pitch' in err[0]


def _small_run_doc():
    """
    Return the shipped rectangle on 5 allowed sites: 2 fixtures screened, 1 verified in full.

    The sites are the shipped fixture's pins (radius 0.05, 1 um off the outline) and two
    alternatives; 2 rollouts a push (the figures are poor, the test is of their identity).
    """
    doc = load_design(DESIGNS / 'rectangle_fixels.yaml')
    doc['verify'].update(rollouts=2, candidates=1)
    doc['design'] = {'fixels': 3, 'friction': 0.1, 'screen': 2, 'screen_rollouts': 2,
                     'verify_top': 1,
                     'sites': {'pin_radius': 0.05, 'points': [
                         [-1.05, 0.0], [0.0, -1.05], [1.0, -1.05], [-1.05, 0.5],
                         [0.5, -1.05]]}}
    return doc


@pytest.mark.slow
def test_ray_and_process_pool_rank_identically_and_the_json_plans():
    pytest.importorskip('ray', reason='Ray is not installed')
    doc = _small_run_doc()
    engine = make_engine('process', 2)
    try:
        pooled = design_fixtures(copy.deepcopy(doc), engine)
    finally:
        engine.close()
    try:
        engine = make_engine('ray', 2)
        rayed = design_fixtures(copy.deepcopy(doc), engine)
    except Exception as exc:  # noqa: B902 - Ray cannot start in every sandbox
        if 'ray' in type(exc).__module__:
            pytest.skip(f'local Ray could not start: {exc}')
        raise
    finally:
        engine.close()
    assert rayed.engine == 'ray' and pooled.engine == 'process'
    assert ranking(rayed) == ranking(pooled) and ranking(pooled)
    assert rayed.rejected == pooled.rejected
    out = json.loads(json.dumps(design_to_dict(pooled), allow_nan=False))
    assert set(out) >= {'designs', 'rejected'}
    design = out['designs'][0]
    assert {'scenario', 'push_points', 'pins', 'sites', 'status'} <= set(design)
    scenario = scenario_from_dict(design['scenario'])
    assert len(scenario.fixels) == 3
    # the scenario as printed plans to the claimed top push, bit for bit
    top = Planner().plan(scenario).push_points[0]
    claim = design['push_points'][0]
    assert list(top.position) == claim['position'] and list(top.direction) == \
        claim['direction']
    assert (top.success_rate, top.rollouts) == (claim['success_rate'], claim['rollouts'])


@pytest.mark.slow
def test_l_bracket_round_tip_design_seats_in_the_independent_oracle(tmp_path):
    import sys
    sys.path.insert(0, str(ROOT / 'test'))
    import mujoco_oracle
    import yaml
    doc = load_design(DESIGNS / 'l_bracket.yaml')
    doc['design'].update(screen=2, verify_top=1)
    assert doc['pusher']['tip']['shape'] == 'round'
    engine = make_engine('process', 2)
    try:
        result = design_fixtures(doc, engine)
    finally:
        engine.close()
    best = result.designs[0]
    assert best['status'] == 'ok', best['message']
    top = best['push_points'][0]
    path = tmp_path / 'design.yaml'
    path.write_text(yaml.safe_dump(best['scenario']))
    size = max(abs(v) for p in doc['part']['boundary']['points'] for v in p)
    rate = mujoco_oracle.seat_rate_tip(
        path, top['position'], top['direction'], float(np.linalg.norm(top['force'])),
        {'shape': 'round', 'radius': 0.01 * size}, rollouts=64,
        pusher_friction_uncertainty=doc['verify']['pusher_friction_uncertainty'])
    assert top['success_rate'] >= 0.9 and rate >= 0.9, (top, rate)


def test_engine_choice_and_fallback(monkeypatch):
    from seating_planner import InvalidInputError
    from seating_planner.design import engines
    monkeypatch.setattr(engines, 'ray_available', lambda: False)
    assert make_engine('auto').name == 'process'      # no Ray: the process pool
    with pytest.raises(InvalidInputError) as err:
        make_engine('ray')
    assert err.value.field == 'engine'
    with pytest.raises(InvalidInputError) as err:
        make_engine('process', address='auto')
    assert err.value.field == 'engine'
    with pytest.raises(InvalidInputError) as err:
        make_engine('spark')
    assert err.value.field == 'engine'
    monkeypatch.setattr(engines, 'ray_available', lambda: True)
    assert make_engine('auto').name == 'ray'          # not started until used


@pytest.mark.slow
def test_cli_design_prints_plots_and_its_json_plans(tmp_path, capsys, monkeypatch):
    # The whole command on the shipped rectangle's 5 sites (2 fixtures screened, 1
    # verified at 2 rollouts a push): the text summary, the picture, and the JSON whose
    # scenario plans to the same top push.  The second run reuses the first's search.
    import yaml
    from seating_planner.cli import main
    from seating_planner.design import search
    searched = []

    def once(*args, **kwargs):
        if not searched:
            searched.append(design_fixtures(*args, **kwargs))
        return searched[0]
    monkeypatch.setattr(search, 'design_fixtures', once)
    doc = _small_run_doc()
    path = tmp_path / 'rectangle.yaml'
    path.write_text(yaml.safe_dump(doc))
    picture = tmp_path / 'designs.png'
    code = main(['design', str(path), '--engine', 'serial', '--quiet', '--plot', str(picture)])
    text = capsys.readouterr().out
    assert code in (0, 3), text                         # 3: the top push is not robust
    assert text.startswith(f'design {doc["name"]}: 1 fixtures verified (serial, 1 workers')
    assert '#1 fixture' in text and 'pin at (' in text and 'rejected:' in text
    import matplotlib.image
    image = matplotlib.image.imread(picture)
    assert image.ndim == 3 and min(image.shape[:2]) > 200 and image.std() > 0.01
    assert main(['design', str(path), '--engine', 'serial', '--quiet', '--json']) == code
    out = json.loads(capsys.readouterr().out)
    design = out['designs'][0]
    assert design['rank'] == 1 and len(design['pins']) == 3
    assert set(out['rejected']) <= {'degenerate', 'pins_overlap', 'blocks_start',
                                    'no_seating_set', 'not_stable', 'no_reachable_push',
                                    'jams', 'not_robust', 'outranked', 'not_screened'}
    plan = Planner().plan(scenario_from_dict(design['scenario']))
    assert list(plan.push_points[0].position) == design['push_points'][0]['position']
    # the lazy public names of the subpackage
    import seating_planner.design as design_package
    assert design_package.make_engine is make_engine
    with pytest.raises(AttributeError):
        design_package.no_such_name
