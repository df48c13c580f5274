"""
The plain-float and in-place paths of the scenario and model stages agree bit for bit.

``_cast_polygon`` (plain-float polygon ray cast) against the batched ``_cast``;
``fixel_contacts`` on its plain path against its batched path, and against the trusted
cast of validated fixels (values and errors); the trusted contacts
of ``problem_from_fixels`` against the public ``Contact`` constructor; ``build_model``
against the block-matrix construction it replaced (kept here as the reference); the
plain-float range test of ``check_limits`` names the field the per-field checks name.
Seeded random inputs include exact zeros: vertices and origins on lattice points,
axis-aligned rays and rays along edges, origins on vertices and edges.
"""

import collections
import math

import numpy as np
from problems import (
    egg_fixel_problem, example1, example2, example2_fixel_problem, EXAMPLE2_RECTANGLE,
    l_bracket_fixel_problem)
import pytest
from seating_planner.dynamics.model import (
    build_model, Contact, Fixel, Part, Problem, problem_from_fixels)
from seating_planner.errors import GeometryError, InvalidInputError
from seating_planner.geometry import bezier_eval, Boundary, fixel_contacts, raycast
from seating_planner.geometry.frames import cross2
from seating_planner.scenario import check_fixels, check_limits, Scenario

CAST_FIELDS = ('hit', 'distance', 'segment', 'tau', 'crossings', 'on_line', 'tolerance')


def _bits(values) -> bytes:
    """Return the float64 bytes of ``values``: equal bytes are equal bits, signs of zero too."""
    return np.asarray(values, dtype=float).tobytes()


def _random_polygon(rng):
    """Return a random simple counter-clockwise polygon, on lattice points one time in three."""
    while True:
        n = int(rng.integers(3, 9))
        angles = np.sort(rng.uniform(0.0, 2.0 * np.pi, n))
        if rng.uniform() < 1 / 3:
            radii = rng.integers(1, 4, n)
            points = np.round(np.c_[radii * np.cos(angles), radii * np.sin(angles)])
        else:
            radii = rng.uniform(0.5, 2.0, n)
            points = np.c_[radii * np.cos(angles), radii * np.sin(angles)]
        try:
            return Boundary('polygon', _signed_zeros(rng, points))
        except GeometryError:
            continue


def _random_ray(rng, points):
    """Return an origin and a unit direction, often degenerate (see the module docstring)."""
    n = len(points)
    i = int(rng.integers(n))
    edge = points[(i + 1) % n] - points[i]
    origin = [points[i],
              points[i] + rng.choice([0.25, 0.5, rng.uniform()]) * edge,
              np.round(rng.uniform(-3.0, 3.0, 2)),
              rng.uniform(-3.0, 3.0, 2)][rng.integers(4)]
    angle = rng.uniform(0.0, 2.0 * np.pi)
    direction = [np.array([(1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0)][rng.integers(4)]),
                 rng.choice([1.0, -1.0]) * edge / np.linalg.norm(edge),
                 np.array([math.cos(angle), math.sin(angle)])][rng.integers(3)]
    return _signed_zeros(rng, origin), _signed_zeros(rng, direction)


def _signed_zeros(rng, values):
    """Return ``values`` with each zero made -0.0 or +0.0 at random."""
    values = np.array(values, dtype=float)
    zero = values == 0.0
    values[zero] = rng.choice([0.0, -0.0], size=int(zero.sum()))
    return values


def test_cast_polygon_matches_batched_cast():
    rng = np.random.default_rng(12)
    seen = collections.Counter()
    for _ in range(600):
        boundary = _random_polygon(rng)
        rays = [_random_ray(rng, boundary.points) for _ in range(4)]
        origins = np.array([o for o, _ in rays], dtype=float)
        dirs = np.array([d for _, d in rays], dtype=float)
        batched = raycast._as_lists(raycast._cast(boundary.bezier(), origins, dirs))
        plain = raycast._cast_polygon(boundary.vertex_tuples(), origins.tolist(), dirs.tolist())
        for name in CAST_FIELDS:
            assert _bits(getattr(plain, name)) == _bits(getattr(batched, name)), name
        seen['on the boundary'] += sum(batched.on_line)
        seen['miss'] += batched.hit.count(False)
        seen['inside'] += sum(c % 2 for c in batched.crossings)
        seen['hit at a vertex'] += sum(t in (0.0, 1.0) for t in batched.tau)
        seen['tau -0.0'] += sum(t == 0.0 and math.copysign(1.0, t) < 0 for t in batched.tau)
    # The degenerate cases the plain path must reproduce were drawn.
    assert min(seen.values()) >= 20 and len(seen) == 5, seen


def test_polygon_points_match_bezier_eval():
    rng = np.random.default_rng(7)
    for _ in range(300):
        boundary = _random_polygon(rng)
        seg = rng.integers(boundary.n_segments, size=6)
        tau = _signed_zeros(rng, rng.choice([0.0, 1.0, 0.5, rng.uniform()], size=6))
        plain = raycast._polygon_points(boundary.vertex_tuples(), seg.tolist(), tau.tolist())
        assert _bits(plain) == _bits(bezier_eval(boundary.bezier()[seg], tau))


def _fixel_contacts_both(monkeypatch, boundary, pose, positions, normals):
    plain = fixel_contacts(boundary, pose, positions, normals)
    with monkeypatch.context() as patch:
        patch.setattr(raycast, 'PLAIN_CAST_SEGMENTS', 0)
        batched = fixel_contacts(boundary, pose, positions, normals)
    return plain, batched


def test_fixel_contacts_plain_path_matches_batched(monkeypatch):
    rng = np.random.default_rng(3)
    rectangle = Boundary('polygon', np.array(EXAMPLE2_RECTANGLE))
    example2_fixels = (np.array([(-1.0, 0.0), (0.0, -1.0), (1.0, -1.0)]),
                       np.array([(1.0, 0.0), (0.0, 1.0), (0.0, 1.0)]))
    compared = 0
    for trial in range(300):
        if trial % 3 == 0:      # Example 2: the seated pose, walking and jumping poses
            boundary, (positions, normals) = rectangle, example2_fixels
            pose = np.zeros(3) if trial == 0 else np.array(
                [0.1, 0.05, 0.1]) + rng.uniform(-0.02, 0.02, 3) * (trial % 2)
        else:                   # fixels on a random polygon, some backed off its boundary
            boundary = _random_polygon(rng)
            k = int(rng.integers(1, 4))
            seg = rng.integers(boundary.n_segments, size=k)
            tau = rng.choice([0.0, 0.5, rng.uniform()], size=k)
            normals = boundary.inward_normal(seg, tau)
            positions = boundary.evaluate(seg, tau) - rng.choice([0.0, 0.1], size=(k, 1)) * normals
            pose = np.zeros(3)
        try:
            plain, batched = _fixel_contacts_both(monkeypatch, boundary, pose, positions, normals)
        except GeometryError:
            continue            # a ray through a vertex may miss: the error test covers it
        for name in ('gaps', 'points', 'r', 'segments', 'taus'):
            a, b = getattr(plain, name), getattr(batched, name)
            assert a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()
        compared += 1
    assert compared >= 250


@pytest.mark.parametrize('pose, normals', [
    ((0.1, -0.02, 0.0), [(1.0, 0.0), (0.0, 1.0), (0.0, 1.0)]),      # fixel 1 inside the part
    ((0.1, 0.05, 0.0), [(1.0, 0.0), (0.0, -1.0), (0.0, 1.0)]),      # fixel 1's ray misses
])
def test_fixel_contacts_errors_equal_on_both_paths(monkeypatch, pose, normals):
    rectangle = Boundary('polygon', np.array(EXAMPLE2_RECTANGLE))
    positions = [(-1.0, 0.0), (0.0, -1.0), (1.0, -1.0)]
    with pytest.raises(GeometryError) as plain:
        fixel_contacts(rectangle, pose, positions, normals)
    with monkeypatch.context() as patch:
        patch.setattr(raycast, 'PLAIN_CAST_SEGMENTS', 0)
        with pytest.raises(GeometryError) as batched:
            fixel_contacts(rectangle, pose, positions, normals)
    assert plain.value.field == batched.value.field == 'fixels[1]'
    assert str(plain.value) == str(batched.value)


def test_trusted_fixel_contacts_equal_the_checked_ones(monkeypatch):
    rng = np.random.default_rng(5)
    compared = 0
    for trial in range(200):
        boundary = _random_polygon(rng)
        k = int(rng.integers(1, 4))
        seg = rng.integers(boundary.n_segments, size=k)
        tau = rng.choice([0.0, 0.5, rng.uniform()], size=k)
        fixels = [Fixel(p, n) for p, n in zip(
            boundary.evaluate(seg, tau) - rng.choice([0.0, 0.1], size=(k, 1))
            * boundary.inward_normal(seg, tau), boundary.inward_normal(seg, tau))]
        positions = np.array([f.position for f in fixels])
        normals = np.array([f.normal for f in fixels])
        pose = Part(1.0, pose=rng.uniform(-0.05, 0.05, 3) * (trial % 2)).pose
        for cutoff in (raycast.PLAIN_CAST_SEGMENTS, 0):       # plain and batched casts
            with monkeypatch.context() as patch:
                patch.setattr(raycast, 'PLAIN_CAST_SEGMENTS', cutoff)
                try:
                    checked = fixel_contacts(boundary, pose, positions, normals)
                except GeometryError as exc:
                    with pytest.raises(GeometryError) as trusted_exc:
                        raycast.trusted_fixel_contacts(boundary, pose, positions, normals)
                    assert (trusted_exc.value.field, str(trusted_exc.value)) == \
                        (exc.field, str(exc))
                    continue
                r, gaps = raycast.trusted_fixel_contacts(boundary, pose, positions, normals)
            assert r.shape == checked.r.shape and r.tobytes() == checked.r.tobytes()
            assert all(type(g) is float for g in gaps)
            assert _bits(gaps) == checked.gaps.tobytes()
            compared += 1
    assert compared >= 150


def _contact_fields(contact):
    return (contact.point, contact.normal, contact.gap, contact.friction, contact.seated_point)


@pytest.mark.parametrize('make', [example2_fixel_problem, l_bracket_fixel_problem,
                                  egg_fixel_problem])
def test_trusted_contacts_equal_the_public_constructor(make):
    problem = make()
    part = problem.part
    fixels = [Fixel(c.seated_point, c.normal, c.friction) for c in problem.contacts]
    positions = np.array([f.position for f in fixels])
    normals = np.array([f.normal for f in fixels])
    for pose in (part.pose, part.pose + 1e-5, np.zeros(3)):
        moved = Part(part.mass, part.inertia, part.velocity, part.kind, pose, part.boundary)
        got = problem_from_fixels(moved, fixels, 1.0)
        now = fixel_contacts(moved.boundary, pose, positions, normals)
        seated = fixel_contacts(moved.boundary, np.zeros(3), positions, normals).r
        for i, contact in enumerate(got.contacts):
            expect = Contact(point=now.r[i], normal=normals[i], gap=float(now.gaps[i]),
                             friction=fixels[i].friction, seated_point=seated[i],
                             name=f'fixels[{i}]')
            assert type(contact.gap) is float and type(contact.friction) is float
            assert contact.name == expect.name
            for a, b in zip(_contact_fields(contact), _contact_fields(expect)):
                assert _bits(a) == _bits(b)
            for arr in (contact.point, contact.normal, contact.seated_point):
                assert arr.shape == (2,) and arr.dtype == float and not arr.flags.writeable


def _reference_build_model(problem):
    """Return the model's arrays as the block construction of eqs (5), (10)-(18) makes them."""
    part = problem.part
    nc = problem.n_contacts
    points = np.array([c.point for c in problem.contacts])
    normals = np.array([c.normal for c in problem.contacts])
    tangents = np.stack([-normals[:, 1], normals[:, 0]], axis=-1)
    if part.dof == 3:
        w_n = np.vstack([normals.T, cross2(points, normals)])
        w_t = np.vstack([tangents.T, cross2(points, tangents)])
    else:
        w_n = normals.T.copy()
        w_t = tangents.T.copy()
    w_f = np.empty((part.dof, 2 * nc))
    w_f[:, 0::2] = w_t
    w_f[:, 1::2] = -w_t
    e_mat = np.kron(np.eye(nc), np.ones((2, 1)))
    mu = np.array([c.friction for c in problem.contacts])
    u_mat = np.diag(mu)
    m_mat = part.mass_matrix
    m_inv = np.diag(1.0 / np.diag(m_mat))
    psi = np.array([c.gap for c in problem.contacts])
    nu = np.array(part.velocity)
    zero_nn = np.zeros((nc, nc))
    b_mat = np.block([
        [w_n.T @ m_inv @ w_n, w_n.T @ m_inv @ w_f, zero_nn],
        [w_f.T @ m_inv @ w_n, w_f.T @ m_inv @ w_f, e_mat],
        [u_mat, -e_mat.T, zero_nn],
    ])
    p_mat = np.vstack([w_n.T @ m_inv, w_f.T @ m_inv, np.zeros((nc, part.dof))])
    a_vec = np.concatenate([w_n.T @ nu + psi / problem.time_step, w_f.T @ nu, np.zeros(nc)])
    return dict(M=m_mat, M_inv=m_inv, W_n=w_n, W_t=w_t, W_f=w_f, E=e_mat, U=u_mat, B=b_mat,
                P=p_mat, a=a_vec, psi=psi, nu=nu, mu=mu)


def _random_model_problems(rng):
    for make in (example2_fixel_problem, l_bracket_fixel_problem, egg_fixel_problem):
        yield make()
    for _ in range(150):
        body = rng.uniform() < 0.8
        base = example2() if body else example1()
        contacts = [Contact(rng.normal(size=2), (math.cos(a), math.sin(a)),
                            rng.uniform(0.0, 0.3), rng.choice([0.0, rng.uniform(0.0, 1.0)]))
                    for a in rng.uniform(0.0, 2.0 * np.pi, base.n_contacts)]
        moving = rng.uniform() < 0.7
        velocity = rng.normal(size=base.part.dof) if moving else np.zeros(base.part.dof)
        part = Part(rng.uniform(0.1, 5.0), rng.uniform(0.05, 3.0) if body else None, velocity,
                    base.part.kind)
        yield type(base)(part, contacts, rng.choice([0.1, 0.5, 1.0]))


def test_build_model_matches_block_construction():
    rng = np.random.default_rng(5)
    for problem in _random_model_problems(rng):
        model = build_model(problem)
        for name, expect in _reference_build_model(problem).items():
            got = getattr(model, name)
            # Equal bits and equal layouts: BLAS products downstream depend on both.
            assert got.dtype == expect.dtype and got.shape == expect.shape, name
            assert got.strides == expect.strides, name
            assert got.tobytes() == expect.tobytes(), name
            assert not got.flags.writeable, name


def _limit_scenario(**bad):
    """Return an Example 2 scenario with fixels and the values of ``bad`` put in."""
    points = [bad.get(f'point{i}', p) for i, p in enumerate(((-1.0, 0.0), (0.0, -1.0),
                                                             (1.0, -1.0)))]
    contacts = [Contact(p, (0.0, 1.0), bad.get(f'gap{i}', 0.1), bad.get(f'mu{i}', 0.1),
                        name=f'contacts[{i}]') for i, p in enumerate(points)]
    part = Part(1.0, 1.0, bad.get('velocity', (0.0, 0.0, 0.0)), pose=bad.get('pose', (0, 0, 0)))
    fixels = tuple(Fixel(bad.get(f'position{i}', p), (0.0, 1.0), bad.get(f'fixel_mu{i}', 0.1),
                         name=f'fixels[{i}]') for i, p in enumerate(points))
    return Scenario(problem=Problem(part, contacts), fixels=fixels)


@pytest.mark.parametrize('bad, field', [
    ({}, None),
    ({'velocity': (0.0, 2e6, 0.0)}, 'part.velocity'),
    ({'pose': (0.0, -2e6, 0.0)}, 'part.pose'),
    ({'velocity': (0.0, 0.0, 2e6), 'pose': (2e6, 0.0, 0.0)}, 'part.velocity'),
    ({'point1': (0.0, -2e6)}, 'contacts[1].point'),
    ({'gap2': 2e6}, 'contacts[2].gap'),
    ({'mu0': 200.0, 'point1': (2e6, 0.0)}, 'contacts[0].friction'),
    ({'position2': (2e6, 0.0)}, 'fixels[2].position'),
    ({'fixel_mu1': 200.0, 'position2': (2e6, 0.0)}, 'fixels[1].friction'),
])
def test_check_limits_names_the_first_field_out_of_range(bad, field):
    scenario = _limit_scenario(**bad)
    if field is None:
        check_limits(scenario)
        check_fixels(scenario.problem.part, scenario.fixels)
        return
    with pytest.raises(InvalidInputError) as err:
        check_limits(scenario)
    assert err.value.field == field
    if field.startswith('fixels'):
        with pytest.raises(InvalidInputError) as err:
            check_fixels(scenario.problem.part, scenario.fixels)
        assert err.value.field == field


def test_check_limits_leaves_a_nan_to_the_per_field_checks():
    # A NaN fails the plain-float test; the per-field checks then see no magnitude above
    # the limit in it (numpy's max of a NaN is NaN) and go on to the next field.
    scenario = _limit_scenario(point2=(0.0, 2e6))
    object.__setattr__(scenario.problem.contacts[0], 'point', np.array([np.nan, 0.0]))
    with pytest.raises(InvalidInputError) as err:
        check_limits(scenario)
    assert err.value.field == 'contacts[2].point'
