"""
Closed contours from the curve pieces of a drawing: chained, checked, nested.

The entities of a layer (each a chain of :mod:`seating_planner.input.cad.pieces`) are
joined end to end into closed loops; every loop is turned counter-clockwise and
checked for self-intersection on its flattening; the one loop that holds all
others is the outer contour and the loops inside it are holes.  Every refusal is a
:class:`~seating_planner.errors.GeometryError` naming the entity and the place.
"""

from dataclasses import dataclass
from typing import List, Optional, Sequence, Tuple

import numpy as np
from seating_planner.errors import GeometryError
from seating_planner.geometry.boundary import _first_self_intersection


@dataclass(frozen=True)
class Entity:
    """
    One drawing entity: its name for messages (type and handle or id) and its pieces.

    ``exact`` holds the control points when the entity is a closed uniform cubic
    B-spline (the library's ``bspline`` boundary kind represents it exactly).
    """

    name: str
    pieces: Tuple
    exact: Optional[np.ndarray] = None


@dataclass
class Loop:
    """A closed chain of pieces, each with the name of the entity it came from."""

    pieces: List
    names: List[str]

    def green(self) -> np.ndarray:
        """Return the summed Green's integrals (positive area: counter-clockwise)."""
        return np.sum([p.green() for p in self.pieces], axis=0)

    def reverse(self) -> None:
        """Run the loop the other way (in place)."""
        self.pieces = [p.reversed() for p in reversed(self.pieces)]
        self.names = self.names[::-1]

    def flatten(self, tolerance: float) -> Tuple[np.ndarray, np.ndarray]:
        """Return the polygon within ``tolerance`` and, per vertex, the index of its piece."""
        rings, owner = [], []
        for k, piece in enumerate(self.pieces):
            pts = piece.flatten(tolerance)
            rings.append(pts)
            owner.append(np.full(len(pts), k))
        return np.vstack(rings), np.concatenate(owner)

    def describe(self) -> str:
        """Return the names of the loop's entities, for a message."""
        unique = list(dict.fromkeys(self.names))
        more = f' and {len(unique) - 3} more' if len(unique) > 3 else ''
        return ', '.join(unique[:3]) + more


def _fmt(point: np.ndarray, unit: str) -> str:
    return f'({point[0]:.6g}, {point[1]:.6g}) {unit}'.rstrip()


def chain(entities: Sequence[Entity], join: float, unit: str, field: str) -> List[Loop]:
    """
    Join entities end to end into closed loops.

    Parameters
    ----------
    entities : sequence of Entity
        Each a chain of pieces, in order.
    join : float
        End points closer than this (drawing units) are the same point.
    unit : str
        The drawing unit, for messages.
    field : str
        The field named by an error.

    Raises
    ------
    GeometryError
        An open contour: the gap and where it is.

    """
    loops: List[Loop] = []
    free = []
    for ent in entities:
        pieces = list(ent.pieces)
        names = [ent.name] * len(pieces)
        if len(pieces) == 1 and pieces[0].is_closed or \
                np.linalg.norm(pieces[0].start - pieces[-1].end) <= join and len(pieces) > 1:
            loops.append(Loop(pieces, names))
        else:
            free.append(Loop(pieces, names))
    while free:
        current = free.pop(0)
        while True:
            start, end = current.pieces[0].start, current.pieces[-1].end
            if np.linalg.norm(end - start) <= join:
                loops.append(current)
                break
            best, best_gap, flip = None, np.inf, False
            for k, other in enumerate(free):
                for reverse, point in ((False, other.pieces[0].start),
                                       (True, other.pieces[-1].end)):
                    gap = float(np.linalg.norm(point - end))
                    if gap < best_gap:
                        best, best_gap, flip = k, gap, reverse
            if best is None or best_gap > join:
                closing = float(np.linalg.norm(end - start))
                gap = min(best_gap, closing)
                raise GeometryError(
                    f'open contour: {current.names[-1]} ends at {_fmt(end, unit)}, and the '
                    f'nearest other end is {gap:.6g} {unit} away (joins within {join:.3g} '
                    f'{unit}); contour so far: {current.describe()}'.replace('  ', ' '),
                    field=field)
            other = free.pop(best)
            if flip:
                other.reverse()
            current.pieces += other.pieces
            current.names += other.names
    return loops


def _inside(point: np.ndarray, ring: np.ndarray) -> bool:
    """Return whether ``point`` lies inside the polygon ``ring`` (crossing number)."""
    x, y = point
    a = ring
    b = np.roll(ring, -1, axis=0)
    crosses = (a[:, 1] > y) != (b[:, 1] > y)
    with np.errstate(divide='ignore', invalid='ignore'):
        xs = a[:, 0] + (y - a[:, 1]) * (b[:, 0] - a[:, 0]) / (b[:, 1] - a[:, 1])
    return bool(np.count_nonzero(crosses & (xs > x)) % 2)


@dataclass
class Contours:
    """The outer contour and the holes of a layer, counter-clockwise, flattened."""

    outer: Loop
    holes: List[Loop]
    outer_ring: np.ndarray
    hole_rings: List[np.ndarray]


def nest(loops: List[Loop], tolerance: float, unit: str, field: str) -> Contours:
    """
    Orient, check and nest closed loops into one outer contour and its holes.

    Raises
    ------
    GeometryError
        A loop that encloses no area or intersects itself; two loops of which neither
        holds the other (two candidate outer contours); a loop inside a hole.

    """
    if not loops:
        raise GeometryError('no closed contour found', field=field)
    rings = []
    for loop in loops:
        ring, owner = loop.flatten(tolerance)
        if len(ring) < 3:
            raise GeometryError(f'contour of {loop.describe()} has fewer than 3 vertices',
                                field=field)
        crossing = _first_self_intersection(ring)
        if crossing is not None:
            i, j = crossing
            a = loop.names[owner[i]]
            b = loop.names[owner[j]]
            where = 0.5 * (ring[i] + ring[(i + 1) % len(ring)])
            raise GeometryError(
                f'self-intersecting contour: {a} crosses {b} near {_fmt(where, unit)}',
                field=field)
        area = loop.green()[0]
        if abs(area) <= 0.0:
            raise GeometryError(f'contour of {loop.describe()} encloses no area', field=field)
        if area < 0:
            loop.reverse()
            ring = ring[::-1]
        rings.append(ring)
    areas = [abs(loop.green()[0]) for loop in loops]
    order = np.argsort(areas)[::-1]
    outer = int(order[0])
    others = [int(k) for k in order[1:]]
    for k in others:
        if not _inside(rings[k][0], rings[outer]):
            raise GeometryError(
                f'two candidate outer contours: {loops[outer].describe()} (area '
                f'{areas[outer]:.6g} {unit}^2) and {loops[k].describe()} (area '
                f'{areas[k]:.6g} {unit}^2), neither inside the other; put the part alone '
                f'on its layer (part.boundary.layer)', field=field)
    for k in others:
        for m in others:
            if m != k and areas[m] > areas[k] and _inside(rings[k][0], rings[m]):
                raise GeometryError(
                    f'contour of {loops[k].describe()} lies inside the hole '
                    f'{loops[m].describe()}: an island in a hole is not a part', field=field)
    holes = []
    for k in others:
        loops[k].reverse()      # holes run clockwise: their integrals subtract
        holes.append(loops[k])
    return Contours(outer=loops[outer], holes=holes, outer_ring=rings[outer],
                    hole_rings=[rings[k][::-1] for k in others])
