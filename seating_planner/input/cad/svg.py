"""
SVG drawings through svgelements: the shapes of a group or path as exact pieces, pins, units.

Paths (lines, elliptic arcs, quadratic and cubic Beziers), circles, ellipses, rectangles,
polygons and polylines are read with every transform applied.  ``layer`` names the id (or
the Inkscape label) of a path, a shape or a group.  SVG's y axis points down; the
drawing is mirrored (y -> -y) so that it reads as on screen with y up, counter-clockwise.
A closed chain of cubic Beziers that is a C2 uniform cubic B-spline gives that B-spline's
control points (the ``bspline`` boundary kind, exactly).
"""

import math
from pathlib import Path
import re
from typing import List, Optional, Tuple

import numpy as np
from seating_planner.errors import GeometryError, ScenarioError
from seating_planner.input.cad.contours import Entity
from seating_planner.input.cad.pieces import Arc, Bezier, line

#: SVG length units that fix the drawing's scale [m per unit].
ABSOLUTE_UNITS = {'mm': 1e-3, 'cm': 1e-2, 'in': 0.0254, 'pt': 0.0254 / 72, 'pc': 0.0254 / 6,
                  'q': 0.25e-3}
LABEL_KEYS = ('inkscape:label', '{http://www.inkscape.org/namespaces/inkscape}label')
_MIRROR = np.array([[1.0, 0.0], [0.0, -1.0]])


def read_document(path: Path, field: str):
    """Return the parsed SVG (transforms applied); one error for a file that is not SVG."""
    from svgelements import SVG
    try:
        return SVG.parse(str(path), reify=True)
    except OSError as exc:
        raise ScenarioError(f'cannot read {path}: {exc}', field=f'{field}.file') from None
    except Exception as exc:    # xml.etree.ElementTree.ParseError and svgelements' own
        raise ScenarioError(f'{path} is not a valid SVG file: {exc}',
                            field=f'{field}.file') from None


def px_per_user_unit(svg) -> float:
    """Return how many px one user unit is (the viewBox scale), 1 without a viewBox."""
    box = getattr(svg, 'viewbox', None)
    if box is None or not getattr(box, 'width', None) or not svg.width:
        return 1.0
    return float(svg.width) / float(box.width)


def metres_per_user_unit(svg) -> Optional[float]:
    """
    Return metres per user unit of the file, or None when the file has no units.

    The root's ``width`` must carry an absolute unit (``200mm``): with the viewBox's
    width it fixes the scale (taken from the text, not from svgelements' rounded px).
    """
    match = re.fullmatch(r'\s*([0-9.eE+-]+)\s*([a-zA-Z]+)\s*', str(svg.values.get('width', '')))
    if match is None or match.group(2).lower() not in ABSOLUTE_UNITS:
        return None
    try:
        width = float(match.group(1)) * ABSOLUTE_UNITS[match.group(2).lower()]
    except ValueError:
        return None
    box = getattr(svg, 'viewbox', None)
    users = float(box.width) if box is not None and getattr(box, 'width', None) else \
        float(svg.width)
    return width / users if users > 0 else None


def _label(element) -> Optional[str]:
    values = getattr(element, 'values', {}) or {}
    for key in LABEL_KEYS:
        if key in values:
            return values[key]
    return None


def _name(element, index: int) -> str:
    tag = type(element).__name__.lower()
    ident = getattr(element, 'id', None)
    return f'<{tag}> {ident!r}' if ident else f'<{tag}> #{index}'


def layer_shapes(svg, layer: Optional[str], path: Path, field: str) -> list:
    """Return (name, shape) of every shape under the element ``layer`` (all when None)."""
    from svgelements import Shape
    root = svg
    if layer is not None:
        root = None
        for element in svg.elements():
            if getattr(element, 'id', None) == layer or _label(element) == layer:
                root = element
                break
        if root is None:
            known = [e.id for e in svg.elements() if getattr(e, 'id', None)]
            raise ScenarioError(f'unknown layer {layer!r} in {path.name}: no element with '
                                f'that id or label (ids: {", ".join(known) or "none"})',
                                field=f'{field}.layer')
    elements = [root] if isinstance(root, Shape) else list(root.select())
    return [(_name(e, k), e) for k, e in enumerate(elements) if isinstance(e, Shape)]


def _arc(seg, field: str, name: str) -> Arc:
    """Return the elliptic arc of an svgelements ``Arc`` segment."""
    c = np.array([seg.center.x, seg.center.y])
    u = np.array([seg.prx.x, seg.prx.y]) - c
    v = np.array([seg.pry.x, seg.pry.y]) - c
    start = np.array([seg.start.x, seg.start.y]) - c
    end = np.array([seg.end.x, seg.end.y])
    try:
        cos0, sin0 = np.linalg.solve(np.stack([u, v], axis=1), start)
    except np.linalg.LinAlgError:
        raise GeometryError(f'degenerate {name}: an arc of zero radius', field=field) from None
    theta0 = math.atan2(sin0, cos0)
    arc = Arc(c, u, v, theta0, float(seg.sweep))
    scale = max(1.0, float(np.max(np.abs(c))))
    if np.linalg.norm(arc.end - end) > 1e-9 * scale:
        arc = Arc(c, u, v, theta0, -float(seg.sweep))
    return arc


def _subpaths(shape, name: str, field: str) -> List[List]:
    """Return the pieces of every subpath of a shape (in parsed px, y down)."""
    from svgelements import (Arc as SvgArc, Close, CubicBezier, Line, Move, Path as SvgPath,
                             QuadraticBezier)
    out: List[List] = []
    current: List = []
    for seg in SvgPath(shape).segments():
        if isinstance(seg, Move):
            if current:
                out.append(current)
            current = []
            continue
        a = np.array([seg.start.x, seg.start.y])
        b = np.array([seg.end.x, seg.end.y])
        if isinstance(seg, (Line, Close)):
            if np.linalg.norm(b - a) > 1e-12 * max(1.0, float(np.max(np.abs(a)))):
                current.append(line(a, b))
            elif isinstance(seg, Line):
                raise GeometryError(f'degenerate {name}: a line of zero length at '
                                    f'({a[0]:.6g}, {a[1]:.6g})', field=field)
        elif isinstance(seg, QuadraticBezier):
            current.append(Bezier(np.array([a, [seg.control.x, seg.control.y], b])))
        elif isinstance(seg, CubicBezier):
            current.append(Bezier(np.array([a, [seg.control1.x, seg.control1.y],
                                            [seg.control2.x, seg.control2.y], b])))
        elif isinstance(seg, SvgArc):
            current.append(_arc(seg, field, name))
        else:
            raise GeometryError(f'{name}: unsupported path segment {type(seg).__name__}',
                                field=field)
    if current:
        out.append(current)
    return out


def uniform_bspline(pieces: List) -> Optional[np.ndarray]:
    """
    Return the B-spline control points of a closed chain of cubic Beziers, or None.

    The chain must be a C2 uniform cubic B-spline (segment ``i`` on control points
    ``i .. i + 3``).
    """
    if len(pieces) < 4 or any(not isinstance(p, Bezier) or p.degree != 3 for p in pieces):
        return None
    b = np.array([p.ctrl for p in pieces])
    q = 2.0 * b[:, 1] - b[:, 2]                 # Q_k = P_{k+1}
    scale = max(1.0, float(np.max(np.abs(b))))
    tol = 1e-9 * scale
    after = 2.0 * b[:, 2] - b[:, 1]             # P_{k+2} from segment k
    start = (np.roll(q, 1, axis=0) + 4.0 * q + np.roll(q, -1, axis=0)) / 6.0
    if np.max(np.abs(after - np.roll(q, -1, axis=0))) > tol or \
            np.max(np.abs(start - b[:, 0])) > tol:
        return None
    return np.roll(q, 1, axis=0)                # P_k = Q_{k-1}


def read_entities(svg, layer: Optional[str], path: Path, field: str
                  ) -> Tuple[List[Entity], List[str]]:
    """Return the subpaths of the layer's shapes in user units (y up), none skipped."""
    matrix = _MIRROR / px_per_user_unit(svg)
    entities = []
    for name, shape in layer_shapes(svg, layer, path, field):
        for k, pieces in enumerate(_subpaths(shape, name, field)):
            label = name if k == 0 else f'{name} subpath {k + 1}'
            pieces = [p.transformed(matrix, np.zeros(2)) for p in pieces]
            exact = uniform_bspline(pieces)
            entities.append(Entity(label, tuple(pieces), exact))
    return entities, []


def read_pins(svg, layer: str, path: Path, field: str) -> List[Tuple[str, np.ndarray, float]]:
    """Return the pins of a group: (name, centre, radius) of every circle (y up, px)."""
    from svgelements import Circle, Ellipse
    pins = []
    for name, shape in layer_shapes(svg, layer, path, field):
        if not isinstance(shape, (Circle, Ellipse)):
            raise GeometryError(f'{name} in the pin group: a pin is a <circle>',
                                field=f'{field}.layer')
        rx, ry = float(shape.rx), float(shape.ry)
        if abs(rx - ry) > 1e-9 * max(rx, ry, 1.0):
            raise GeometryError(f'{name} is an ellipse (rx {rx:g}, ry {ry:g}), not a round '
                                'pin', field=f'{field}.layer')
        scale = px_per_user_unit(svg)
        pins.append((name, _MIRROR @ np.array([shape.cx, shape.cy]) / scale, rx / scale))
    return pins
