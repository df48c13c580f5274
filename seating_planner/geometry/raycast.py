"""
Ray casting against boundaries, and the contacts of fixels with a part.

Exact ray-segment intersections from the roots of the Bezier segments; a fixel's gap is
the distance along its normal ray to the part (:func:`fixel_contacts`).
"""

from dataclasses import dataclass
import math
from typing import Sequence, Tuple, TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from seating_planner.errors import GeometryError, InvalidInputError
from seating_planner.geometry.bezier import (
    _bernstein_scalar, _roots_unit_interval, bezier_eval, RELATIVE_TOLERANCE)
from seating_planner.geometry.frames import _rotation, cross2, pose_matrix, to_fixture

if TYPE_CHECKING:  # pragma: no cover
    from seating_planner.geometry.boundary import Boundary


@dataclass(frozen=True)
class _Cast:
    """Result of casting ``k`` rays (part frame): arrays from _cast, lists from _cast_polygon."""

    hit: np.ndarray        # (k,) bool: the forward ray (s >= 0) meets the boundary
    distance: np.ndarray   # (k,) first hit distance (NaN if none)
    segment: np.ndarray    # (k,) int segment of the first hit (-1 if none)
    tau: np.ndarray        # (k,) local parameter of the first hit (NaN if none)
    crossings: np.ndarray  # (k,) int boundary crossings of the forward ray, s > tolerance
    on_line: np.ndarray    # (k,) bool: the origin lies on the boundary (|s| <= tolerance)
    tolerance: np.ndarray  # (k,) the distance tolerance used


def _cast(bez: np.ndarray, origins: np.ndarray, dirs: np.ndarray) -> _Cast:
    r"""
    Cast rays against Bezier segments, all in the same frame.

    Parameters
    ----------
    bez : numpy.ndarray, shape (n, d + 1, 2)
        Segments of a closed curve, in order.
    origins, dirs : numpy.ndarray, shape (k, 2)
        Ray origins and unit directions.

    Notes
    -----
    For ray ``r`` and segment ``i`` the signed distance of the curve from the
    line and the coordinate along the line,

    .. math::

        f(\tau) = \hat{d} \times (B_i(\tau) - o), \qquad
        s(\tau) = \hat{d} \cdot (B_i(\tau) - o),

    are polynomials of the segment's degree whose Bernstein coefficients are
    those expressions applied to the control points.  Intersections with the
    line are the real roots of ``f`` in [0, 1]; a segment lying on the line
    (``f`` identically zero) contributes its ends and the roots of ``s``.
    Crossings are counted with the half-open rule: the curve is split at the
    roots into pieces classified as *above* (``f > tol``) or not, and every
    change of class around the closed curve at a point with ``s > tol`` is a
    crossing (tangencies give two changes at one point, so parity is robust).

    """
    k, n, d1 = origins.shape[0], bez.shape[0], bez.shape[1]
    rel = bez[None, :, :, :] - origins[:, None, None, :]           # (k, n, d+1, 2)
    tol = RELATIVE_TOLERANCE * np.max(np.abs(rel), axis=(1, 2, 3))  # (k,)
    dd = dirs[:, None, None, :]
    f = cross2(dd, rel)                                            # (k, n, d+1)
    s = np.sum(dd * rel, axis=-1)                                  # (k, n, d+1)
    fr = _roots_unit_interval(f.reshape(k * n, d1)).reshape(k, n, 3)
    flat = np.max(np.abs(f), axis=2) <= tol[:, None]               # (k, n) segment on the line
    fr[flat] = np.nan
    cand = np.full((k, n, 8), np.nan)
    cand[:, :, :3] = fr
    if np.any(flat):
        sub = np.full((int(np.count_nonzero(flat)), 5), np.nan)
        sub[:, 0] = 0.0
        sub[:, 1] = 1.0
        sub[:, 2:] = _roots_unit_interval(s[flat])
        cand[flat, 3:] = sub
    ok = ~np.isnan(cand)
    s_c = _bernstein_scalar(s[:, :, None, :], np.where(ok, cand, 0.0))   # (k, n, 8)
    s_c = np.where(ok, s_c, np.nan)
    tol3 = tol[:, None, None]
    on_line = np.any(np.abs(s_c) <= tol3, axis=(1, 2))
    fwd = ok & (s_c >= -tol3)
    s_f = np.where(fwd, np.maximum(s_c, 0.0), np.inf).reshape(k, n * 8)
    best = np.argmin(s_f, axis=1)
    hit = np.isfinite(s_f[np.arange(k), best])
    distance = np.where(hit, s_f[np.arange(k), best], np.nan)
    distance = np.where(distance <= tol, 0.0, distance)
    segment = np.where(hit, best // 8, -1)
    tau = np.where(hit, cand.reshape(k, n * 8)[np.arange(k), best], np.nan)
    # Crossing count of the forward ray (half-open rule on the sign of f).
    brk = np.concatenate([np.zeros((k, n, 1)), np.where(np.isnan(fr), 1.0, fr),
                          np.ones((k, n, 1))], axis=2)
    brk = np.sort(brk, axis=2)                                     # (k, n, 5)
    mid = 0.5 * (brk[:, :, :-1] + brk[:, :, 1:])                   # (k, n, 4)
    above = _bernstein_scalar(f[:, :, None, :], mid) > tol3
    above = above.reshape(k, n * 4)
    change = above != np.roll(above, -1, axis=1)
    s_at = _bernstein_scalar(s[:, :, None, :], brk[:, :, 1:]).reshape(k, n * 4)
    crossings = np.sum(change & (s_at > tol[:, None]), axis=1)
    return _Cast(hit=hit, distance=distance, segment=segment.astype(int), tau=tau,
                 crossings=crossings.astype(int), on_line=on_line, tolerance=tol)


def _as_lists(cast: _Cast) -> _Cast:
    """Return ``cast`` with its arrays as lists (the form :func:`_cast_polygon` returns)."""
    return _Cast(hit=cast.hit.tolist(), distance=cast.distance.tolist(),
                 segment=cast.segment.tolist(), tau=cast.tau.tolist(),
                 crossings=cast.crossings.tolist(), on_line=cast.on_line.tolist(),
                 tolerance=cast.tolerance.tolist())


#: Polygons with at most this many segments have their fixel rays cast in plain floats
#: (:func:`_cast_polygon`); larger ones, and B-splines, by the batched :func:`_cast`.
PLAIN_CAST_SEGMENTS = 32


def _root_linear(f0: float, f1: float) -> float:
    """Return the root in [0, 1] of ``(1 - t) f0 + t f1``, or NaN: :func:`_roots_linear`, one."""
    slope = f1 - f0
    if not abs(slope) > 1e-7 * max(abs(f0), abs(slope)):
        return math.nan
    t = -f0 / slope
    if not -1e-9 <= t <= 1.0 + 1e-9:
        return math.nan
    return 0.0 if t < 0.0 else (1.0 if t > 1.0 else t)


def _cast_polygon(ring: Sequence[Tuple[float, float]], origins: Sequence[Sequence[float]],
                  dirs: Sequence[Sequence[float]]) -> _Cast:
    r"""
    Cast rays against a polygon in plain floats: :func:`_cast` for degree 1, a few rays.

    Segment ``i`` runs from ``ring[i]`` to ``ring[i + 1 mod n]``; with the vertices
    relative to the ray origin, :math:`f_j = \hat{d} \times (p_j - o)` and
    :math:`s_j = \hat{d} \cdot (p_j - o)`, the segment's line coordinates are
    :math:`f(\tau) = (1 - \tau) f_i + \tau f_{i+1}` and likewise :math:`s(\tau)`.
    The arithmetic is :func:`_cast`'s, operation for operation (a two-term numpy sum
    is ``a + b + 0.0``: it never returns -0.0), so the results are bit-for-bit equal
    (test/test_fast_geometry.py compares them).  Returns a :class:`_Cast` of lists.
    """
    n = len(ring)
    hits, distances, segments, taus, crossings, on_lines, tols = [], [], [], [], [], [], []
    for (ox, oy), (dx, dy) in zip(origins, dirs):
        f, s, size = [], [], 0.0
        for px, py in ring:
            rx, ry = px - ox, py - oy
            f.append(dx * ry - dy * rx)
            s.append(dx * rx + dy * ry + 0.0)
            size = max(size, abs(rx), abs(ry))
        tol = RELATIVE_TOLERANCE * size
        best, best_seg, best_tau, on_line = math.inf, -1, math.nan, False
        pieces = []     # (f > tol at the middle, s > tol at the end) of each piece
        for i in range(n):
            j = i + 1 if i + 1 < n else 0
            f0, f1, s0, s1 = f[i], f[j], s[i], s[j]
            if max(abs(f0), abs(f1)) <= tol:        # the segment lies on the line
                root = math.nan
                candidates = (0.0, 1.0, _root_linear(s0, s1))
            else:
                root = _root_linear(f0, f1)
                candidates = (root,)
            for t in candidates:
                if t != t:                          # NaN: no candidate
                    continue
                st = (1.0 - t) * s0 + t * s1 + 0.0
                if abs(st) <= tol:
                    on_line = True
                if st >= -tol:
                    d = st if st > 0.0 else 0.0     # np.maximum(st, 0.0)
                    if d < best:                    # the first smallest, as np.argmin
                        best, best_seg, best_tau = d, i, t
            # The pieces between the sorted breaks 0, root (1 if none), 1; _cast's two
            # further empty pieces at tau = 1 repeat the last one and add no change.
            tb = 1.0 if root != root else root
            m0, m1 = 0.5 * (0.0 + tb), 0.5 * (tb + 1.0)
            pieces.append(((1.0 - m0) * f0 + m0 * f1 > tol, (1.0 - tb) * s0 + tb * s1 > tol))
            pieces.append(((1.0 - m1) * f0 + m1 * f1 > tol, s1 > tol))
            pieces.append((f1 > tol, s1 > tol))
        following = pieces[1:] + pieces[:1]
        crossings.append(sum(1 for (above, beyond), (nxt, _) in zip(pieces, following)
                             if beyond and above != nxt))
        hit = best < math.inf
        hits.append(hit)
        distances.append((0.0 if best <= tol else best) if hit else math.nan)
        segments.append(best_seg)
        taus.append(best_tau)
        on_lines.append(on_line)
        tols.append(tol)
    return _Cast(hit=hits, distance=distances, segment=segments, tau=taus, crossings=crossings,
                 on_line=on_lines, tolerance=tols)


def _polygon_points(ring: Sequence[Tuple[float, float]], segments: Sequence[int],
                    taus: Sequence[float]) -> list:
    r"""
    Return the points :math:`(1 - \tau) p_i + \tau p_{i+1}` of polygon segments as pairs.

    :func:`bezier_eval` of degree 1 in plain floats, with numpy's summation
    (``a + b + 0.0``), so bit-for-bit equal to it.
    """
    n = len(ring)
    out = []
    for i, t in zip(segments, taus):
        (ax, ay), (bx, by) = ring[i], ring[i + 1 if i + 1 < n else 0]
        out.append(((1.0 - t) * ax + t * bx + 0.0, (1.0 - t) * ay + t * by + 0.0))
    return out


@dataclass(frozen=True)
class RayHit:
    """
    First intersection of a ray with a placed boundary.

    Attributes
    ----------
    distance : float
        Euclidean distance from the ray origin to the hit point (0 when the
        origin is on the boundary, within ``1e-12`` relative).
    segment : int
        Segment hit.
    tau : float
        Local parameter of the hit on that segment.
    point : numpy.ndarray, shape (2,)
        Hit point, fixture frame (evaluated on the curve).
    crossings : int
        Number of boundary crossings of the whole forward ray beyond the origin
        (odd means the origin is inside the part).

    """

    distance: float
    segment: int
    tau: float
    point: np.ndarray
    crossings: int


def _rays_part_frame(pose: npt.ArrayLike, origins: np.ndarray,
                     directions: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    rot, trans = pose_matrix(pose)
    return (origins - trans) @ rot, directions @ rot


def ray_hit(boundary: 'Boundary', pose: npt.ArrayLike, origin: npt.ArrayLike,
            direction: npt.ArrayLike) -> RayHit | None:
    r"""
    Return the first intersection of a ray with the boundary placed at ``pose``.

    The ray is :math:`o + s \hat{d}`, :math:`s \ge 0`, in the fixture frame.  It is
    mapped into the part frame and intersected exactly with every segment:
    polygon edges through the linear equation :math:`\hat{d} \times (B(\tau) - o) = 0`
    (a 2x2 solve), cubic segments through the real roots in [0, 1] of the cubic
    :math:`\hat{d}_\perp \cdot (B(\tau) - o) = 0` (batched companion-matrix
    eigenvalues, polished by Newton steps).

    Parameters
    ----------
    boundary : Boundary
        The part boundary (part frame).
    pose : array_like, shape (3,)
        Part pose ``(x, y, theta)``.
    origin : array_like, shape (2,)
        Ray origin, fixture frame.
    direction : array_like, shape (2,)
        Ray direction, fixture frame (any nonzero length; normalised).

    Returns
    -------
    RayHit or None
        None when the forward ray misses the boundary.

    """
    o = np.asarray(origin, dtype=float)
    d = np.asarray(direction, dtype=float)
    if o.shape != (2,) or not np.all(np.isfinite(o)):
        raise InvalidInputError('origin must be two finite numbers', field='origin')
    norm = float(np.linalg.norm(d)) if d.shape == (2,) else 0.0
    if not np.isfinite(norm) or norm == 0.0:
        raise InvalidInputError('direction must be a finite nonzero 2-vector',
                                field='direction')
    op, dp = _rays_part_frame(pose, o[None, :], (d / norm)[None, :])
    cast = _cast(boundary.bezier(), op, dp)
    if not cast.hit[0]:
        return None
    seg, tau = int(cast.segment[0]), float(cast.tau[0])
    point = to_fixture(pose, boundary.evaluate(seg, tau)[0])
    return RayHit(distance=float(cast.distance[0]), segment=seg, tau=tau, point=point,
                  crossings=int(cast.crossings[0]))


@dataclass(frozen=True)
class FixelGeometry:
    """
    Where the fixels' normal rays meet the part (fixture frame).

    Attributes
    ----------
    gaps : numpy.ndarray, shape (k,)
        Distance from each fixel along its unit normal to the part (0 in contact).
    points : numpy.ndarray, shape (k, 2)
        Hit points on the part boundary.
    r : numpy.ndarray, shape (k, 2)
        Hit points relative to the centre of mass, :math:`r_i = p_i - (x, y)`.
    segments : numpy.ndarray, shape (k,)
        Boundary segment of each hit.
    taus : numpy.ndarray, shape (k,)
        Local parameter of each hit.

    """

    gaps: np.ndarray
    points: np.ndarray
    r: np.ndarray
    segments: np.ndarray
    taus: np.ndarray


def fixel_contacts(boundary: 'Boundary', pose: npt.ArrayLike, positions: npt.ArrayLike,
                   normals: npt.ArrayLike) -> FixelGeometry:
    r"""
    Return the gaps and prospective contact points of fixels against a placed part.

    Fixel ``i`` at :math:`f_i` with unit inward normal :math:`\hat{n}_i` (pointing
    from the fixel into the part) casts the ray :math:`f_i + g \hat{n}_i`,
    :math:`g \ge 0`; its gap is the first :math:`g` where the ray meets the
    boundary placed at ``pose``, and the hit point is the contact point the part
    reaches when the gap closes by translation along the normal.

    Parameters
    ----------
    boundary : Boundary
        Part boundary (part frame).
    pose : array_like, shape (3,)
        Part pose ``(x, y, theta)`` in the fixture frame.
    positions : array_like, shape (k, 2)
        Fixel positions, fixture frame.
    normals : array_like, shape (k, 2)
        Fixel normals into the part, fixture frame (nonzero; normalised here).

    Returns
    -------
    FixelGeometry

    Raises
    ------
    GeometryError
        ``field='fixels'`` for malformed arrays; ``field='fixels[i]'`` when
        fixel ``i`` is not finite, has a zero normal, its normal ray misses the
        part, or it lies inside the part (penetration; the depth along the
        normal is given).  A fixel within ``1e-12`` (relative) of the boundary
        has gap 0 and is accepted.

    """
    try:
        pos = np.array(positions, dtype=float)
        nrm = np.array(normals, dtype=float)
    except (TypeError, ValueError) as exc:
        raise GeometryError(f'fixel positions and normals must be numbers: {exc}',
                            field='fixels') from None
    if pos.ndim != 2 or pos.shape[1] != 2 or nrm.shape != pos.shape:
        raise GeometryError(f'fixel positions and normals must both have shape (k, 2), got '
                            f'{pos.shape} and {nrm.shape}', field='fixels')
    k = pos.shape[0]
    finite = np.isfinite(pos).all(axis=1) & np.isfinite(nrm).all(axis=1)
    if not finite.all():
        i = int(np.argmin(finite))
        raise GeometryError('fixel position and normal must be finite', field=f'fixels[{i}]')
    length = np.sqrt((nrm * nrm).sum(axis=1))     # np.linalg.norm(nrm, axis=1)
    if (length == 0).any():
        i = int(np.argmax(length == 0))
        raise GeometryError('fixel normal is zero', field=f'fixels[{i}]')
    rot, trans = pose_matrix(pose)
    if k == 0:
        empty = np.zeros((0, 2))
        return FixelGeometry(np.zeros(0), empty, empty, np.zeros(0, int), np.zeros(0))
    points, gaps, seg, tau = _cast_fixels(boundary, pose, rot, trans, pos, nrm / length[:, None])
    return FixelGeometry(gaps=np.array(gaps), points=points, r=points - trans,
                         segments=np.array(seg), taus=np.array(tau))


def trusted_fixel_contacts(boundary: 'Boundary', pose: np.ndarray, positions: np.ndarray,
                           normals: np.ndarray) -> Tuple[np.ndarray, list]:
    """
    Return ``r`` and the gaps (a list) of :func:`fixel_contacts` for validated fixels.

    For :func:`seating_planner.dynamics.model.problem_from_fixels`: ``pose`` a validated
    part pose, ``positions`` and ``normals`` float ``(k, 2)``, ``k >= 1``, stacked
    from :class:`seating_planner.dynamics.model.Fixel` (finite, unit normals), so the checks
    of the inputs are skipped; the arithmetic, and so every value, is the same.
    The errors of a miss or a penetration are raised as there.
    """
    length = np.sqrt((normals * normals).sum(axis=1))
    trans = pose[:2].copy()
    points, gaps, _, _ = _cast_fixels(boundary, pose, _rotation(float(pose[2])), trans,
                                      positions, normals / length[:, None])
    return points - trans, gaps


def _cast_fixels(boundary: 'Boundary', pose: npt.ArrayLike, rot: np.ndarray, trans: np.ndarray,
                 pos: np.ndarray, unit: np.ndarray) -> Tuple[np.ndarray, list, list, list]:
    """
    Cast the fixels' unit normal rays at the part placed by ``rot``, ``trans``.

    Returns the hit points (fixture frame) and the gaps, segments and local
    parameters of the hits (lists); raises the :func:`fixel_contacts` errors.
    """
    k = len(pos)
    # The forward rays, part frame; a backward ray is cast only to report a penetration.
    op, dp = (pos - trans) @ rot, unit @ rot
    plain = boundary.degree == 1 and boundary.n_segments <= PLAIN_CAST_SEGMENTS
    if plain:
        cast = _cast_polygon(boundary.vertex_tuples(), op.tolist(), dp.tolist())
    else:
        cast = _as_lists(_cast(boundary.bezier(), op, dp))
    for i in range(k):
        if cast.on_line[i]:
            continue
        if cast.crossings[i] % 2 == 1:
            back = _cast(boundary.bezier(), op[i:i + 1], (-unit[i:i + 1]) @ rot)
            raise GeometryError(
                f'fixel at {pos[i].tolist()} lies inside the part at pose '
                f'{np.asarray(pose, dtype=float).tolist()} (penetration '
                f'{back.distance[0]:.6g} m along the fixel normal)', field=f'fixels[{i}]')
        if not cast.hit[i]:
            raise GeometryError(
                f'the normal ray of the fixel at {pos[i].tolist()} in direction '
                f'{unit[i].tolist()} misses the part (does the normal point toward the '
                f'part?)', field=f'fixels[{i}]')
    seg, tau = cast.segment, cast.tau
    gaps = [0.0 if on else d for on, d in zip(cast.on_line, cast.distance)]
    if plain:
        local = np.array(_polygon_points(boundary.vertex_tuples(), seg, tau))
    else:
        local = bezier_eval(boundary.bezier()[seg], tau)
    return local @ rot.T + trans, gaps, seg, tau
