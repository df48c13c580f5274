"""
Admissible pin sites: pins on the plate that touch the part's outline at the goal pose.

The fixture frame is the goal frame: the outline at the goal pose is ``part.boundary`` as
given.  For every hole (a candidate pin centre) ``c`` the nearest outline point ``p`` and
its distance ``d`` are found (exactly on a polygon, on a B-spline by a dense polyline then
a local refinement on the curve).  A hole is

- ``inside`` when it lies in the part (no pin there);
- ``intersects`` when ``d < pin_radius``: a pin there overlaps the part at the goal;
- ``far`` when ``d > pin_radius + tolerance``: the pin does not touch;
- ``corner`` when ``p`` is a polygon vertex: a pin against a corner has no contact normal
  of its own (the planner's contacts need one);
- else a **site**: a pin of radius ``d`` (between ``pin_radius`` and ``pin_radius +
  tolerance``: a real lattice offers a few pin diameters, or eccentric pins) touches the
  outline at ``p`` with the normal ``(p - c) / d``, from the pin into the part.

A holes lattice puts pins only at holes, so an exact tangency is rare: the tolerance is
what makes a plate usable (design.plate.tolerance, default a tenth of the pitch).  The
fixel given to the planner is ``p`` moved 1 um towards the pin, as in the shipped
fixtures (their contacts are then closed to within 1 um at the goal pose).
"""

from dataclasses import dataclass
from typing import Dict, List, Tuple

import numpy as np

#: Samples per B-spline segment of the coarse nearest-point search.
BSPLINE_SAMPLES = 256
#: The fixel lies this far [m] outside the outline, towards the pin.
FIXEL_OFFSET = 1e-6
#: Contact parameters this close to 0 or 1 on a polygon edge are its vertices.
CORNER_TAU = 1e-9

REASONS = ('inside', 'intersects', 'far', 'corner')


@dataclass(frozen=True)
class Site:
    """
    A pin at a hole that touches the outline.

    Attributes
    ----------
    index : int
        Position in the list of sites (fixtures name their sites by it).
    hole : tuple of float
        The pin's centre (fixture frame).
    radius : float
        The pin radius that touches (the hole's distance to the outline).
    contact : tuple of float
        The touching point on the outline.
    normal : tuple of float
        Unit contact normal, from the pin into the part.
    segment : int
        Boundary segment of the contact; ``tau`` its parameter.

    """

    index: int
    hole: Tuple[float, float]
    radius: float
    contact: Tuple[float, float]
    normal: Tuple[float, float]
    segment: int
    tau: float

    def fixel(self, friction: float) -> dict:
        """Return the scenario's fixel of this pin (``fixels:`` entry)."""
        c = np.asarray(self.contact) - FIXEL_OFFSET * np.asarray(self.normal)
        return {'position': [float(c[0]), float(c[1])],
                'normal': [float(self.normal[0]), float(self.normal[1])],
                'friction': float(friction)}


def _nearest_on_segments(a: np.ndarray, b: np.ndarray, holes: np.ndarray):
    """Return (distance, point, edge, t) of each hole's nearest point on segments a[i]-b[i]."""
    ab = b - a                                              # (E, 2)
    rel = holes[:, None, :] - a[None, :, :]                 # (H, E, 2)
    length2 = np.maximum(np.einsum('ij,ij->i', ab, ab), 1e-300)
    t = np.clip(np.einsum('hej,ej->he', rel, ab) / length2, 0.0, 1.0)
    points = a[None] + t[..., None] * ab[None]
    dist = np.linalg.norm(holes[:, None, :] - points, axis=-1)
    edge = np.argmin(dist, axis=1)
    rows = np.arange(len(holes))
    return dist[rows, edge], points[rows, edge], edge, t[rows, edge]


def nearest_points(boundary, holes: np.ndarray):
    """
    Return the nearest outline point of each hole.

    Returns
    -------
    distance : numpy.ndarray, (n,)
    point : numpy.ndarray, (n, 2)
    segment : numpy.ndarray of int, (n,)
    tau : numpy.ndarray, (n,)

    """
    holes = np.asarray(holes, dtype=float).reshape(-1, 2)
    if boundary.kind == 'polygon':
        ring = np.asarray(boundary.points, dtype=float)
        return _nearest_on_segments(ring, np.roll(ring, -1, axis=0), holes)
    m = BSPLINE_SAMPLES
    poly = boundary.polyline(m)
    dist, point, edge, t = _nearest_on_segments(poly[:-1], poly[1:], holes)
    segment = edge // m
    tau = (edge % m + t) / m
    for i in range(len(holes)):                 # refine on the curve, two grid rounds
        lo, hi = tau[i] - 1.0 / m, tau[i] + 1.0 / m
        seg = int(segment[i])
        for _ in range(2):
            grid = np.linspace(lo, hi, 65)
            pts = boundary.evaluate(seg, np.clip(grid, 0.0, 1.0))
            d = np.linalg.norm(pts - holes[i], axis=1)
            k = int(np.argmin(d))
            step = grid[1] - grid[0]
            lo, hi = grid[k] - step, grid[k] + step
        tau[i] = float(np.clip(grid[k], 0.0, 1.0))
        point[i] = pts[k]
        dist[i] = d[k]
    return dist, point, segment, tau


def admissible_sites(boundary, holes: np.ndarray, pin_radius: float,
                     tolerance: float) -> Tuple[List[Site], Dict[str, int]]:
    """
    Return the sites among ``holes`` and how many holes each reason excluded.

    Parameters
    ----------
    boundary : seating_planner.Boundary
        The part's outline at the goal pose (fixture frame).
    holes : array_like, (n, 2)
        Candidate pin centres.
    pin_radius, tolerance : float
        See the module docstring.

    Returns
    -------
    sites : list of Site
        In hole order.
    counts : dict
        ``{'holes': n, 'inside': .., 'intersects': .., 'far': .., 'corner': ..,
        'sites': ..}``.

    """
    holes = np.asarray(holes, dtype=float).reshape(-1, 2)
    counts = {'holes': len(holes), **{r: 0 for r in REASONS}, 'sites': 0}
    if not len(holes):
        return [], counts
    scale = float(boundary.scale)
    eps = 1e-9 * scale
    # Only holes near the outline need the exact test; a bounding-box cut keeps it cheap.
    lo = np.min(boundary.polyline(8), axis=0) - pin_radius - tolerance - 1e-6 * scale
    hi = np.max(boundary.polyline(8), axis=0) + pin_radius + tolerance + 1e-6 * scale
    near = np.all((holes >= lo) & (holes <= hi), axis=1)
    counts['far'] += int(np.count_nonzero(~near))
    index = np.flatnonzero(near)
    sites: List[Site] = []
    if not len(index):
        return sites, counts
    dist, point, segment, tau = nearest_points(boundary, holes[index])
    for k, i in enumerate(index):
        d = float(dist[k])
        if boundary.contains(holes[i]):
            counts['inside'] += 1
            continue
        if d > pin_radius + tolerance + eps:
            counts['far'] += 1
            continue
        if d < pin_radius - eps:
            counts['intersects'] += 1
            continue
        if boundary.kind == 'polygon' and not CORNER_TAU < tau[k] < 1.0 - CORNER_TAU:
            counts['corner'] += 1
            continue
        if d <= eps:            # a zero-radius pin on the outline: the outline's normal
            seg, t = int(segment[k]), float(tau[k])
            tangent = boundary.tangent(seg, t)[0]
            normal = np.array([-tangent[1], tangent[0]]) / np.linalg.norm(tangent)
        else:
            normal = (point[k] - holes[i]) / d
        sites.append(Site(index=len(sites), hole=(float(holes[i][0]), float(holes[i][1])),
                          radius=d, contact=(float(point[k][0]), float(point[k][1])),
                          normal=(float(normal[0]), float(normal[1])),
                          segment=int(segment[k]), tau=float(tau[k])))
    counts['sites'] = len(sites)
    return sites, counts
