"""
A part's outline and the fixture's pins read from a DXF or SVG drawing, in metres.

:func:`read_outline` turns the curves of a layer into the part's :class:`Boundary`
(the outer contour; holes reported), its mass properties and the part frame;
:func:`read_pins` turns the points and circles of a pin layer into fixels tangent
to that outline at the goal pose.  The drawing shows the part at its goal pose: the
fixture frame is the drawing's, scaled to metres, with its origin moved to the part
frame's origin (the area centroid unless ``origin`` fixes it).
"""

from dataclasses import dataclass, field as dc_field
import math
from pathlib import Path
from typing import List, Optional, Sequence, Tuple, Union

import numpy as np
from seating_planner.errors import GeometryError, InvalidInputError, ScenarioError
from seating_planner.geometry import Boundary
from seating_planner.input.cad.contours import chain, Contours, Loop, nest
from seating_planner.input.cad.mass import mass_properties
from seating_planner.input.cad.pieces import FlatteningError

#: Length units accepted by ``units`` [m per unit].
UNITS = {'m': 1.0, 'dm': 0.1, 'cm': 0.01, 'mm': 1e-3, 'um': 1e-6, 'in': 0.0254,
         'ft': 0.3048, 'yd': 0.9144}
#: Default chord tolerance of a flattened curve, relative to the outline's size (the
#: diagonal of its bounding box).
DEFAULT_RELATIVE_TOLERANCE = 1e-4
#: Default distance within which a pin must touch the outline, relative to its size.
DEFAULT_PIN_RELATIVE_TOLERANCE = 1e-3
#: End points closer than this share of the drawing's extent are joined.
JOIN_RELATIVE = 1e-6
#: Most vertices of a flattened outline.
MAX_VERTICES = 100000
SUFFIXES = ('.dxf', '.svg')


@dataclass(frozen=True, eq=False)
class Outline:
    """
    What was read of a part's drawing (lengths in metres, points in the part frame).

    Attributes
    ----------
    boundary : Boundary
        The outer contour: ``bspline`` when the drawing's contour is one closed
        uniform cubic B-spline, ``polygon`` otherwise (exact for straight edges).
    exact : bool
        Whether ``boundary`` is the drawn contour exactly (no curve was flattened).
    tolerance : float
        The chord tolerance the curves were flattened within [m]: every point of the
        drawn contour lies within it of ``boundary`` (0 when exact).
    holes : tuple of numpy.ndarray
        The holes' polylines (within ``tolerance``): not used for contact.
    area, centroid, polar_moment
        Net area [m^2], area centroid [m] (part frame: zero unless ``origin`` moved the
        frame) and polar moment of area about the part frame's origin [m^4], from the
        exact curves, holes subtracted.
    origin : numpy.ndarray
        The part frame's origin in drawing units.
    factor : float
        Metres per drawing unit; ``units`` its name.

    """

    path: Path
    layer: Optional[str]
    units: str
    factor: float
    boundary: Boundary
    exact: bool
    tolerance: float
    holes: Tuple[np.ndarray, ...]
    area: float
    centroid: np.ndarray
    polar_moment: float
    origin: np.ndarray
    size: float
    entities: int
    skipped: Tuple[str, ...] = dc_field(default=())
    flip_y: bool = False

    def inertia(self, mass: float) -> float:
        """Return the moment of inertia of a uniform part of ``mass`` about its frame origin."""
        return mass * self.polar_moment / self.area

    def to_part(self, points: np.ndarray, factor: float) -> np.ndarray:
        """Return drawing points (of a drawing with ``factor`` m per unit) in the part frame."""
        return np.asarray(points, dtype=float) * factor - self.origin * self.factor


def _file(path: Union[str, Path], base: Optional[Path], field: str) -> Path:
    if not isinstance(path, (str, Path)) or not str(path):
        raise ScenarioError(f'expected a file name, got {path!r}', field=f'{field}.file')
    path = Path(path)
    if not path.is_absolute() and base is not None:
        path = base / path
    if path.suffix.lower() not in SUFFIXES:
        raise ScenarioError(f'{path.name}: expected a .dxf or .svg drawing',
                            field=f'{field}.file')
    if not path.is_file():
        raise ScenarioError(f'cannot read {path}: no such file', field=f'{field}.file')
    return path


def units_factor(units: Optional[str], field: str) -> Optional[float]:
    """Return metres per unit of a ``units`` value (None stays None)."""
    if units is None:
        return None
    if not isinstance(units, str) or units not in UNITS:
        raise ScenarioError(f'unknown unit {units!r} (one of {", ".join(UNITS)})',
                            field=f'{field}.units')
    return UNITS[units]


def _open(path: Path, units: Optional[str], field: str):
    """Return (kind, document, unit name, metres per drawing unit) of a drawing."""
    override = units_factor(units, field)
    if path.suffix.lower() == '.dxf':
        from seating_planner.input.cad import dxf
        doc = dxf.read_document(path, field)
        name = units or dxf.drawing_units(doc)
        if name is None:
            raise ScenarioError(
                f'{path.name} has no units ($INSUNITS is {doc.header.get("$INSUNITS", 0)}: '
                f'unitless or not a length); give {field}.units (e.g. mm)',
                field=f'{field}.units')
        return 'dxf', doc, name, UNITS[name]
    from seating_planner.input.cad import svg
    doc = svg.read_document(path, field)
    factor = override if override is not None else svg.metres_per_user_unit(doc)
    if factor is None:
        raise ScenarioError(f'{path.name} has no units (the root width '
                            f'{doc.values.get("width", "missing")!r} has no absolute unit); '
                            f'give {field}.units (e.g. mm)', field=f'{field}.units')
    named = [u for u, f in UNITS.items() if abs(f - factor) <= 1e-12 * f]
    return 'svg', doc, units or (named[0] if named else 'user units'), factor


def _tolerance(tolerance, default: float, field: str, error: type) -> float:
    """Return a user's ``{field}.tolerance`` [m], > 0 and finite (``default`` when None)."""
    if tolerance is None:
        return default
    try:
        value = float(tolerance)
    except (TypeError, ValueError):
        raise error(f'expected a number, got {tolerance!r}', field=f'{field}.tolerance') \
            from None
    if not (math.isfinite(value) and value > 0.0):
        raise error(f'must be > 0 [m], got {tolerance!r}', field=f'{field}.tolerance')
    return value


def _extent(loops: Sequence[Loop]) -> Tuple[np.ndarray, float]:
    pts = np.vstack([p.bounds() for loop in loops for p in loop.pieces])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    return 0.5 * (lo + hi), float(np.linalg.norm(hi - lo))


def _shifted(loop: Loop, offset: np.ndarray) -> Loop:
    eye = np.eye(2)
    return Loop([p.transformed(eye, -offset) for p in loop.pieces], list(loop.names))


def _boundary(contours: Contours, exact_points, origin, factor, tol_units, join, field):
    """Return (Boundary, exact) of the outer contour in the part frame [m]."""
    outer = contours.outer
    if exact_points is not None:
        return Boundary('bspline', (exact_points - origin) * factor), True
    straight = all(getattr(p, 'degree', 0) == 1 for p in outer.pieces)
    if straight:
        ring = np.array([p.start for p in outer.pieces])
    else:
        ring = contours.outer_ring
    keep = np.linalg.norm(ring - np.roll(ring, 1, axis=0), axis=1) > join
    ring = ring[keep]
    if len(ring) > MAX_VERTICES:
        raise GeometryError(f'the outline flattens into {len(ring)} vertices at a tolerance '
                            f'of {tol_units:.3g} drawing units (at most {MAX_VERTICES}); give '
                            f'a coarser {field}.tolerance', field=f'{field}.tolerance')
    try:
        return Boundary('polygon', (ring - origin) * factor), straight
    except GeometryError as exc:
        raise GeometryError(f'the outline read is not a valid boundary: {exc.message}',
                            field=field) from None


def read_outline(path: Union[str, Path], layer: Optional[str] = None,
                 units: Optional[str] = None, tolerance: Optional[float] = None,
                 origin: Optional[Sequence[float]] = None, base: Optional[Path] = None,
                 field: str = 'part.boundary') -> Outline:
    """
    Read a part's outline from a DXF or SVG drawing.

    Parameters
    ----------
    path : str or pathlib.Path
        The drawing (``.dxf`` or ``.svg``); relative to ``base`` when given.
    layer : str, optional
        DXF layer, or SVG id (or Inkscape label) of a path, shape or group; None: all.
    units : str, optional
        Drawing unit (a key of :data:`UNITS`): overrides the file's (DXF ``$INSUNITS``,
        SVG root ``width``); required when the file has none.
    tolerance : float, optional
        Chord tolerance of flattened curves [m]; default
        :data:`DEFAULT_RELATIVE_TOLERANCE` times the outline's size.
    origin : (x, y), optional
        The part frame's origin (the centre of mass) in drawing units; default the
        area centroid.
    base : pathlib.Path, optional
        The folder of a relative ``path`` (a scenario file's).
    field : str
        The scenario field named by errors.

    Raises
    ------
    ScenarioError, GeometryError
        One error naming the field, and in the message the entity and the place.

    """
    path = _file(path, base, field)
    kind, doc, unit, factor = _open(path, units, field)
    if kind == 'dxf':
        from seating_planner.input.cad import dxf
        entities, skipped = dxf.read_entities(doc, layer, path, field)
    else:
        from seating_planner.input.cad import svg
        entities, skipped = svg.read_entities(doc, layer, path, field)
    if not entities:
        raise GeometryError(f'no curves in {path.name}' + (f' on layer {layer!r}' if layer
                                                           else ''), field=field)
    probe = [Loop(list(e.pieces), [e.name]) for e in entities]
    centre, extent = _extent(probe)
    if not extent > 0.0:
        raise GeometryError(f'the curves of {path.name} span no area', field=field)
    join = JOIN_RELATIVE * extent
    tol_m = _tolerance(tolerance, DEFAULT_RELATIVE_TOLERANCE * extent * factor, field,
                       ScenarioError)
    tol_units = tol_m / factor
    loops = chain(entities, join, unit if kind == 'dxf' else unit, field)
    try:
        contours = nest(loops, tol_units, unit, field)
    except FlatteningError as exc:
        raise GeometryError(f'tolerance {tol_m:.3g} m is too fine: {exc}',
                            field=f'{field}.tolerance') from None
    props = mass_properties([_shifted(loop, centre) for loop in [contours.outer]
                             + contours.holes], reference=centre)
    if origin is None:
        frame = props.centroid
    else:
        try:
            frame = np.array(origin, dtype=float).reshape(2)
        except (TypeError, ValueError):
            raise ScenarioError(f'expected [x, y] in drawing units, got {origin!r}',
                                field=f'{field}.origin') from None
    exact_points = None
    outer_names = set(contours.outer.names)
    if len(outer_names) == 1:
        for ent in entities:
            if ent.name in outer_names and ent.exact is not None:
                pts = ent.exact
                area = 0.5 * np.sum(pts[:, 0] * np.roll(pts[:, 1], -1)
                                    - np.roll(pts[:, 0], -1) * pts[:, 1])
                exact_points = pts if area > 0 else pts[::-1].copy()
    boundary, exact = _boundary(contours, exact_points, frame, factor, tol_units, join, field)
    offset = (props.centroid - frame) * factor
    polar = props.polar_moment * factor ** 4 + props.area * factor ** 2 * float(offset @ offset)
    holes = tuple((ring - frame) * factor for ring in contours.hole_rings)
    return Outline(path=path, layer=layer, units=unit, factor=factor, boundary=boundary,
                   exact=exact, tolerance=0.0 if exact else tol_m, holes=holes,
                   area=props.area * factor ** 2, centroid=offset, polar_moment=polar,
                   origin=frame, size=extent * factor, entities=len(entities),
                   skipped=tuple(skipped), flip_y=kind == 'svg')


@dataclass(frozen=True, eq=False)
class Pin:
    """
    A pin of the fixture drawing, and the fixel it makes (part frame at the goal, metres).

    ``position`` is the pin's point nearest the outline, ``normal`` the unit normal
    there pointing into the part, ``gap`` the distance from the pin to the outline
    (negative: it overlaps the part).
    """

    name: str
    centre: np.ndarray
    radius: float
    position: np.ndarray
    normal: np.ndarray
    gap: float


def _nearest(boundary: Boundary, point: np.ndarray) -> Tuple[np.ndarray, int, float]:
    """Return the boundary point nearest ``point``, its segment and parameter."""
    if boundary.kind == 'polygon':
        a = boundary.points
        d = np.roll(a, -1, axis=0) - a
        t = np.clip(np.einsum('ij,ij->i', point - a, d) / np.einsum('ij,ij->i', d, d), 0, 1)
        q = a + t[:, None] * d
        k = int(np.argmin(np.linalg.norm(q - point, axis=1)))
        return q[k], k, float(t[k])
    m = 256
    pts = boundary.polyline(m)[:-1]
    k = int(np.argmin(np.linalg.norm(pts - point, axis=1)))
    seg, tau = k // m, (k % m) / m
    best = (float(np.linalg.norm(pts[k] - point)), seg, tau)
    starts = [(seg, tau)] + ([((seg - 1) % boundary.n_segments, 1.0)] if tau == 0 else [])
    for s0, t in starts:
        for _ in range(30):             # Newton on (s(t) - p) . s'(t) = 0
            p = boundary.evaluate(s0, t)[0]
            d1 = boundary.tangent(s0, t)[0]
            lo, hi = max(t - 1e-6, 0.0), min(t + 1e-6, 1.0)
            d2 = (boundary.tangent(s0, hi)[0] - boundary.tangent(s0, lo)[0]) / (hi - lo)
            df = float(d1 @ d1 + (p - point) @ d2)
            if df <= 0:
                break
            t = min(max(t - float((p - point) @ d1) / df, 0.0), 1.0)
        dist = float(np.linalg.norm(boundary.evaluate(s0, t)[0] - point))
        if dist < best[0]:
            best = (dist, s0, t)
    _, seg, tau = best
    return boundary.evaluate(seg, tau)[0], seg, tau


def pin_fixel(outline: Outline, name: str, centre: np.ndarray, radius: float,
              tolerance: float, field: str) -> Pin:
    """Return the fixel of a pin (centre in the part frame, metres) tangent to the outline."""
    boundary = outline.boundary
    nearest, seg, tau = _nearest(boundary, centre)
    dist = float(np.linalg.norm(nearest - centre))
    gap = dist - radius
    where = f'({centre[0]:.6g}, {centre[1]:.6g}) m'
    if radius > 0.0 and boundary.contains(centre):
        raise GeometryError(f'pin {name} at {where} has its centre inside the part',
                            field=field)
    if abs(gap) > tolerance:
        raise GeometryError(
            f'pin {name} at {where} does not touch the outline: gap {gap:.6g} m '
            f'(tolerance {tolerance:.3g} m); the nearest outline point is '
            f'({nearest[0]:.6g}, {nearest[1]:.6g}) m', field=field)
    if radius > 0.0 and dist > 0.0:
        normal = (nearest - centre) / dist
        position = centre + radius * normal
    else:
        if boundary.kind == 'polygon' and min(tau, 1.0 - tau) * boundary.segment_lengths()[
                seg] <= tolerance:
            raise GeometryError(f'point pin {name} at {where} lies on a corner of the outline: '
                                'its normal is undefined (draw a round pin, a CIRCLE)',
                                field=field)
        normal = boundary.inward_normal(seg, tau)[0]
        position = centre
    return Pin(name, centre, radius, position, normal, gap)


def read_pins(path: Union[str, Path], layer: str, outline: Outline,
              units: Optional[str] = None, tolerance: Optional[float] = None,
              base: Optional[Path] = None, field: str = 'fixels') -> List[Pin]:
    """
    Read the pins of a fixture drawing: POINT and CIRCLE (DXF) or ``<circle>`` (SVG).

    The drawing shares the part drawing's coordinates (the part at its goal pose).
    ``tolerance`` [m] (default :data:`DEFAULT_PIN_RELATIVE_TOLERANCE` times the
    outline's size) is how far a pin may be from touching the outline.

    Raises
    ------
    ScenarioError, GeometryError
        Naming the pin (entity handle or id) and its gap.

    """
    if not isinstance(layer, str) or not layer:
        raise ScenarioError('is required: the layer (DXF) or group id (SVG) of the pins',
                            field=f'{field}.layer')
    path = _file(path, base, field)
    kind, doc, _, factor = _open(path, units, field)
    if kind == 'dxf':
        from seating_planner.input.cad import dxf
        raw = dxf.read_pins(doc, layer, path, field)
    else:
        from seating_planner.input.cad import svg
        raw = svg.read_pins(doc, layer, path, field)
    if not raw:
        raise GeometryError(f'no pins (POINT or CIRCLE) on layer {layer!r} of {path.name}',
                            field=f'{field}.layer')
    tol = _tolerance(tolerance, DEFAULT_PIN_RELATIVE_TOLERANCE * outline.size, field,
                     InvalidInputError)
    return [pin_fixel(outline, name, outline.to_part(centre, factor), radius * factor, tol,
                      field) for name, centre, radius in raw]
