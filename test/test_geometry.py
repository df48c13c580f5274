"""Tests of seating_planner.geometry: boundaries, Bezier pieces, rays and fixel gaps."""

import math

import numpy as np
import pytest
from scipy import integrate

from seating_planner.errors import GeometryError, InvalidInputError
from seating_planner.geometry import (
    bezier_derivative_ctrl, bezier_eval, bezier_restrict, bezier_split, Boundary, cross2,
    fixel_contacts, pose_matrix, ray_hit, rotate, to_fixture, to_part)

RECT = [(-1.0, -1.0), (1.5, -1.0), (1.5, 1.0), (-1.0, 1.0)]
EX2_POSITIONS = [(-1.0, 0.0), (0.0, -1.0), (1.0, -1.0)]
EX2_NORMALS = [(1.0, 0.0), (0.0, 1.0), (0.0, 1.0)]
SQUARE = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)]


def blob_points(n=9, seed=0):
    """Control points of a star-shaped, counter-clockwise blob."""
    rng = np.random.default_rng(seed)
    angle = np.linspace(0, 2 * np.pi, n, endpoint=False) + rng.uniform(-0.2, 0.2, n)
    radius = rng.uniform(0.6, 1.4, n)
    return np.c_[radius * np.cos(angle), radius * np.sin(angle)] + [0.1, -0.2]


def circle_points(n=12, radius=1.0):
    angle = np.linspace(0, 2 * np.pi, n, endpoint=False)
    return np.c_[radius * np.cos(angle), radius * np.sin(angle)]


def uniform_bspline(p0, p1, p2, p3, t):
    """Direct evaluation of the uniform cubic B-spline basis."""
    t = np.asarray(t)[:, None]
    n0 = (1 - t) ** 3 / 6
    n1 = (3 * t ** 3 - 6 * t ** 2 + 4) / 6
    n2 = (-3 * t ** 3 + 3 * t ** 2 + 3 * t + 1) / 6
    n3 = t ** 3 / 6
    return n0 * p0 + n1 * p1 + n2 * p2 + n3 * p3


def uniform_bspline_derivative(p0, p1, p2, p3, t):
    t = np.asarray(t)[:, None]
    d0 = -(1 - t) ** 2 / 2
    d1 = (9 * t ** 2 - 12 * t) / 6
    d2 = (-9 * t ** 2 + 6 * t + 3) / 6
    d3 = t ** 2 / 2
    return d0 * p0 + d1 * p1 + d2 * p2 + d3 * p3


# -------------------------------------------------------------------------------------------
# Boundary evaluation
# -------------------------------------------------------------------------------------------

def test_bspline_bezier_form_matches_uniform_basis():
    pts = blob_points()
    b = Boundary('bspline', pts)
    n = len(pts)
    t = np.linspace(0, 1, 17)
    for i in range(n):
        p = [pts[(i + j) % n] for j in range(4)]
        np.testing.assert_allclose(b.evaluate(i, t), uniform_bspline(*p, t), atol=1e-14)
        np.testing.assert_allclose(b.tangent(i, t), uniform_bspline_derivative(*p, t),
                                   atol=1e-13)
    assert b.bezier().shape == (n, 4, 2)
    assert b.n_segments == n and b.degree == 3


def test_bspline_continuity_c2_between_segments():
    b = Boundary('bspline', blob_points(11, seed=3))
    n = b.n_segments
    bez = b.bezier()
    first = bezier_derivative_ctrl(bez)
    second = bezier_derivative_ctrl(first)
    nxt = (np.arange(n) + 1) % n
    np.testing.assert_allclose(bezier_eval(bez, 1.0), bezier_eval(bez[nxt], 0.0), atol=1e-14)
    np.testing.assert_allclose(bezier_eval(first, 1.0), bezier_eval(first[nxt], 0.0),
                               atol=1e-13)
    np.testing.assert_allclose(bezier_eval(second, 1.0), bezier_eval(second[nxt], 0.0),
                               atol=1e-12)


def test_polygon_edge_evaluation_tangent_and_normal():
    b = Boundary('polygon', SQUARE)
    pts = np.array(SQUARE)
    tau = np.array([0.0, 0.25, 0.5, 1.0])
    for i in range(4):
        expect = (1 - tau)[:, None] * pts[i] + tau[:, None] * pts[(i + 1) % 4]
        np.testing.assert_allclose(b.evaluate(i, tau), expect, atol=1e-15)
        np.testing.assert_allclose(b.tangent(i, tau), np.tile(pts[(i + 1) % 4] - pts[i],
                                                              (4, 1)))
    normals = b.inward_normal([0, 1, 2, 3], 0.5)
    np.testing.assert_allclose(normals, [[0, 1], [-1, 0], [0, -1], [1, 0]], atol=1e-15)
    # Broadcasting segment against tau.
    assert b.evaluate(np.array([0, 1]), np.array([0.5, 0.5])).shape == (2, 2)
    with pytest.raises(InvalidInputError):
        b.evaluate(4, 0.5)


def test_bspline_inward_normal_points_inside():
    b = Boundary('bspline', blob_points())
    seg = np.repeat(np.arange(b.n_segments), 5)
    tau = np.tile(np.linspace(0.1, 0.9, 5), b.n_segments)
    p = b.evaluate(seg, tau)
    n = b.inward_normal(seg, tau)
    np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0)
    assert all(b.contains(q) for q in p + 1e-4 * n)
    assert not any(b.contains(q) for q in p - 1e-4 * n)


def test_arc_length_unit_square():
    b = Boundary('polygon', SQUARE)
    assert b.perimeter == pytest.approx(4.0, rel=1e-14)
    np.testing.assert_allclose(b.segment_lengths(), 1.0, rtol=1e-14)
    assert b.arc_length(1, 0.25, 0.75) == pytest.approx(0.5, rel=1e-14)
    assert b.arc_length(1, 0.75, 0.25) == pytest.approx(-0.5, rel=1e-14)


def test_arc_length_bspline_circle_against_polyline_and_quad():
    b = Boundary('bspline', circle_points(12))
    dense = b.polyline(20000)
    polyline_length = np.sum(np.linalg.norm(np.diff(dense, axis=0), axis=1))
    assert b.perimeter == pytest.approx(polyline_length, rel=1e-8)
    # Against adaptive quadrature of the speed, 1e-9 relative or better.
    seg, t0, t1 = 3, 0.1, 0.85
    ref, _ = integrate.quad(lambda t: np.linalg.norm(b.tangent(seg, t)[0]), t0, t1,
                            epsabs=0, epsrel=1e-13)
    assert b.arc_length(seg, t0, t1) == pytest.approx(ref, rel=1e-10)
    # Additivity.
    lengths = b.segment_lengths()
    total = b.arc_length(5, 0, 0.3) + b.arc_length(5, 0.3, 1)
    assert total == pytest.approx(lengths[5], rel=1e-12)


def test_polyline_is_closed_and_on_curve():
    b = Boundary('bspline', blob_points())
    line = b.polyline(8)
    assert line.shape == (b.n_segments * 8 + 1, 2)
    np.testing.assert_array_equal(line[0], line[-1])
    np.testing.assert_allclose(line[8], b.evaluate(1, 0.0)[0], atol=1e-15)


# -------------------------------------------------------------------------------------------
# Bezier utilities
# -------------------------------------------------------------------------------------------

@pytest.mark.parametrize('degree', [1, 3])
def test_bezier_split_reproduces_curve(degree):
    rng = np.random.default_rng(1)
    ctrl = rng.uniform(-2, 2, (20, degree + 1, 2))
    t = rng.uniform(0, 1, 20)
    left, right = bezier_split(ctrl, t)
    u = np.linspace(0, 1, 11)
    for i in range(20):
        np.testing.assert_allclose(bezier_eval(left[i], u), bezier_eval(ctrl[i], t[i] * u),
                                   atol=1e-13)
        np.testing.assert_allclose(bezier_eval(right[i], u),
                                   bezier_eval(ctrl[i], t[i] + (1 - t[i]) * u), atol=1e-13)
    # Scalar split parameter.
    left, right = bezier_split(ctrl, 0.5)
    np.testing.assert_allclose(left[:, -1], bezier_eval(ctrl, 0.5), atol=1e-14)
    np.testing.assert_allclose(right[:, 0], bezier_eval(ctrl, 0.5), atol=1e-14)


@pytest.mark.parametrize('degree', [1, 3])
def test_bezier_restrict_reproduces_curve(degree):
    rng = np.random.default_rng(2)
    ctrl = rng.uniform(-2, 2, (30, degree + 1, 2))
    tau0 = rng.uniform(0, 1, 30)
    tau1 = rng.uniform(0, 1, 30)   # some reversed
    tau1[:3] = tau0[:3]            # degenerate
    tau0[3], tau1[3] = 0.0, 1.0    # identity
    sub = bezier_restrict(ctrl, tau0, tau1)
    u = np.linspace(0, 1, 13)
    for i in range(30):
        expect = bezier_eval(ctrl[i], tau0[i] + (tau1[i] - tau0[i]) * u)
        np.testing.assert_allclose(bezier_eval(sub[i], u), expect, atol=1e-13)
    np.testing.assert_allclose(sub[3], ctrl[3], atol=1e-15)
    # Nested restriction composes.
    again = bezier_restrict(sub, 0.25, 0.5)
    mid0 = tau0 + (tau1 - tau0) * 0.25
    mid1 = tau0 + (tau1 - tau0) * 0.5
    np.testing.assert_allclose(again, bezier_restrict(ctrl, mid0, mid1), atol=1e-13)


def test_bezier_derivative_matches_finite_difference():
    rng = np.random.default_rng(4)
    ctrl = rng.uniform(-1, 1, (5, 4, 2))
    hodo = bezier_derivative_ctrl(ctrl)
    assert hodo.shape == (5, 3, 2)
    t, h = 0.37, 1e-6
    fd = (bezier_eval(ctrl, t + h) - bezier_eval(ctrl, t - h)) / (2 * h)
    np.testing.assert_allclose(bezier_eval(hodo, t), fd, atol=1e-8)


def test_pose_helpers():
    pose = (0.3, -0.2, 0.7)
    rot, trans = pose_matrix(pose)
    np.testing.assert_allclose(rot @ rot.T, np.eye(2), atol=1e-15)
    np.testing.assert_allclose(trans, [0.3, -0.2])
    p = np.array([[1.0, 2.0], [-0.5, 0.1]])
    q = to_fixture(pose, p)
    np.testing.assert_allclose(q, p @ rot.T + trans)
    np.testing.assert_allclose(to_part(pose, q), p, atol=1e-15)
    np.testing.assert_allclose(rotate(np.pi / 2, [1.0, 0.0]), [0.0, 1.0], atol=1e-15)
    assert cross2([1.0, 0.0], [0.0, 1.0]) == 1.0
    with pytest.raises(InvalidInputError) as err:
        pose_matrix((0.0, 0.0))
    assert err.value.field == 'pose'


# -------------------------------------------------------------------------------------------
# Ray casting and containment
# -------------------------------------------------------------------------------------------

def test_ray_hit_square():
    b = Boundary('polygon', SQUARE)
    hit = ray_hit(b, (0, 0, 0), (-1.0, 0.5), (1.0, 0.0))
    assert hit.distance == pytest.approx(1.0) and hit.segment == 3
    assert hit.tau == pytest.approx(0.5)
    np.testing.assert_allclose(hit.point, [0.0, 0.5])
    assert hit.crossings == 2
    inside = ray_hit(b, (0, 0, 0), (0.5, 0.25), (0.0, 2.0))    # direction not unit
    assert inside.distance == pytest.approx(0.75) and inside.segment == 2
    assert inside.crossings == 1
    assert ray_hit(b, (0, 0, 0), (-1.0, 0.5), (-1.0, 0.0)) is None
    assert ray_hit(b, (0, 0, 0), (-1.0, 2.0), (1.0, 0.0)) is None
    # Along an edge's line: first hit is the vertex.
    corner = ray_hit(b, (0, 0, 0), (-1.0, 0.0), (1.0, 0.0))
    assert corner.distance == pytest.approx(1.0)
    np.testing.assert_allclose(corner.point, [0.0, 0.0], atol=1e-15)
    with pytest.raises(InvalidInputError):
        ray_hit(b, (0, 0, 0), (0.0, 0.0), (0.0, 0.0))


def test_ray_hit_rotated_translated_square():
    b = Boundary('polygon', [(-1, -1), (1, -1), (1, 1), (-1, 1)])
    pose = (2.0, 1.0, np.pi / 4)
    # Along +x towards the centre: hits the corner at distance sqrt(2) from the centre.
    hit = ray_hit(b, pose, (-3.0, 1.0), (1.0, 0.0))
    assert hit.distance == pytest.approx(5.0 - math.sqrt(2.0), rel=1e-12)
    np.testing.assert_allclose(hit.point, [2.0 - math.sqrt(2.0), 1.0], atol=1e-12)
    # Along the face normal of the left face (part -x face): distance 5 - 1.
    u = rotate(np.pi / 4, [1.0, 0.0])
    origin = np.array([2.0, 1.0]) - 5.0 * u
    hit = ray_hit(b, pose, origin, u)
    assert hit.distance == pytest.approx(4.0, rel=1e-12) and hit.segment == 3
    # From the centre at 10 degrees off the face normal: 1 / cos(10 deg).
    v = rotate(np.pi / 4 + np.radians(10), [1.0, 0.0])
    hit = ray_hit(b, pose, (2.0, 1.0), v)
    assert hit.distance == pytest.approx(1.0 / math.cos(np.radians(10)), rel=1e-12)
    assert hit.segment == 1 and hit.crossings == 1


def test_ray_hit_bspline_exact_roots():
    b = Boundary('bspline', blob_points(10, seed=5))
    pose = (0.4, -0.3, 1.1)
    centre = to_fixture(pose, [0.1, -0.2])
    line = to_fixture(pose, b.polyline(4000))
    for angle in np.linspace(0, 2 * np.pi, 37):
        d = np.array([math.cos(angle), math.sin(angle)])
        hit = ray_hit(b, pose, centre, d)
        assert hit is not None and hit.crossings % 2 == 1
        np.testing.assert_allclose(hit.point, centre + hit.distance * d, atol=1e-12)
        np.testing.assert_allclose(hit.point, to_fixture(pose, b.evaluate(hit.segment,
                                                                          hit.tau)[0]),
                                   atol=1e-12)
        # Against the dense polyline: the nearest polyline crossing along the ray.
        a, c = line[:-1] - centre, line[1:] - centre
        den = cross2(c - a, d)
        with np.errstate(divide='ignore', invalid='ignore'):
            s = cross2(a, c) / -den
            w = cross2(a, d) / den
        ok = (w >= 0) & (w <= 1) & (s > 0)
        assert hit.distance == pytest.approx(np.min(s[ok]), abs=1e-6)


def test_contains_square_and_bspline():
    sq = Boundary('polygon', SQUARE)
    assert sq.contains((0.5, 0.5)) and sq.contains((0.0, 0.5)) and sq.contains((1.0, 1.0))
    assert sq.contains((0.5, 0.0)) and sq.contains((0.0, 0.0))
    assert not sq.contains((1.5, 0.5)) and not sq.contains((-0.5, 0.0))
    assert not sq.contains((0.5, 1.0 + 1e-9)) and not sq.contains((2.0, 1.0))
    b = Boundary('bspline', blob_points(9, seed=7))
    ring = b.polyline(2000)[:-1]
    rng = np.random.default_rng(0)
    q = rng.uniform(-1.6, 1.6, (400, 2))
    # Reference: crossing number against the dense polyline, away from the curve.
    a, c = ring, np.roll(ring, -1, axis=0)
    for p in q:
        seg = c - a
        w = np.clip(np.sum((p - a) * seg, axis=1) / np.sum(seg * seg, axis=1), 0, 1)
        if np.min(np.linalg.norm(a + w[:, None] * seg - p, axis=1)) < 1e-3:
            continue
        straddle = (a[:, 1] > p[1]) != (c[:, 1] > p[1])
        x = a[:, 0] + (p[1] - a[:, 1]) * (c[:, 0] - a[:, 0]) / np.where(
            straddle, c[:, 1] - a[:, 1], 1.0)
        inside = np.count_nonzero(straddle & (x > p[0])) % 2 == 1
        assert b.contains(p) == inside
    # Points on the curve count as inside.
    for seg, tau in [(0, 0.0), (2, 0.3), (5, 0.99)]:
        assert b.contains(b.evaluate(seg, tau)[0])


def reference_contains(poly, p):
    """Return the closed point-in-polygon test in exact integer arithmetic (reference)."""
    inside = False
    n = len(poly)
    for i in range(n):
        (ax, ay), (bx, by) = poly[i], poly[(i + 1) % n]
        if ((bx - ax) * (p[1] - ay) - (by - ay) * (p[0] - ax) == 0
                and min(ax, bx) <= p[0] <= max(ax, bx) and min(ay, by) <= p[1] <= max(ay, by)):
            return True
        if (ay > p[1]) != (by > p[1]):
            # x-intercept > p[0], compared without division.
            lhs = (ax - p[0]) * (by - ay) + (p[1] - ay) * (bx - ax)
            if (lhs > 0) == (by - ay > 0):
                inside = not inside
    return inside


def test_contains_and_ray_parity_on_degenerate_integer_polygons():
    """Integer vertices and query points: rays through vertices and along edges abound."""
    rng = np.random.default_rng(11)
    grid = np.array(np.meshgrid(range(-6, 7), range(-6, 7))).reshape(2, -1).T
    directions = [(1, 0), (0, 1), (1, 1), (-1, 2), (-1, -1)]
    checked = polygons = 0
    while polygons < 8:
        n = int(rng.integers(3, 9))
        angle = np.sort(rng.uniform(0, 2 * np.pi, n))
        radius = rng.integers(1, 6, n)
        poly = np.round(np.c_[radius * np.cos(angle), radius * np.sin(angle)]).astype(int)
        try:
            b = Boundary('polygon', poly)
        except GeometryError:
            continue
        polygons += 1
        for p in grid:
            inside = reference_contains(poly.tolist(), p.tolist())
            assert b.contains(p) == inside
            for d in directions:
                hit = ray_hit(b, (0, 0, 0), p, d)
                if hit is None:
                    assert not inside
                elif hit.distance > 0:
                    assert (hit.crossings % 2 == 1) == inside
                    checked += 1
    assert checked > 1500


def test_ray_along_straight_bspline_segment():
    b = Boundary('bspline', [(0, 0), (1, 0), (2, 0), (3, 0), (3, 2), (0, 2)])
    hit = ray_hit(b, (0, 0, 0), (-5.0, 0.0), (1.0, 0.0))
    assert hit.distance == pytest.approx(6.0, rel=1e-9)
    np.testing.assert_allclose(hit.point, [1.0, 0.0], atol=1e-9)
    inside = ray_hit(b, (0, 0, 0), (1.5, 0.0), (0.0, 1.0))
    assert inside.distance == 0.0


# -------------------------------------------------------------------------------------------
# Fixels (paper Example 2)
# -------------------------------------------------------------------------------------------

def test_example2_gaps_zero_in_seated_pose():
    b = Boundary('polygon', RECT)
    geo = fixel_contacts(b, (0.0, 0.0, 0.0), EX2_POSITIONS, EX2_NORMALS)
    np.testing.assert_array_equal(geo.gaps, [0.0, 0.0, 0.0])
    np.testing.assert_allclose(geo.points, EX2_POSITIONS, atol=1e-15)
    np.testing.assert_allclose(geo.r, EX2_POSITIONS, atol=1e-15)
    np.testing.assert_array_equal(geo.segments, [3, 0, 0])
    np.testing.assert_allclose(geo.taus, [0.5, 0.4, 0.8])


def test_example2_gaps_translated():
    b = Boundary('polygon', RECT)
    geo = fixel_contacts(b, (0.1, 0.05, 0.0), EX2_POSITIONS, EX2_NORMALS)
    np.testing.assert_allclose(geo.gaps, [0.1, 0.05, 0.05], rtol=1e-13)
    np.testing.assert_allclose(geo.points, [(-0.9, 0.0), (0.0, -0.95), (1.0, -0.95)],
                               atol=1e-15)
    np.testing.assert_allclose(geo.r, [(-1.0, -0.05), (-0.1, -1.0), (0.9, -1.0)], atol=1e-15)


def test_example2_gaps_rotated_by_hand():
    b = Boundary('polygon', RECT)
    x0, y0, th = 0.1, 0.05, 0.1
    c, s = math.cos(th), math.sin(th)
    # Left edge, part points (-1, v): fixture (x0 - c - s v, y0 - s + c v); fixel 1 at y = 0.
    v = (s - y0) / c
    g1 = x0 - c - s * v + 1.0
    # Bottom edge, part points (u, -1): fixture (x0 + c u + s, y0 + s u - c).
    u2 = -(s + x0) / c            # fixel 2 at x = 0
    g2 = y0 + s * u2 - c + 1.0
    u3 = (1.0 - s - x0) / c       # fixel 3 at x = 1
    g3 = y0 + s * u3 - c + 1.0
    geo = fixel_contacts(b, (x0, y0, th), EX2_POSITIONS, EX2_NORMALS)
    np.testing.assert_allclose(geo.gaps, [g1, g2, g3], rtol=1e-12)
    np.testing.assert_allclose(geo.gaps, [0.0999958, 0.0349456, 0.1352803], atol=1e-7)
    np.testing.assert_array_equal(geo.segments, [3, 0, 0])
    expect = np.array(EX2_POSITIONS) + geo.gaps[:, None] * EX2_NORMALS
    np.testing.assert_allclose(geo.points, expect, atol=1e-15)
    np.testing.assert_allclose(geo.r, geo.points - [x0, y0], atol=1e-15)


def test_fixels_on_bspline_boundary_have_zero_gap():
    b = Boundary('bspline', blob_points(8, seed=2))
    seg = np.arange(8)
    tau = np.linspace(0.05, 0.95, 8)
    for pose in [(0.0, 0.0, 0.0), (0.3, -0.7, 2.0)]:
        rot, _ = pose_matrix(pose)
        pos = to_fixture(pose, b.evaluate(seg, tau))
        nrm = b.inward_normal(seg, tau) @ rot.T
        geo = fixel_contacts(b, pose, pos, nrm)
        np.testing.assert_array_equal(geo.gaps, 0.0)
        np.testing.assert_allclose(geo.points, pos, atol=1e-12)
        # Backing the fixels off along their normals gives that gap back.
        geo = fixel_contacts(b, pose, pos - 0.01 * nrm, 3.0 * nrm)
        np.testing.assert_allclose(geo.gaps, 0.01, rtol=1e-9)


# -------------------------------------------------------------------------------------------
# Validation errors
# -------------------------------------------------------------------------------------------

@pytest.mark.parametrize('kind, points, words', [
    ('polygon', [(0, 0), (1, 0)], 'at least 3'),
    ('bspline', [(0, 0), (1, 0), (1, 1)], 'at least 4'),
    ('polygon', [(0, 0, 0), (1, 0, 0), (1, 1, 0)], 'shape'),
    ('polygon', [(0, 0), (1, np.nan), (1, 1)], 'point 1 is not finite'),
    ('polygon', [(0, 0), ('a', 0), (1, 1)], 'numbers'),
    ('polygon', [(0, 0), (0, 1), (1, 1), (1, 0)], 'reverse the point order'),
    ('bspline', circle_points(8)[::-1], 'reverse the point order'),
    ('polygon', [(0, 0), (1, 1), (1, 0), (0, 1)], 'intersects itself'),
    ('polygon', [(0, 0), (2, 0), (2, 2), (1, -1), (0, 2)], 'intersects itself'),
    ('polygon', [(0, 0), (1, 0), (2, 0)], 'intersects itself'),
    ('bspline', [(0, 0), (2, 2), (4, 0), (2, -2), (-2, 2), (-4, 0), (-2, -2)],
     'intersects itself'),
    ('polygon', [(0, 0), (1, 0), (1, 0), (0, 1)], 'points 1 and 2 coincide'),
    ('polygon', [(0, 0), (1, 0), (0, 1), (0, 0)], 'points 3 and 0 coincide'),
    ('bspline', [(0, 0), (1, 0), (1, 0), (1, 1), (0, 1)], 'coincide'),
])
def test_invalid_boundaries_raise_geometry_error(kind, points, words):
    with pytest.raises(GeometryError) as err:
        Boundary(kind, np.array(points, dtype=object))
    assert err.value.field == 'part.boundary.points'
    assert 'part.boundary.points' in str(err.value)
    assert words in str(err.value)


def test_unknown_kind():
    with pytest.raises(GeometryError) as err:
        Boundary('nurbs', SQUARE)
    assert err.value.field == 'part.boundary.kind'
    assert 'nurbs' in str(err.value)


def test_boundary_is_immutable_and_comparable():
    src = np.array(SQUARE)
    b = Boundary('polygon', src)
    src[0, 0] = 5.0
    assert b.points[0, 0] == 0.0
    with pytest.raises(ValueError):
        b.points[0, 0] = 1.0
    with pytest.raises(AttributeError):
        b.kind = 'bspline'
    assert b == Boundary('polygon', SQUARE)
    assert hash(b) == hash(Boundary('polygon', SQUARE))
    assert b != Boundary('bspline', SQUARE)


def test_fixel_errors_name_the_fixel():
    b = Boundary('polygon', RECT)
    # Ray misses: the normal of fixel 1 points away from the part.
    with pytest.raises(GeometryError) as err:
        fixel_contacts(b, (0.1, 0.05, 0.0), EX2_POSITIONS, [(1, 0), (0, -1), (0, 1)])
    assert err.value.field == 'fixels[1]' and 'misses' in str(err.value)
    # Penetration: the part moved down by 0.02, fixels 1 and 2 are inside by 0.02.
    with pytest.raises(GeometryError) as err:
        fixel_contacts(b, (0.1, -0.02, 0.0), EX2_POSITIONS, EX2_NORMALS)
    assert err.value.field == 'fixels[1]'
    assert 'inside the part' in str(err.value) and 'penetration 0.02' in str(err.value)
    with pytest.raises(GeometryError) as err:
        fixel_contacts(b, (0, 0, 0), EX2_POSITIONS, [(1, 0), (0, 1), (0, 0)])
    assert err.value.field == 'fixels[2]' and 'zero' in str(err.value)
    with pytest.raises(GeometryError) as err:
        fixel_contacts(b, (0, 0, 0), EX2_POSITIONS, [(1, 0), (np.inf, 1), (0, 1)])
    assert err.value.field == 'fixels[1]'
    with pytest.raises(GeometryError) as err:
        fixel_contacts(b, (0, 0, 0), EX2_POSITIONS, EX2_NORMALS[:2])
    assert err.value.field == 'fixels'


def test_fixel_inside_bspline_part_is_penetration():
    b = Boundary('bspline', blob_points(8, seed=2))
    pose = (0.2, 0.1, 0.5)
    rot, _ = pose_matrix(pose)
    surface = to_fixture(pose, b.evaluate([1, 4], 0.5))
    nrm = b.inward_normal([1, 4], 0.5) @ rot.T
    positions = surface.copy()
    positions[1] += 0.05 * nrm[1]     # fixel 1 is 5 cm inside the part along its normal
    with pytest.raises(GeometryError) as err:
        fixel_contacts(b, pose, positions, nrm)
    assert err.value.field == 'fixels[1]'
    assert 'penetration 0.05 m' in str(err.value)


def test_huge_coordinates_are_refused_not_overflowed():
    with pytest.raises(GeometryError, match='beyond'):
        Boundary('polygon', np.array([[0.0, 0.0], [1e300, 0.0], [0.0, 1e300]]))


def test_polygon_edge_roots_equal_the_general_root_finder_on_elevated_lines():
    from seating_planner.geometry import _roots_unit_interval
    rng = np.random.default_rng(11)
    lines = np.vstack([rng.uniform(-1.0, 1.0, (2000, 2)),
                       [[0.0, 1.0], [1.0, 0.0], [0.5, 0.5], [0.0, 0.0], [-1e-9, 1.0]]])
    elevated = np.stack([lines[:, 0], (2 * lines[:, 0] + lines[:, 1]) / 3,
                         (lines[:, 0] + 2 * lines[:, 1]) / 3, lines[:, 1]], axis=1)
    fast = _roots_unit_interval(lines)
    general = _roots_unit_interval(elevated)
    assert np.array_equal(np.isnan(fast), np.isnan(general))
    np.testing.assert_allclose(fast[~np.isnan(fast)], general[~np.isnan(general)],
                               rtol=0, atol=1e-12)
    # A line crossing zero inside [0, 1] has exactly that root.
    assert np.count_nonzero(~np.isnan(fast[:, 0])) > 500
