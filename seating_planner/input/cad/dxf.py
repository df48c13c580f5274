"""
DXF drawings through ezdxf: the curve entities of a layer as exact pieces, pins, units.

LINE, ARC, CIRCLE, LWPOLYLINE (with bulges), 2-D and 3-D POLYLINE, SPLINE
(non-rational, any knots: each knot span becomes its Bezier curve) and ELLIPSE are
read exactly, in the world coordinates of the drawing's XY plane (an entity's object
coordinate system, e.g. an extrusion of -z, is applied).  Annotation (TEXT, MTEXT,
DIMENSION, HATCH, ...) is skipped and reported; any other entity is refused.
"""

import math
from pathlib import Path
from typing import List, Optional, Tuple

import numpy as np
from seating_planner.errors import GeometryError, ScenarioError
from seating_planner.input.cad.contours import Entity
from seating_planner.input.cad.pieces import Arc, Bezier, bulge_arc, line

#: DXF ``$INSUNITS`` codes and the unit names of :data:`seating_planner.input.cad.outline.UNITS`.
INSUNITS = {1: 'in', 2: 'ft', 4: 'mm', 5: 'cm', 6: 'm', 10: 'yd', 13: 'um', 14: 'dm'}
#: Entities skipped on a contour layer (annotation), reported by the import.
SKIPPED = {'TEXT', 'MTEXT', 'DIMENSION', 'HATCH', 'LEADER', 'MLEADER', 'MULTILEADER',
           'ATTDEF', 'ATTRIB', 'SOLID', 'WIPEOUT', 'IMAGE', 'VIEWPORT', 'POINT'}


def _name(entity) -> str:
    return f'{entity.dxftype()} #{entity.dxf.handle} (layer {entity.dxf.layer})'


def read_document(path: Path, field: str):
    """Return the ezdxf document of ``path``; one error for a file that is not DXF."""
    import ezdxf
    try:
        return ezdxf.readfile(str(path))
    except IOError as exc:
        raise ScenarioError(f'cannot read {path}: {exc}', field=f'{field}.file') from None
    except ezdxf.DXFStructureError as exc:
        raise ScenarioError(f'{path} is not a valid DXF file: {exc}',
                            field=f'{field}.file') from None


def drawing_units(doc) -> Optional[str]:
    """Return the unit name of the drawing's ``$INSUNITS``, or None (unitless or unknown)."""
    return INSUNITS.get(int(doc.header.get('$INSUNITS', 0)))


def layer_entities(doc, layer: Optional[str], path: Path, field: str) -> list:
    """Return the model-space entities of ``layer`` (all when None); refuse an unknown one."""
    msp = doc.modelspace()
    if layer is None:
        return list(msp)
    wanted = str(layer).lower()
    found = [e for e in msp if e.dxf.layer.lower() == wanted]
    if not found:
        known = sorted({e.dxf.layer for e in msp})
        raise ScenarioError(f'unknown layer {layer!r} in {path.name} (layers with entities: '
                            f'{", ".join(known) or "none"})', field=f'{field}.layer')
    return found


def _plane(entity, field: str) -> Tuple[np.ndarray, np.ndarray]:
    """Return the XY part of the entity's object coordinate system: (2x2 matrix, offset 0)."""
    ocs = entity.ocs()
    ux = np.array(ocs.to_wcs((1.0, 0.0, 0.0)))
    uy = np.array(ocs.to_wcs((0.0, 1.0, 0.0)))
    if abs(ux[2]) > 1e-9 or abs(uy[2]) > 1e-9:
        raise GeometryError(f'{_name(entity)} is not in the XY plane (extrusion '
                            f'{tuple(entity.dxf.extrusion)})', field=field)
    return np.stack([ux[:2], uy[:2]], axis=1)


def _degenerate(entity, why: str, field: str) -> GeometryError:
    return GeometryError(f'degenerate {_name(entity)}: {why}', field=field)


def _polyline_pieces(entity, points, closed: bool, field: str) -> list:
    """Return the pieces of a polyline of (x, y, bulge) vertices."""
    pts = [(float(x), float(y), float(b)) for x, y, b in points]
    if closed and len(pts) > 1 and math.dist(pts[0][:2], pts[-1][:2]) == 0.0:
        pts = pts[:-1]
    if len(pts) < 2:
        raise _degenerate(entity, f'{len(pts)} vertex', field)
    pairs = list(zip(pts, pts[1:] + (pts[:1] if closed else [])))
    pieces = []
    for k, (a, b) in enumerate(pairs):
        if math.dist(a[:2], b[:2]) <= 1e-12 * max(1.0, *map(abs, a[:2])):
            raise _degenerate(entity, f'vertices {k} and {(k + 1) % len(pts)} coincide '
                              f'at ({a[0]:.6g}, {a[1]:.6g})', field)
        pieces.append(bulge_arc(a[:2], b[:2], a[2]))
    return pieces


def _spline_pieces(entity, field: str) -> Tuple[list, Optional[np.ndarray]]:
    """
    Return the Bezier pieces of a SPLINE, and its exact control points or None.

    The control points are returned for a closed uniform cubic B-spline (the
    ``bspline`` boundary kind represents it exactly).
    """
    try:
        spline = entity.construction_tool()
    except Exception as exc:    # ezdxf raises several kinds for a malformed spline
        raise _degenerate(entity, str(exc), field) from None
    if spline.is_rational and len(set(spline.weights())) > 1:
        raise GeometryError(f'{_name(entity)} is a rational spline (weights); export it as '
                            'a non-rational spline or as arcs', field=field)
    p = spline.degree
    ctrl = np.array([tuple(v)[:2] for v in spline.control_points])
    if len(ctrl) <= p or p < 1 or p > 5:
        raise _degenerate(entity, f'degree {p} with {len(ctrl)} control points', field)
    knots = np.array(spline.knots(), dtype=float)
    lo, hi = knots[p], knots[len(ctrl)]
    breaks = np.unique(knots[(knots >= lo) & (knots <= hi)])
    if len(breaks) < 2:
        raise _degenerate(entity, 'its knot vector spans no interval', field)
    # A polynomial span is its Bezier curve: interpolate p + 1 points of it.
    from math import comb
    s = np.arange(p + 1) / p
    bern = np.array([[comb(p, j) * t ** j * (1 - t) ** (p - j) for j in range(p + 1)]
                     for t in s])
    pieces = []
    for a, b in zip(breaks[:-1], breaks[1:]):
        pts = np.array([tuple(v)[:2] for v in spline.points(a + (b - a) * s)])
        pieces.append(Bezier(np.linalg.solve(bern, pts)))
    exact = None
    n = len(ctrl) - 3
    steps = np.diff(knots)
    if p == 3 and n >= 4 and np.allclose(steps, steps[0], rtol=1e-12, atol=0) and \
            np.allclose(ctrl[n:], ctrl[:3], rtol=0, atol=1e-12 * np.max(np.abs(ctrl))):
        exact = ctrl[:n]
    return pieces, exact


def entity_pieces(entity, field: str) -> Tuple[list, Optional[np.ndarray]]:
    """Return the pieces of one curve entity (and exact B-spline control points, or None)."""
    kind = entity.dxftype()
    dxf = entity.dxf
    if kind == 'LINE':
        a, b = np.array(dxf.start)[:2], np.array(dxf.end)[:2]
        if np.linalg.norm(b - a) <= 1e-12 * max(1.0, float(np.max(np.abs(a)))):
            raise _degenerate(entity, f'zero length at ({a[0]:.6g}, {a[1]:.6g})', field)
        return [line(a, b)], None
    if kind in ('ARC', 'CIRCLE'):
        radius = float(dxf.radius)
        if not radius > 0.0:
            raise _degenerate(entity, f'radius {radius:g}', field)
        matrix = _plane(entity, field)
        centre = np.array(entity.ocs().to_wcs(dxf.center))[:2]
        if kind == 'CIRCLE':
            theta0, sweep = 0.0, 2.0 * math.pi
        else:
            theta0 = math.radians(dxf.start_angle)
            sweep = math.radians((dxf.end_angle - dxf.start_angle) % 360.0)
            if sweep <= 1e-12:
                raise _degenerate(entity, 'start and end angles are equal', field)
        return [Arc(centre, radius * matrix[:, 0], radius * matrix[:, 1], theta0, sweep)], None
    if kind == 'ELLIPSE':
        major = np.array(dxf.major_axis)
        ratio = float(dxf.ratio)
        if not np.linalg.norm(major[:2]) > 0.0 or not ratio > 0.0:
            raise _degenerate(entity, f'axis {tuple(major)}, ratio {ratio:g}', field)
        minor = np.cross(np.array(dxf.extrusion), major) * ratio
        if abs(major[2]) > 1e-9 or abs(minor[2]) > 1e-9:
            raise GeometryError(f'{_name(entity)} is not in the XY plane', field=field)
        theta0 = float(dxf.start_param)
        sweep = (float(dxf.end_param) - theta0) % (2.0 * math.pi)
        if sweep <= 1e-12:
            sweep = 2.0 * math.pi
        return [Arc(np.array(dxf.center)[:2], major[:2], minor[:2], theta0, sweep)], None
    if kind == 'LWPOLYLINE':
        matrix = _plane(entity, field)
        pieces = _polyline_pieces(entity, entity.get_points('xyb'), entity.closed, field)
        return [p.transformed(matrix, np.zeros(2)) for p in pieces], None
    if kind == 'POLYLINE':
        if entity.is_2d_polyline:
            matrix = _plane(entity, field)
            points = [(v.dxf.location.x, v.dxf.location.y, v.dxf.get('bulge', 0.0))
                      for v in entity.vertices]
            pieces = _polyline_pieces(entity, points, entity.is_closed, field)
            return [p.transformed(matrix, np.zeros(2)) for p in pieces], None
        if entity.is_3d_polyline:
            points = [(v.dxf.location.x, v.dxf.location.y, 0.0) for v in entity.vertices]
            return _polyline_pieces(entity, points, entity.is_closed, field), None
        raise GeometryError(f'{_name(entity)} is a mesh, not a curve', field=field)
    if kind == 'SPLINE':
        return _spline_pieces(entity, field)
    raise GeometryError(f'unsupported entity {_name(entity)}: explode it into lines, arcs '
                        'and splines', field=field)


def read_entities(doc, layer: Optional[str], path: Path, field: str
                  ) -> Tuple[List[Entity], List[str]]:
    """Return the curve entities of the layer and the names of the skipped ones."""
    entities, skipped = [], []
    for entity in layer_entities(doc, layer, path, field):
        if entity.dxftype() in SKIPPED:
            skipped.append(_name(entity))
            continue
        pieces, exact = entity_pieces(entity, field)
        entities.append(Entity(_name(entity), tuple(pieces), exact))
    return entities, skipped


def read_pins(doc, layer: str, path: Path, field: str) -> List[Tuple[str, np.ndarray, float]]:
    """Return the pins of a layer: (name, centre, radius) of every POINT and CIRCLE."""
    pins = []
    for entity in layer_entities(doc, layer, path, field):
        kind = entity.dxftype()
        if kind == 'POINT':
            pins.append((_name(entity), np.array(entity.dxf.location)[:2], 0.0))
        elif kind == 'CIRCLE':
            radius = float(entity.dxf.radius)
            if not radius > 0.0:
                raise _degenerate(entity, f'radius {radius:g}', field)
            centre = np.array(entity.ocs().to_wcs(entity.dxf.center))[:2]
            pins.append((_name(entity), centre, radius))
        elif kind not in SKIPPED:
            raise GeometryError(f'{_name(entity)} on the pin layer: a pin is a POINT or a '
                                'CIRCLE', field=f'{field}.layer')
    return pins
