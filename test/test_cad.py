"""
Parts and fixtures from CAD drawings (issue 23): DXF and SVG read, mass properties, pins.

The mass-property oracle is shapely on a fine sampling that the tests make themselves
(area and centroid), and a triangulation of it for the polar moment: it shares no code
with the library's Green's-theorem integrals.
"""

import json
import math
from pathlib import Path

import ezdxf
import numpy as np
from problems import ROOT, SCENARIOS
import pytest
from seating_planner.cli import main
from seating_planner.errors import GeometryError, ScenarioError
from seating_planner.input.cad import read_outline, read_pins
from seating_planner.planner import Planner
from seating_planner.scenario import load_scenario, scenario_from_dict
import shapely
from shapely.geometry import Polygon
import yaml

PARTS = ROOT / 'config' / 'parts'
#: Samples per full turn of the oracle's circles (area error ~ (2 pi / n)^2 / 6 ~ 1e-7).
TURN = 1 << 13


def _arc(centre, radius, a0, a1, turn=TURN):
    n = max(2, int(abs(a1 - a0) / (2 * math.pi) * turn))
    t = np.linspace(a0, a1, n + 1)
    return np.stack([centre[0] + radius * np.cos(t), centre[1] + radius * np.sin(t)], axis=1)


def _bernstein(ctrl, n=4000):
    ctrl = np.asarray(ctrl, dtype=float)
    d = len(ctrl) - 1
    t = np.linspace(0.0, 1.0, n + 1)[:, None]
    return sum(math.comb(d, j) * t ** j * (1 - t) ** (d - j) * ctrl[j] for j in range(d + 1))


def _oracle(shell, holes=()):
    """Return area, centroid and polar moment about the centroid of a sampled region."""
    poly = Polygon(shell, holes)
    assert poly.is_valid
    c = np.array(poly.centroid.coords[0])
    polar = 0.0
    for tri in shapely.constrained_delaunay_triangles(poly).geoms:
        p = np.array(tri.exterior.coords[:3]) - c
        u, v = p[1] - p[0], p[2] - p[0]
        area = 0.5 * abs(u[0] * v[1] - u[1] * v[0])
        sq = p.T @ p
        polar += area / 6.0 * (np.trace(sq) + sum(p[i] @ p[(i + 1) % 3] for i in range(3)))
    return poly.area, c, polar


def _plate(path: Path, insunits: int = 4, hole='circle'):
    """Write the 120 x 80 mm plate: a 20 mm arc fillet, a 10 mm hole at (40, 40), pins."""
    doc = ezdxf.new(units=insunits)
    msp = doc.modelspace()
    part = {'layer': 'PART'}
    msp.add_line((0, 0), (120, 0), dxfattribs=part)
    msp.add_line((120, 0), (120, 60), dxfattribs=part)
    msp.add_arc((100, 60), 20, 0, 90, dxfattribs=part)
    msp.add_line((100, 80), (0, 80), dxfattribs=part)
    msp.add_line((0, 0), (0, 80), dxfattribs=part)          # drawn the other way round
    if hole == 'circle':
        msp.add_circle((40, 40), 10, dxfattribs=part)
    else:                                                     # two half-circle bulges
        msp.add_lwpolyline([(50, 40, 1.0), (30, 40, 1.0)], format='xyb', close=True,
                           dxfattribs=part)
    msp.add_circle((-4, 40), 4, dxfattribs={'layer': 'PINS'})
    msp.add_circle((20, -4), 4, dxfattribs={'layer': 'PINS'})
    msp.add_point((120, 30), dxfattribs={'layer': 'PINS'})
    doc.saveas(path)
    return path


def _plate_oracle(scale=1e-3):
    shell = np.vstack([[[0, 0], [120, 0], [120, 60]], _arc((100, 60), 20, 0, math.pi / 2),
                       [[0, 80]]])
    hole = _arc((40, 40), 10, 0, 2 * math.pi)[:-1]
    area, c, polar = _oracle(shell, [hole])
    return area * scale ** 2, c, polar * scale ** 4


@pytest.mark.parametrize('hole', ['circle', 'bulges'])
def test_mass_properties_of_a_mm_dxf_with_a_fillet_and_a_hole_agree_with_shapely(
        tmp_path, hole):
    outline = read_outline(_plate(tmp_path / 'plate.dxf', hole=hole), layer='PART')
    area, centroid, polar = _plate_oracle()
    assert outline.units == 'mm' and len(outline.holes) == 1
    assert abs(outline.area - area) <= 1e-6 * area
    assert abs(outline.area - (9600 - 400 + 100 * math.pi - 100 * math.pi) * 1e-6) <= 1e-15
    np.testing.assert_allclose(outline.origin, centroid, rtol=1e-6, atol=0)
    assert abs(outline.polar_moment - polar) <= 1e-6 * polar
    np.testing.assert_allclose(outline.centroid, [0.0, 0.0], atol=1e-15)
    assert not outline.exact and 0 < outline.tolerance <= (1e-4 + 1e-15) * outline.size
    # Every vertex of the flattened fillet lies on the arc; chords within the tolerance.
    ring = outline.boundary.points + outline.origin * 1e-3
    r = np.linalg.norm(ring - [0.1, 0.06], axis=1)
    on_arc = (ring[:, 0] > 0.1 + 1e-9) & (ring[:, 1] > 0.06 + 1e-9)
    assert on_arc.sum() >= 3
    np.testing.assert_allclose(r[on_arc], 0.02, rtol=1e-12)


def test_the_plate_plans_with_no_typed_geometry(tmp_path):
    scenario = load_scenario(PARTS / 'fillet_plate.yaml')
    area = 9200e-6
    assert scenario.problem.part.mass == pytest.approx(7.85 * area, rel=1e-12)
    outline = scenario.outline
    assert scenario.problem.part.inertia == pytest.approx(
        7.85 * outline.polar_moment, rel=1e-12)
    assert len(scenario.fixels) == 3 and scenario.warnings == ()
    result = Planner().plan(scenario)
    assert result.status == 'ok' and result.push_points


def test_insunits_are_honoured_and_units_override(tmp_path):
    mm = read_outline(_plate(tmp_path / 'mm.dxf'), layer='PART')
    cm = read_outline(_plate(tmp_path / 'cm.dxf', insunits=5), layer='PART')
    assert cm.units == 'cm' and cm.area == pytest.approx(100 * mm.area, rel=1e-12)
    metres = read_outline(tmp_path / 'mm.dxf', layer='PART', units='m')
    assert metres.area == pytest.approx(1e6 * mm.area, rel=1e-12)
    assert metres.polar_moment == pytest.approx(1e12 * mm.polar_moment, rel=1e-12)


def _dxf(tmp_path, build, insunits=4, name='part.dxf'):
    doc = ezdxf.new(units=insunits)
    build(doc.modelspace())
    path = tmp_path / name
    doc.saveas(path)
    return path


def test_each_dxf_entity_type(tmp_path):
    # ELLIPSE: a whole one, a = 30, b = 10, turned 30 degrees, centred at (5, 7).
    axis = 30 * np.array([math.cos(math.pi / 6), math.sin(math.pi / 6), 0.0])
    path = _dxf(tmp_path, lambda m: m.add_ellipse((5, 7), tuple(axis), 1 / 3))
    out = read_outline(path)
    assert out.area == pytest.approx(math.pi * 300e-6, rel=1e-12)
    np.testing.assert_allclose(out.origin, [5, 7], atol=1e-12)
    assert out.polar_moment == pytest.approx(math.pi * 30 * 10 * (900 + 100) / 4 * 1e-12,
                                             rel=1e-12)
    # POLYLINE (2-D, with a bulge): a 20 x 10 rectangle whose top is a half circle.
    path = _dxf(tmp_path, lambda m: m.add_polyline2d(
        [(0, 0, 0, 0, 0), (20, 0, 0, 0, 0), (20, 10, 0, 0, 1.0), (0, 10, 0, 0, 0)],
        format='xyseb', close=True))
    out = read_outline(path)
    assert out.area == pytest.approx((200 + math.pi * 50) * 1e-6, rel=1e-12)
    # CIRCLE with an extrusion of -z: its OCS centre (10, 0) is (-10, 0) in the world.
    path = _dxf(tmp_path, lambda m: m.add_circle((10, 0), 5, dxfattribs={
        'extrusion': (0, 0, -1)}))
    out = read_outline(path)
    np.testing.assert_allclose(out.origin, [-10, 0], atol=1e-12)
    # SPLINE (clamped cubic: one Bezier) closed by a LINE; oracle: its own Bernstein form.
    ctrl = [(0, 0), (10, 30), (40, 30), (50, 0)]

    def spline(m):
        m.add_open_spline([(*p, 0) for p in ctrl], degree=3)
        m.add_line((50, 0), (0, 0))
    out = read_outline(_dxf(tmp_path, spline))
    area, centroid, polar = _oracle(_bernstein(ctrl))
    assert out.area == pytest.approx(area * 1e-6, rel=1e-6)
    np.testing.assert_allclose(out.origin, centroid, rtol=1e-6)
    assert out.polar_moment == pytest.approx(polar * 1e-12, rel=1e-6)
    assert not out.exact and out.boundary.kind == 'polygon'
    # A periodic uniform cubic SPLINE is the bspline boundary exactly (the shipped twin).
    twin = load_scenario(SCENARIOS / 'curved_bspline.yaml').problem.part.boundary
    drawn = read_outline(PARTS / 'curved_bspline.dxf', layer='PART')
    assert drawn.exact and drawn.boundary.kind == 'bspline' and drawn.tolerance == 0.0
    np.testing.assert_allclose(drawn.boundary.points - drawn.boundary.points.mean(axis=0),
                               twin.points - twin.points.mean(axis=0), atol=1e-12)


def _svg(tmp_path, body, width='200mm', name='part.svg'):
    path = tmp_path / name
    path.write_text(f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="100mm" '
                    f'viewBox="0 0 200 100">{body}</svg>')
    return path


#: Lines, an arc, a quadratic and a cubic Bezier, closed (SVG coordinates, y down).
SVG_PATH = 'M 0 0 L 50 0 A 10 10 0 0 1 60 10 Q 60 40 30 40 C 20 40 0 30 0 20 Z'


def _svg_oracle():
    """Return the SVG path sampled by the test itself, in SVG coordinates."""
    return np.vstack([[[0, 0]], _arc((50, 10), 10, -math.pi / 2, 0)[:-1],
                      _bernstein([(60, 10), (60, 40), (30, 40)])[:-1],
                      _bernstein([(30, 40), (20, 40), (0, 30), (0, 20)])[:-1]])


def test_svg_lines_arcs_beziers_and_transforms(tmp_path):
    ring = _svg_oracle()
    area, centroid, polar = _oracle(ring)
    plain = read_outline(_svg(tmp_path, f'<path id="p" d="{SVG_PATH}"/>'), layer='p')
    assert plain.units == 'mm'
    assert plain.area == pytest.approx(area * 1e-6, rel=1e-6)
    np.testing.assert_allclose(plain.origin, centroid * [1, -1], rtol=1e-6)   # y up
    assert plain.polar_moment == pytest.approx(polar * 1e-12, rel=1e-6)
    # Transforms: a translation, a rotation and a uniform scale of 2.
    moved = read_outline(_svg(tmp_path, f'<g id="g" transform="translate(100 50) rotate(30) '
                                        f'scale(2)"><path d="{SVG_PATH}"/></g>', name='t.svg'),
                         layer='g')
    assert moved.area == pytest.approx(4 * area * 1e-6, rel=1e-6)
    assert moved.polar_moment == pytest.approx(16 * polar * 1e-12, rel=1e-6)
    rot = np.array([[math.cos(math.pi / 6), -math.sin(math.pi / 6)],
                    [math.sin(math.pi / 6), math.cos(math.pi / 6)]])
    expected = rot @ (2 * centroid) + [100, 50]
    np.testing.assert_allclose(moved.origin, expected * [1, -1], rtol=1e-6)
    # units override the width's mm: user units as cm.
    cm = read_outline(tmp_path / 'part.svg', layer='p', units='cm')
    assert cm.area == pytest.approx(100 * plain.area, rel=1e-12)


def test_svg_pins_and_the_shipped_svgs(tmp_path):
    outline = read_outline(PARTS / 'l_bracket.svg', layer='PART')
    assert outline.exact and outline.boundary.kind == 'polygon'
    assert outline.area == pytest.approx(1.5, rel=1e-12)
    pins = read_pins(PARTS / 'l_bracket.svg', 'PINS', outline)
    twin = yaml.safe_load((SCENARIOS / 'l_bracket.yaml').read_text())['fixels']
    for pin, fixel in zip(pins, twin):
        np.testing.assert_allclose(pin.position, fixel['position'], atol=1e-9)
        np.testing.assert_allclose(pin.normal, fixel['normal'], atol=1e-9)


# ----------------------------------------------------------------- bad files: one message

def _scenario(boundary, fixels=None, **part):
    data = {'part': {'mass': 1.0, 'boundary': boundary, **part},
            'fixels': fixels if fixels is not None else [
                {'position': [-1.0, 0.0], 'normal': [1.0, 0.0]}]}
    return data


def _error(exc_type, path, match, **keys):
    with pytest.raises(exc_type) as info:
        read_outline(path, **keys)
    assert match in str(info.value), str(info.value)
    return info.value


def test_missing_file(tmp_path):
    err = _error(ScenarioError, tmp_path / 'nope.dxf', 'cannot read')
    assert err.field == 'part.boundary.file' and 'no such file' in str(err)
    with pytest.raises(ScenarioError, match='part.boundary.file: cannot read .*gone.svg'):
        scenario_from_dict(_scenario({'file': 'gone.svg'}), base=tmp_path)


def test_not_a_drawing(tmp_path):
    bad = tmp_path / 'bad.dxf'
    bad.write_text('this is not a DXF file\n')
    err = _error(ScenarioError, bad, 'is not a DXF file')
    assert err.field == 'part.boundary.file'
    other = tmp_path / 'part.step'
    other.write_text('')
    _error(ScenarioError, other, 'expected a .dxf or .svg drawing')


def test_unknown_layer(tmp_path):
    path = _plate(tmp_path / 'p.dxf')
    err = _error(ScenarioError, path, "unknown layer 'OUTLINE' in p.dxf (layers with "
                 'entities: PART, PINS)', layer='OUTLINE')
    assert err.field == 'part.boundary.layer'
    svg = _svg(tmp_path, f'<path id="p" d="{SVG_PATH}"/>')
    _error(ScenarioError, svg, "unknown layer 'q' in part.svg: no element with that id",
           layer='q')


def test_open_contour_names_the_gap_and_where(tmp_path):
    def build(m):
        m.add_line((0, 0), (100, 0))
        m.add_line((100, 0), (100, 50))
        m.add_line((100, 50), (0, 50))
        m.add_line((0, 50), (0, 0.5))
    err = _error(GeometryError, _dxf(tmp_path, build), 'open contour: LINE #')
    assert 'ends at (0, 0.5) mm, and the nearest other end is 0.5 mm away' in str(err)
    assert err.field == 'part.boundary'


def test_self_intersecting_contour(tmp_path):
    def build(m):
        m.add_lwpolyline([(0, 0), (100, 100), (100, 0), (0, 60)], close=True)
    _error(GeometryError, _dxf(tmp_path, build), 'self-intersecting contour: LWPOLYLINE #')


def test_two_candidate_outer_contours(tmp_path):
    def build(m):
        m.add_lwpolyline([(0, 0), (10, 0), (10, 10), (0, 10)], close=True)
        m.add_circle((30, 5), 4)
    err = _error(GeometryError, _dxf(tmp_path, build), 'two candidate outer contours: '
                 'LWPOLYLINE #')
    assert 'and CIRCLE #' in str(err) and 'neither inside the other' in str(err)
    # With the pins' layer left out, a plate and its pins are the same case.
    _error(GeometryError, _plate(tmp_path / 'p.dxf'), 'two candidate outer contours')


def test_no_units(tmp_path):
    path = _dxf(tmp_path, lambda m: m.add_circle((0, 0), 5), insunits=0)
    err = _error(ScenarioError, path, 'part.dxf has no units ($INSUNITS is 0')
    assert err.field == 'part.boundary.units'
    assert read_outline(path, units='mm').area == pytest.approx(math.pi * 25e-6)
    svg = _svg(tmp_path, '<circle cx="50" cy="50" r="5"/>', width='200')
    _error(ScenarioError, svg, "part.svg has no units (the root width '200'")
    _error(ScenarioError, path, "unknown unit 'furlong'", units='furlong')


@pytest.mark.parametrize('build, message', [
    (lambda m: m.add_line((5, 5), (5, 5)), 'degenerate LINE #'),
    (lambda m: m.add_lwpolyline([(0, 0), (10, 0), (10, 0), (0, 10)], close=True),
     'degenerate LWPOLYLINE #'),
    (lambda m: m.add_arc((0, 0), 5, 30, 30), 'start and end angles are equal'),
])
def test_degenerate_entities(tmp_path, build, message):
    err = _error(GeometryError, _dxf(tmp_path, build), message)
    assert '(layer 0)' in str(err)


def test_unsupported_entity(tmp_path):
    def build(m):
        m.add_circle((0, 0), 5)
        m.add_3dface([(0, 0, 0), (1, 0, 0), (1, 1, 0)])
    _error(GeometryError, _dxf(tmp_path, build), 'unsupported entity 3DFACE #')


def test_a_pin_that_does_not_touch_is_named(tmp_path):
    path = _plate(tmp_path / 'p.dxf')
    doc = ezdxf.readfile(path)
    doc.modelspace().add_circle((60, 90), 4, dxfattribs={'layer': 'PINS'})
    doc.saveas(path)
    outline = read_outline(path, layer='PART')
    with pytest.raises(GeometryError) as info:
        read_pins(path, 'PINS', outline)
    text = str(info.value)
    assert text.startswith('fixels: pin CIRCLE #') and 'does not touch the outline: gap 0.006 m' \
        in text, text


def test_pins_give_fixels_tangent_to_the_outline(tmp_path):
    path = _plate(tmp_path / 'p.dxf')
    outline = read_outline(path, layer='PART')
    pins = read_pins(path, 'PINS', outline)
    shift = outline.origin * 1e-3
    np.testing.assert_allclose(pins[0].position + shift, [0.0, 0.04], atol=1e-12)
    np.testing.assert_allclose(pins[0].normal, [1.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(pins[1].position + shift, [0.02, 0.0], atol=1e-12)
    np.testing.assert_allclose(pins[1].normal, [0.0, 1.0], atol=1e-12)
    np.testing.assert_allclose(pins[2].position + shift, [0.12, 0.03], atol=1e-12)  # POINT
    np.testing.assert_allclose(pins[2].normal, [-1.0, 0.0], atol=1e-12)


def test_mass_density_and_inertia_fields(tmp_path):
    _plate(tmp_path / 'p.dxf')
    boundary = {'file': 'p.dxf', 'layer': 'PART'}
    fixels = {'file': 'p.dxf', 'layer': 'PINS', 'friction': 0.1}
    data = _scenario(boundary, fixels)
    ok = scenario_from_dict(data, base=tmp_path)
    drawn = ok.outline.inertia(1.0)
    assert ok.problem.part.inertia == pytest.approx(drawn) and ok.warnings == ()
    near = scenario_from_dict(_scenario(boundary, fixels, inertia=drawn * 1.009), base=tmp_path)
    assert near.warnings == ()
    far = scenario_from_dict(_scenario(boundary, fixels, inertia=drawn * 1.05), base=tmp_path)
    assert far.problem.part.inertia == pytest.approx(drawn * 1.05)
    assert len(far.warnings) == 1 and 'by 5.0%' in far.warnings[0]
    both = _scenario(boundary, fixels, density=2.0)
    with pytest.raises(ScenarioError, match='part.density: give part.mass or part.density'):
        scenario_from_dict(both, base=tmp_path)
    data = _scenario({'kind': 'polygon', 'points': [[0, 0], [1, 0], [0, 1]]}, density=2.0)
    del data['part']['mass']
    with pytest.raises(ScenarioError, match='part.density: needs the outline of a drawing'):
        scenario_from_dict(data)
    data = _scenario(boundary, fixels)
    del data['part']['mass']
    with pytest.raises(ScenarioError, match=r'part.mass: is required \(or part.density'):
        scenario_from_dict(data, base=tmp_path)
    with pytest.raises(ScenarioError, match="part.boundary.kind: unknown key 'kind'"):
        scenario_from_dict(_scenario({**boundary, 'kind': 'polygon'}), base=tmp_path)


# -------------------------------------------------------------- the shipped CAD twins

TWINS = [('l_bracket', 'l_bracket.dxf'), ('l_bracket', 'l_bracket.svg'),
         ('curved_bspline', 'curved_bspline.dxf'), ('curved_bspline', 'curved_bspline.svg')]


@pytest.mark.parametrize('name, drawing', TWINS)
def test_each_drawing_plans_as_its_yaml_twin(name, drawing):
    data = yaml.safe_load((SCENARIOS / f'{name}.yaml').read_text())
    friction = data['fixels'][0]['friction']
    typed = data['part'].pop('inertia')
    data['part']['boundary'] = {'file': drawing, 'layer': 'PART'}
    data['fixels'] = {'file': drawing, 'layer': 'PINS', 'friction': friction}
    cad = scenario_from_dict(data, name=f'{name} ({drawing})', base=PARTS)
    twin = load_scenario(SCENARIOS / f'{name}.yaml')
    outline = cad.outline
    # The YAML's typed inertia (4 digits) agrees with the drawing's within 0.1 %.
    assert cad.problem.part.inertia == pytest.approx(typed, rel=1e-3)
    # The drawings are exact: what moves the plan is the frame, at the exact centroid
    # rather than the YAML's control points rounded to 0.1 mm, and the chord tolerance.
    shift = np.linalg.norm(np.mean(twin.problem.part.boundary.points, axis=0)
                           - np.mean(outline.boundary.points, axis=0))
    tol = 2 * (shift + outline.tolerance) + 1e-9
    assert shift < 1e-4
    planner = Planner()
    a, b = planner.plan(twin), Planner().plan(cad)
    assert a.status == b.status == 'ok'
    assert len(b.push_points) == len(a.push_points)
    for p, q in zip(a.push_points, b.push_points):
        assert np.linalg.norm(np.subtract(p.position, q.position)) <= tol
        assert np.linalg.norm(np.subtract(p.direction, q.direction)) <= 1e-9


# ------------------------------------------------------------------------- the CLI

def test_cli_import_text_json_and_plot(tmp_path, capsys):
    path = _plate(tmp_path / 'p.dxf')
    png = tmp_path / 'p.png'
    assert main(['import', str(path), '--layer', 'PART', '--pins', 'PINS', '--density',
                 '7.85', '--plot', str(png)]) == 0
    out = capsys.readouterr().out
    assert 'layer PART, mm: 0.001 m per unit' in out
    assert 'curves flattened within' in out and 'holes: 1' in out
    assert 'mass 0.07222 kg (density 7.85 kg/m^2)' in out
    assert 'pins (layer PINS): 3' in out
    assert png.stat().st_size > 10000
    assert main(['import', str(path), '--layer', 'PART', '--json']) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc['area'] == pytest.approx(9200e-6) and doc['kind'] == 'polygon'
    assert doc['tolerance'] > 0 and len(doc['holes']) == 1
    assert main(['import', str(path), '--layer', 'WRONG']) == 2
    err = capsys.readouterr().err
    assert err.startswith("seating-planner: error: part.boundary.layer: unknown layer 'WRONG'")


def test_cli_plan_prints_the_inertia_warning(tmp_path, capsys):
    _plate(tmp_path / 'p.dxf')
    data = _scenario({'file': 'p.dxf', 'layer': 'PART'},
                     {'file': 'p.dxf', 'layer': 'PINS', 'friction': 0.1}, inertia=1.0)
    data['part']['pose'] = [0.0, 0.002, 0.0]
    (tmp_path / 's.yaml').write_text(yaml.safe_dump(data))
    main(['plan', str(tmp_path / 's.yaml')])
    err = capsys.readouterr().err
    assert 'seating-planner: warning: part.inertia: 1 kg m^2 differs from the outline' in err
