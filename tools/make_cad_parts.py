#!/usr/bin/env python3
"""
Write the drawings of config/parts/ from the shipped YAML scenarios (their CAD twins).

    .venv/bin/python tools/make_cad_parts.py [--out config/parts]

For the L-bracket and the curved B-spline part of config/scenarios/ it writes a DXF
(ezdxf, in millimetres: the bracket as a closed LWPOLYLINE, the curved part as a
periodic uniform cubic SPLINE, exact) and an SVG (width in mm; the bracket inside a
``scale(1,-1)`` group, the curved part as the cubic Beziers of its B-spline, exact),
each with the part on layer / group ``PART`` and the fixels as round pins on ``PINS``
(circles tangent to the outline at the fixel, on its outer side).  The drawings place
the part away from the drawing's origin, so that reading them moves the frame to the
centroid.  It also writes ``fillet_plate.dxf``: a plate drawn in millimetres with an arc
fillet and a hole, and pins, planned by ``fillet_plate.yaml`` with no typed geometry.
"""

import argparse
from pathlib import Path

import ezdxf
import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / 'config' / 'scenarios'
#: Radius of the drawn pins [mm].
PIN_RADIUS = 20.0
#: Where the part frame's origin lies in the drawings [mm].
OFFSETS = {'l_bracket': (750.0, 500.0), 'curved_bspline': (1100.0, 700.0)}
BSPLINE_TO_BEZIER = np.array([[1.0, 4.0, 1.0, 0.0], [0.0, 4.0, 2.0, 0.0],
                              [0.0, 2.0, 4.0, 0.0], [0.0, 1.0, 4.0, 1.0]]) / 6.0


def _pins(scenario: dict, offset) -> list:
    """Return (centre, radius) [mm] of a round pin tangent at every fixel, outside the part."""
    out = []
    for fixel in scenario['fixels']:
        position = np.array(fixel['position']) * 1000.0 + offset
        normal = np.array(fixel['normal'], dtype=float)
        normal /= np.linalg.norm(normal)
        out.append((position - PIN_RADIUS * normal, PIN_RADIUS))
    return out


def _new_dxf():
    doc = ezdxf.new('R2010', units=4)       # $INSUNITS 4: millimetres
    doc.layers.add('PART')
    doc.layers.add('PINS')
    return doc


def _svg(width: float, height: float, body: str) -> str:
    """Return an SVG document of ``width`` x ``height`` mm whose user unit is 1 mm."""
    return (f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}mm" height="{height}mm" '
            f'viewBox="0 {-height} {width} {height}">\n{body}</svg>\n')


def _svg_pins(pins) -> str:
    circles = ''.join(f'  <circle cx="{float(c[0])!r}" cy="{-float(c[1])!r}" '
                      f'r="{float(r)!r}"/>\n' for c, r in pins)
    return f'<g id="PINS">\n{circles}</g>\n'


def write_l_bracket(out: Path) -> None:
    """Write l_bracket.dxf and l_bracket.svg."""
    scenario = yaml.safe_load((SCENARIOS / 'l_bracket.yaml').read_text())
    offset = np.array(OFFSETS['l_bracket'])
    pts = np.array(scenario['part']['boundary']['points']) * 1000.0 + offset
    pins = _pins(scenario, offset)
    doc = _new_dxf()
    msp = doc.modelspace()
    msp.add_lwpolyline([tuple(p) for p in pts], close=True, dxfattribs={'layer': 'PART'})
    for centre, radius in pins:
        msp.add_circle(tuple(centre), radius, dxfattribs={'layer': 'PINS'})
    doc.saveas(out / 'l_bracket.dxf')
    path = 'M ' + ' L '.join(f'{float(x)!r} {float(y)!r}' for x, y in pts) + ' Z'
    body = (f'<g id="PART" transform="scale(1,-1)">\n  <path id="outline" d="{path}"/>\n'
            f'</g>\n' + _svg_pins(pins))
    (out / 'l_bracket.svg').write_text(_svg(2200.0, 1700.0, body))


def write_curved(out: Path) -> None:
    """Write curved_bspline.dxf (a periodic SPLINE) and curved_bspline.svg (its Beziers)."""
    scenario = yaml.safe_load((SCENARIOS / 'curved_bspline.yaml').read_text())
    offset = np.array(OFFSETS['curved_bspline'])
    ctrl = np.array(scenario['part']['boundary']['points']) * 1000.0 + offset
    n = len(ctrl)
    pins = _pins(scenario, offset)
    doc = _new_dxf()
    msp = doc.modelspace()
    spline = msp.add_spline(dxfattribs={'layer': 'PART'})
    spline.dxf.degree = 3
    spline.control_points = [(*ctrl[i % n], 0.0) for i in range(n + 3)]
    spline.knots = [float(k) for k in range(n + 3 + 4)]      # uniform: unclamped, periodic
    spline.closed = True
    for centre, radius in pins:
        msp.add_circle(tuple(centre), radius, dxfattribs={'layer': 'PINS'})
    doc.saveas(out / 'curved_bspline.dxf')
    idx = (np.arange(n)[:, None] + np.arange(4)[None, :]) % n
    bez = np.einsum('jm,imc->ijc', BSPLINE_TO_BEZIER, ctrl[idx])
    flip = np.array([1.0, -1.0])
    words = [f'M {float(bez[0, 0, 0])!r} {-float(bez[0, 0, 1])!r}']
    for seg in bez:
        words.append('C ' + ' '.join(f'{float(p[0])!r} {float(p[1])!r}' for p in seg[1:] * flip))
    body = f'<g id="PART">\n  <path id="outline" d="{" ".join(words)} Z"/>\n</g>\n'
    (out / 'curved_bspline.svg').write_text(_svg(2400.0, 1600.0, body + _svg_pins(pins)))


def write_fillet_plate(out: Path) -> None:
    """Write fillet_plate.dxf: 120 x 80 mm, a 20 mm fillet, a 10 mm hole, three pins."""
    doc = _new_dxf()
    msp = doc.modelspace()
    part = {'layer': 'PART'}
    msp.add_line((0.0, 0.0), (120.0, 0.0), dxfattribs=part)
    msp.add_line((120.0, 0.0), (120.0, 60.0), dxfattribs=part)
    msp.add_arc((100.0, 60.0), 20.0, 0.0, 90.0, dxfattribs=part)       # the fillet
    msp.add_line((100.0, 80.0), (0.0, 80.0), dxfattribs=part)
    msp.add_line((0.0, 80.0), (0.0, 0.0), dxfattribs=part)
    msp.add_circle((40.0, 40.0), 10.0, dxfattribs=part)                # a hole
    pins = {'layer': 'PINS'}
    msp.add_circle((-4.0, 40.0), 4.0, dxfattribs=pins)                 # left stop
    msp.add_circle((20.0, -4.0), 4.0, dxfattribs=pins)                 # floor
    msp.add_circle((100.0, -4.0), 4.0, dxfattribs=pins)                # floor
    msp.add_text('fillet_plate: 1 mm steel, 7.85 kg/m^2', dxfattribs={'layer': 'PART'})
    doc.saveas(out / 'fillet_plate.dxf')


def main() -> None:
    """Write the drawings."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--out', type=Path, default=ROOT / 'config' / 'parts')
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    write_l_bracket(args.out)
    write_curved(args.out)
    write_fillet_plate(args.out)
    print(f'wrote the drawings to {args.out}')


if __name__ == '__main__':
    main()
