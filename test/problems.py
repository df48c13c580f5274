"""Problem definitions shared by the tests: the paper's examples and random scenarios."""

from pathlib import Path

from hypothesis import assume
from hypothesis import strategies as st
import numpy as np

from seating_planner.dynamics.model import build_model, Contact, Part, Problem

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / 'config' / 'scenarios'

#: The paper's Example 2 (§3.2): r, n, Psi and mu as printed.
EXAMPLE2_POINTS = ((-1.0, 0.0), (0.0, -1.0), (1.0, -1.0))
EXAMPLE2_NORMALS = ((1.0, 0.0), (0.0, 1.0), (0.0, 1.0))
EXAMPLE2_GAPS = (0.10, 0.05, 0.20)

#: Printed in the paper for p_ext = (-1, -1, -1), eq (27).
EXAMPLE2_KINVP_PEXT = (0.0, 0.0, 0.0, 0.8911, 0.2871, 0.8020, 0.0891, 0.0287, 0.0802,
                       0.0, 0.0, 0.0)
EXAMPLE2_MINUS_KINV_A = (-0.2000, -0.5000, -0.5000, 0.0941, -0.0752, 0.1347, 0.0094, -0.0075,
                         0.0135, -0.1000, -0.2500, -0.2500)


def example2(mu: float = 0.1, gaps=EXAMPLE2_GAPS, velocity=(0.0, 0.0, 0.0)) -> Problem:
    """Return the paper's Example 2 rectangle with three fixels."""
    part = Part(mass=1.0, inertia=1.0, velocity=velocity)
    contacts = [Contact(r, n, g, mu) for r, n, g in zip(EXAMPLE2_POINTS, EXAMPLE2_NORMALS, gaps)]
    return Problem(part, contacts, time_step=1.0)


def example1(x: float = 0.2, y: float = 0.1, mu1: float = 0.1, mu2: float = 0.1) -> Problem:
    """Return the paper's Example 1: a unit point mass at (x, y) driven into the corner."""
    part = Part(mass=1.0, inertia=None, velocity=(0.0, 0.0), kind='point')
    contacts = [Contact((-x, 0.0), (1.0, 0.0), x, mu1), Contact((0.0, -y), (0.0, 1.0), y, mu2)]
    return Problem(part, contacts, time_step=1.0)


def _unit(angle: float) -> tuple:
    return (float(np.cos(angle)), float(np.sin(angle)))


@st.composite
def random_problems(draw) -> Problem:
    """
    Well-conditioned random planar problems: three fixels around a part at rest or moving.

    The contact points lie on a circle around the COM, with inward normals
    tilted from the radial direction, so W_n is usually invertible; badly
    conditioned draws are rejected.
    """
    angles = [draw(st.floats(0.0, 2.0 * np.pi)) for _ in range(3)]
    tilts = [draw(st.floats(-0.6, 0.6)) for _ in range(3)]
    radius = draw(st.floats(0.3, 2.0))
    points = [(radius * np.cos(a), radius * np.sin(a)) for a in angles]
    normals = [_unit(a + np.pi + t) for a, t in zip(angles, tilts)]
    gaps = [draw(st.floats(0.0, 0.3)) for _ in range(3)]
    mus = [draw(st.floats(0.0, 0.5)) for _ in range(3)]
    mass = draw(st.floats(0.2, 5.0))
    inertia = draw(st.floats(0.05, 3.0))
    h = draw(st.sampled_from([0.1, 0.5, 1.0]))
    moving = draw(st.booleans())
    velocity = tuple(draw(st.floats(-0.2, 0.2)) for _ in range(3)) if moving else (0.0,) * 3
    part = Part(mass=mass, inertia=inertia, velocity=velocity)
    contacts = [Contact(p, n, g, m) for p, n, g, m in zip(points, normals, gaps, mus)]
    problem = Problem(part, contacts, time_step=h)
    w_n = build_model(problem).W_n
    sv = np.linalg.svd(w_n, compute_uv=False)
    assume(sv[-1] > 0.05 * sv[0])
    return problem


# ----------------------------------------------------------------------------------------------
# Parts with boundaries and fixels (push-region tests)
# ----------------------------------------------------------------------------------------------

#: The Example 2 rectangle in the part frame (origin at the centre of mass used by the paper).
EXAMPLE2_RECTANGLE = ((-1.0, -1.0), (1.5, -1.0), (1.5, 1.0), (-1.0, 1.0))


def _polygon_moments(points: np.ndarray) -> tuple:
    """Return the area, centroid and polar second moment about the centroid of a polygon."""
    x, y = points[:, 0], points[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    c = x * yn - xn * y
    area = 0.5 * np.sum(c)
    cx = np.sum((x + xn) * c) / (6.0 * area)
    cy = np.sum((y + yn) * c) / (6.0 * area)
    ixx = np.sum((y * y + y * yn + yn * yn) * c) / 12.0
    iyy = np.sum((x * x + x * xn + xn * xn) * c) / 12.0
    polar = ixx + iyy - area * (cx * cx + cy * cy)
    return float(area), np.array([cx, cy]), float(polar)


def example2_fixel_problem(pose=(0.1, 0.05, 0.1), friction: float = 0.1) -> Problem:
    """
    Return the Example 2 rectangle as a part with a boundary and three fixels.

    The fixels sit where the paper's contacts are at the goal pose (0, 0, 0):
    (-1, 0) with normal (1, 0), (0, -1) and (1, -1) with normal (0, 1).  At
    the default pose the gaps are about (0.10, 0.035, 0.135), close to the
    paper's (0.10, 0.05, 0.20).
    """
    from seating_planner.geometry import Boundary
    from seating_planner.dynamics.model import Fixel, problem_from_fixels

    boundary = Boundary('polygon', np.array(EXAMPLE2_RECTANGLE))
    part = Part(mass=1.0, inertia=1.0, pose=pose, boundary=boundary)
    fixels = [Fixel(p, n, friction) for p, n in zip(EXAMPLE2_POINTS, EXAMPLE2_NORMALS)]
    return problem_from_fixels(part, fixels, time_step=1.0)


def egg_boundary():
    """
    Return a closed uniform cubic B-spline egg (8 control points), centred on its centroid.

    Like the part of the paper's Fig. 6: an elongated, slightly asymmetric
    convex curve, about 3 m by 1.6 m.
    """
    from seating_planner.geometry import Boundary

    angles = np.arange(8) * np.pi / 4.0
    radius = 1.0 + 0.15 * np.cos(angles)
    ctrl = np.stack([1.7 * radius * np.cos(angles), 0.95 * radius * np.sin(angles)], axis=1)
    raw = Boundary('bspline', ctrl)
    _, centroid, _ = _polygon_moments(raw.polyline(256)[:-1])
    return Boundary('bspline', ctrl - centroid)


def _boundary_point_with_normal(boundary, direction, near_x=None) -> tuple:
    """Return the boundary point (goal pose) whose inward normal is closest to ``direction``."""
    n = boundary.n_segments
    seg = np.repeat(np.arange(n), 400)
    tau = np.tile((np.arange(400) + 0.5) / 400, n)
    pts = boundary.evaluate(seg, tau)
    nrm = boundary.inward_normal(seg, tau)
    cost = -nrm @ np.asarray(direction, dtype=float)
    if near_x is not None:
        cost = cost + 10.0 * np.where(nrm[:, 1] > 0.5, (pts[:, 0] - near_x) ** 2, 1e3)
    i = int(np.argmin(cost))
    return pts[i], nrm[i]


def egg_fixel_problem(pose=(0.06, 0.04, 0.05), friction: float = 0.1) -> Problem:
    """
    Return the B-spline egg with three fixels on its boundary at the goal pose.

    One fixel touches the left end (normal about (1, 0)); two touch the
    underside near x = -0.8 and x = 0.8 with the curve's inward normal there.
    Mass 1 kg, inertia of a uniform lamina of that mass.
    """
    from seating_planner.dynamics.model import Fixel, problem_from_fixels

    boundary = egg_boundary()
    area, _, polar = _polygon_moments(boundary.polyline(256)[:-1])
    left = _boundary_point_with_normal(boundary, (1.0, 0.0))
    bottom_l = _boundary_point_with_normal(boundary, (0.0, 1.0), near_x=-0.8)
    bottom_r = _boundary_point_with_normal(boundary, (0.0, 1.0), near_x=0.8)
    fixels = [Fixel(p, n, friction) for p, n in (left, bottom_l, bottom_r)]
    part = Part(mass=1.0, inertia=polar / area, pose=pose, boundary=boundary)
    return problem_from_fixels(part, fixels, time_step=1.0)


#: An L-shaped bracket (3 m by 3 m, arms 1 m thick) before centring on its centroid.
L_BRACKET = ((0.0, 0.0), (3.0, 0.0), (3.0, 1.0), (1.0, 1.0), (1.0, 3.0), (0.0, 3.0))


def l_bracket_fixel_problem(pose=(0.02, 0.1, -0.04), friction: float = 0.1) -> Problem:
    """
    Return the L-bracket (centred on its centroid) with three fixels at the goal pose.

    Fixels: on the outer vertical edge at the height of the centroid (normal
    (1, 0)), and on the bottom edge near both ends (normal (0, 1)).
    """
    from seating_planner.geometry import Boundary
    from seating_planner.dynamics.model import Fixel, problem_from_fixels

    raw = np.array(L_BRACKET)
    area, centroid, polar = _polygon_moments(raw)
    pts = raw - centroid
    boundary = Boundary('polygon', pts)
    x_min, y_min = pts[:, 0].min(), pts[:, 1].min()
    fixels = [Fixel((x_min, 0.0), (1.0, 0.0), friction),
              Fixel((x_min + 0.5, y_min), (0.0, 1.0), friction),
              Fixel((x_min + 2.5, y_min), (0.0, 1.0), friction)]
    part = Part(mass=1.0, inertia=polar / area, pose=pose, boundary=boundary)
    return problem_from_fixels(part, fixels, time_step=1.0)


def ambiguous_fixture() -> Problem:
    """
    Return a three-fixel fixture with friction 0.6 where some seating impulses are ambiguous.

    Found by sampling random fixtures: for the impulse apex + g_1 + g_2 + g_3 of
    its seating set, the LCP has a solution that seats the part and others in
    which contact 2 separates (the other two jam).
    """
    points = ((-0.9396, -0.3423), (-0.1344, 0.9909), (0.7275, -0.6861))
    normals = np.array([(0.985, -0.1728), (0.3427, -0.9394), (-0.9517, 0.307)])
    normals /= np.linalg.norm(normals, axis=1)[:, None]
    gaps = (0.27, 0.263, 0.015)
    contacts = [Contact(r, n, g, 0.6) for r, n, g in zip(points, normals, gaps)]
    return Problem(Part(mass=1.0, inertia=0.5), contacts, time_step=1.0)


#: The Example 2 rectangle (part frame) and its three fixels, with a pose near seating.
RECTANGLE = ((-1.0, -1.0), (1.5, -1.0), (1.5, 1.0), (-1.0, 1.0))
RECTANGLE_FIXELS = (((-1.0, 0.0), (1.0, 0.0)), ((0.0, -1.0), (0.0, 1.0)),
                    ((1.0, -1.0), (0.0, 1.0)))
RECTANGLE_POSE = (0.1, 0.05, 0.02)


def rectangle_fixture(pose=RECTANGLE_POSE, mu: float = 0.1, velocity=(0.0, 0.0, 0.0)):
    """Return ``(part, fixels)``: the Example 2 rectangle at ``pose`` and its fixels."""
    from seating_planner.geometry import Boundary
    from seating_planner.dynamics.model import Fixel

    part = Part(mass=1.0, inertia=1.0, velocity=velocity, pose=pose,
                boundary=Boundary('polygon', RECTANGLE))
    fixels = tuple(Fixel(p, n, mu, name=f'fixels[{i}]')
                   for i, (p, n) in enumerate(RECTANGLE_FIXELS))
    return part, fixels


def jamming_fixture() -> Problem:
    """
    Return a random-looking fixture (friction up to 0.92) where Lemke's solution does not seat.

    For every impulse apex + w (g_1 + g_2 + g_3), w > 0, of its seating set the
    LCP has a seating solution, but Lemke's method (default covering) returns
    one in which contact 2 stays open.
    """
    points = ((-1.102, 0.518), (-0.484, 1.117), (-0.447, -1.132))
    angles = (-0.168, -0.977, 0.992)
    gaps = (0.27, 0.06, 0.194)
    mus = (0.1, 0.92, 0.56)
    contacts = [Contact(r, (np.cos(a), np.sin(a)), g, m)
                for r, a, g, m in zip(points, angles, gaps, mus)]
    return Problem(Part(mass=2.855, inertia=2.862), contacts, time_step=1.0)


def _verified_doc(name, inertia, pose, points, fixels) -> dict:
    """Return a verified scenario mapping (verified_small's settings) of a polygon part."""
    return {
        'name': name, 'time_step': 1.0,
        'part': {'mass': 1.0, 'inertia': inertia, 'velocity': [0.0, 0.0, 0.0], 'pose': pose,
                 'boundary': {'kind': 'polygon', 'points': points}},
        'fixels': [{'position': p, 'normal': n, 'friction': 0.15} for p, n in fixels],
        'pusher': {'friction': 0.1, 'tip': {'shape': 'applied_force'}},
        'push_region': {'resolution': 0.01, 'max_push_points': 10,
                        'require_stability': False},
        'execution': {'mode': 'hold', 'seat_tolerance': 0.001},
        'verify': {'rollouts': 32, 'pose_uncertainty': [0.003, 0.003, 0.003],
                   'friction_uncertainty': 0.2, 'candidates': 10, 'seed': 0},
    }


#: Verified scenarios that are not shipped (fixtures no one tuned the planner on): polygon
#: parts centred on their centroids, each against a side stop and two floor fixels, with
#: more than 48 candidate pushes (the screening cap) each.
UNSEEN_VERIFIED = {
    'trapezoid': _verified_doc(
        'trapezoid', 0.271242, [0.015, 0.04, 0.05],
        [[-0.777419, -0.435484], [0.922581, -0.435484], [0.622581, 0.464516],
         [-0.777419, 0.464516]],
        [([-0.777419, 0.064516], [1.0, 0.0]), ([-0.377419, -0.435484], [0.0, 1.0]),
         ([0.622581, -0.435484], [0.0, 1.0])]),
    'house': _verified_doc(
        'house', 0.148186, [0.01, 0.03, -0.04],
        [[-0.5, -0.457407], [0.5, -0.457407], [0.5, 0.242593], [0.0, 0.642593],
         [-0.5, 0.242593]],
        [([-0.5, -0.157407], [1.0, 0.0]), ([-0.3, -0.457407], [0.0, 1.0]),
         ([0.3, -0.457407], [0.0, 1.0])]),
    'tee': _verified_doc(
        'tee', 0.200032, [0.012, 0.03, 0.04],
        [[-0.2, -0.712162], [0.2, -0.712162], [0.2, 0.087838], [0.7, 0.087838],
         [0.7, 0.387838], [-0.7, 0.387838], [-0.7, 0.087838], [-0.2, 0.087838]],
        [([-0.2, -0.412162], [1.0, 0.0]), ([-0.5, 0.087838], [0.0, 1.0]),
         ([0.5, 0.087838], [0.0, 1.0])]),
}
