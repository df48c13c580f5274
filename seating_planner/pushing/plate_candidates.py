r"""
A flat plate's pushes that rest on two points of the part once it is seated.

A plate touching the part at one point lets the part turn under it; a plate
touching it at two points holds the turn, as a round tip in a notch does.  At
the goal pose (where the part frame is the fixture frame) the plate can rest on
two points in two ways: its face along an edge of the part's convex hull that
bridges a concavity no wider than the plate (:func:`flush_lines`), or its two
corners on the part across a wider concavity (:func:`straddle_lines`).  Each
such line, fixed in the fixture frame, becomes a candidate at the part's start
pose (:func:`plate_candidates`).
See ``doc/verification.md``.
"""

import math
from typing import List, Tuple

import numpy as np
import numpy.typing as npt
from scipy.spatial import ConvexHull

from seating_planner.geometry import pose_matrix
from seating_planner.pushing.candidates import Candidate

#: The outline is resampled every this times the part size to find the plate's corners.
DENSE_RTOL = 0.005
#: A straddling plate's face is at least this times the part size from the part between
#: its corners (a chord along a straight edge is a plate flat on it: a flush push).
STRADDLE_DEPTH_RTOL = 0.002
#: Straddling lines whose first corners are nearer than this times the part size
#: along the outline are one push.
STRADDLE_SPACING_RTOL = 0.01
#: Outline points within this times the part size of a hull edge are on the hull.
HULL_RTOL = 1e-9
#: Tolerance of "no point of the part in front of the plate's face", times the part size.
FACE_RTOL = 1e-6


def flush_lines(outline: npt.ArrayLike, width: float) -> List[Tuple[np.ndarray, np.ndarray]]:
    r"""
    Return the lines of a plate flush with the part's convex hull across a concavity.

    Each edge :math:`(a, b)` of the convex hull of the outline (goal pose) that
    bridges a concavity (its ends are not neighbouring outline points) no wider
    than the plate gives the line along its inward normal :math:`\hat n` through
    its midpoint: the plate rests on both rims.  A polygon's own faces are not
    flush lines: a plate flat on a face touches it along a segment, and how the
    contact force spreads over it (hence whether the part turns) is not what two
    rigid-body engines agree on (a plate on the trapezoid's slanted face seats in
    0.97 of the library's rollouts and 0.33 of the independent oracle's).

    Returns
    -------
    list of (point, direction)
        Fixture frame at the goal pose: the centre of the plate's face when seated,
        and :math:`\hat n`.

    """
    poly = np.asarray(outline, dtype=float)
    n = len(poly)
    hull = ConvexHull(poly)
    # the outline points on the hull, collinear ones included, in the outline's order
    # (counter-clockwise, as the hull's)
    distance = np.max(poly @ hull.equations[:, :2].T + hull.equations[:, 2], axis=1)
    index = np.flatnonzero(distance >= -HULL_RTOL * float(np.max(np.abs(poly))))
    out = []
    for i, j in zip(index, np.roll(index, -1)):
        a, b = poly[i], poly[j]
        length = float(np.linalg.norm(b - a))
        if (j - i) % n == 1 or length > width:
            continue                                # a face or a convex stretch; too wide
        t = (b - a) / length
        out.append((0.5 * (a + b), np.array([-t[1], t[0]])))   # inward: counter-clockwise
    return out


def straddle_lines(outline: npt.ArrayLike, width: float, part_size: float
                   ) -> List[Tuple[np.ndarray, np.ndarray]]:
    r"""
    Return the lines of a plate whose two corners rest on the part across a concavity.

    On the outline (goal pose, resampled every :data:`DENSE_RTOL` times the
    part size), each chord :math:`(p, q)` of length ``width`` is the plate's
    face when no point of the part whose projection on the chord falls within
    it lies in front of it, and the chord is at least
    :data:`STRADDLE_DEPTH_RTOL` times the part size from the part at its
    midpoint.  The plate pushes along the chord's normal :math:`\hat n` towards
    the part.  Chords whose first corners are within
    :data:`STRADDLE_SPACING_RTOL` times the part size along the outline are
    one push (the first is kept).

    Returns
    -------
    list of (point, direction)
        Fixture frame at the goal pose: the chord's midpoint and :math:`\hat n`.

    """
    dense = _resample(np.asarray(outline, dtype=float), DENSE_RTOL * part_size)
    tol = FACE_RTOL * part_size
    out, last = [], -math.inf
    step = DENSE_RTOL * part_size
    for k, p in enumerate(dense):
        if k * step - last < STRADDLE_SPACING_RTOL * part_size:
            continue
        r = np.linalg.norm(dense - p, axis=1) - width
        crossings = np.flatnonzero(np.sign(r[:-1]) * np.sign(r[1:]) < 0)
        for j in crossings[crossings > k]:
            q = _on_circle(p, width, dense[j], dense[j + 1])
            e = (q - p) / float(np.linalg.norm(q - p))
            mid = 0.5 * (p + q)
            if _distance(dense, mid) <= STRADDLE_DEPTH_RTOL * part_size:
                continue
            rel = dense - mid
            within = np.abs(rel @ e) <= 0.5 * width - tol
            for sign in (1.0, -1.0):
                d = sign * np.array([-e[1], e[0]])
                if np.all(rel[within] @ d >= -tol):
                    out.append((mid, d))
                    last = k * step
                    break
    return out


def plate_candidates(outline: npt.ArrayLike, pose: npt.ArrayLike, width: float,
                     samples_per_segment: int, part_size: float) -> Tuple[Candidate, ...]:
    """
    Return the flush, then the straddling plate pushes as candidates at the start pose.

    Parameters
    ----------
    outline : array_like
        ``(n, 2)`` the part's closed outline, counter-clockwise, part frame
        (:func:`seating_planner.execution.mujoco_model.outline`; the goal pose is the
        identity).
    pose : array_like
        ``(3,)`` the part's start pose: a line fixed in the fixture frame is
        expressed in the part frame there (``position`` is the plate's face centre
        when seated, a point of the line).
    width : float
        The plate's width [m].
    samples_per_segment : int
        Outline points per boundary segment (1 for a polygon): the candidate's
        ``segment`` and ``tau`` are those of the outline point nearest its line's
        point.
    part_size : float
        [m].

    Returns
    -------
    tuple of Candidate

    """
    poly = np.asarray(outline, dtype=float)
    rot, _ = pose_matrix(pose)
    start = np.asarray(pose, dtype=float)[:2]
    m = int(samples_per_segment)
    out = []
    for source, lines in (('flush', flush_lines(poly, width)),
                          ('straddle', straddle_lines(poly, width, part_size))):
        for point, normal in lines:
            k = int(np.argmin(np.linalg.norm(poly - point, axis=1)))
            out.append(Candidate(rot.T @ (point - start), rot.T @ normal, k // m,
                                 (k % m) / m, source))
    return tuple(out)


def _distance(poly: np.ndarray, point: np.ndarray) -> float:
    """Return the distance from ``point`` to the closed polygon's edges."""
    edge = np.roll(poly, -1, axis=0) - poly
    lam = np.clip(np.einsum('ij,ij->i', point - poly, edge) /
                  np.maximum(np.einsum('ij,ij->i', edge, edge), 1e-300), 0.0, 1.0)
    return float(np.min(np.linalg.norm(poly + lam[:, None] * edge - point, axis=1)))


def _on_circle(centre: np.ndarray, radius: float, a: np.ndarray, b: np.ndarray
               ) -> np.ndarray:
    """Return the point of segment ``(a, b)`` at ``radius`` from ``centre`` (it crosses)."""
    ab, ac = b - a, a - centre
    qa, qb, qc = float(ab @ ab), 2.0 * float(ab @ ac), float(ac @ ac) - radius * radius
    root = math.sqrt(max(qb * qb - 4.0 * qa * qc, 0.0))
    lams = [lam for lam in ((-qb - root) / (2.0 * qa), (-qb + root) / (2.0 * qa))
            if -1e-12 <= lam <= 1.0 + 1e-12]
    return a + min(max(lams[0] if lams else 0.5, 0.0), 1.0) * ab


def _resample(poly: np.ndarray, step: float) -> np.ndarray:
    """Return the closed polygon's points with at most ``step`` between neighbours."""
    out = []
    for a, b in zip(poly, np.roll(poly, -1, axis=0)):
        m = max(1, int(math.ceil(float(np.linalg.norm(b - a)) / step)))
        out.append(a + (b - a) * (np.arange(m) / m)[:, None])
    return np.vstack(out)
