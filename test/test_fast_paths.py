"""
The vectorised hot paths agree with straightforward reference implementations.

``ImpulseSet.from_h`` (batched facet test, pair normals by one gather) and the
pieces of ``rank_push_points`` (candidate assembly, selection, the one ray test
of the normal and edge wrenches, the one-step point construction, the optional
prebuilt target cone and the memoised candidates), the closed-form Bezier
evaluation of degrees 0 and 1 and the arc-length table's one-evaluation
placement (``ArcLengthTable.place``) are compared with the plain
per-row / per-candidate code they replaced, on seeded random inputs that
include unbounded, empty, flat, redundant, duplicate and zero-row cases.
"""

import dataclasses
import functools
import itertools
import math

import numpy as np
from problems import egg_fixel_problem, example2_fixel_problem, l_bracket_fixel_problem
import pytest
from scipy.optimize import linprog
from scipy.spatial.transform import Rotation
from seating_planner.errors import DegenerateFixtureError
from seating_planner.geometry import bezier_derivative_ctrl, bezier_eval, gauss_arc_lengths
from seating_planner.pushing.push_region import ArcLengthTable, compute_push_region, target_cone
from seating_planner.pushing.ranking import (
    _candidates, _margin_bound, _ranked_point, _ray_test, _runs, _select, GRID_POINTS, PushPoint,
    rank_push_points)
from seating_planner.sets.polyhedra import cone_facets, ImpulseSet, TOL
from seating_planner.sets.seating_set import compute_seating_set

# ----------------------------------------------------------------------------------------------
# Reference implementations (one row, one subset, one candidate at a time)
# ----------------------------------------------------------------------------------------------


def _ref_dedupe(rows, tol=1e-9):
    rows = np.asarray(rows, dtype=float)
    if len(rows) < 2:
        return rows
    scale = np.maximum(1.0, np.max(np.abs(rows), axis=1))
    close = np.max(np.abs(rows[:, None, :] - rows[None, :, :]), axis=2) <= tol * scale[None, :]
    return rows[~np.tril(close, k=-1).any(axis=1)]


def _ref_normals(rows):
    """Return the unit normals of the independent (d-1)-subsets of rows, in lexicographic order."""
    k, d = rows.shape
    out = []
    for subset in itertools.combinations(range(k), d - 1):
        sub = rows[list(subset)]
        n = np.cross(sub[0], sub[1]) if d == 3 else np.array([-sub[0, 1], sub[0, 0]])
        norm = np.linalg.norm(n)
        if norm > TOL * max(float(np.prod(np.linalg.norm(sub, axis=1))), 1e-300):
            out.append(n / norm)
    return np.array(out).reshape(-1, d)


def _ref_supporting(cand, rows):
    both = np.vstack([cand, -cand])
    return both[np.all(both @ rows.T >= -TOL, axis=1)]


def _ref_cone_facets(generators):
    gens = np.asarray(generators, dtype=float)
    gens = gens / np.linalg.norm(gens, axis=1)[:, None]
    if np.linalg.matrix_rank(gens, tol=1e-9) < gens.shape[1]:
        raise DegenerateFixtureError('not full-dimensional')
    normals = _ref_supporting(_ref_normals(gens), gens)
    return _ref_dedupe(normals).reshape(-1, gens.shape[1])     # no row: the whole space


def _ref_from_h(a_mat, b_vec, cost=None):
    """Return ``(A, b, vertices, generators)``, or None when empty."""
    a_mat = np.asarray(a_mat, dtype=float)
    b_vec = np.asarray(b_vec, dtype=float)
    k0, d = a_mat.shape
    norms = np.linalg.norm(a_mat, axis=1)
    zero = norms <= TOL * max(1.0, float(np.max(norms, initial=0.0)))
    if np.any(b_vec[zero] > TOL):
        return None
    rows = _ref_dedupe(np.hstack([a_mat[~zero] / norms[~zero, None],
                                  (b_vec[~zero] / norms[~zero])[:, None]]))
    a_mat, b_vec = rows[:, :d], rows[:, d]
    k = len(a_mat)
    if k == 0 or np.linalg.matrix_rank(a_mat, tol=1e-9 * np.linalg.norm(a_mat, 2)) < d:
        return _ref_with_lineality(a_mat, b_vec, cost)
    vertices = np.zeros((0, d))
    if k >= d:
        scale = 1.0 + np.max(np.abs(b_vec))
        found = []
        for subset in itertools.combinations(range(k), d):
            sub = a_mat[list(subset)]
            if abs(np.linalg.det(sub)) >= 1e-10:
                x = np.linalg.solve(sub, b_vec[list(subset)])
                if np.all(a_mat @ x >= b_vec - 1e-9 * scale):
                    found.append(x)
        vertices = _ref_dedupe(np.array(found).reshape(-1, d), tol=1e-8)
    rays = np.zeros((0, d)) if k < d - 1 else _ref_dedupe(
        _ref_supporting(_ref_normals(a_mat), a_mat))
    if len(vertices) == 0:
        lp = linprog(np.zeros(d), A_ub=-a_mat, b_ub=-b_vec, bounds=[(None, None)] * d,
                     method='highs')
        return None if lp.status != 0 else (a_mat, b_vec, vertices, rays)
    keep = []
    for i in range(k):
        on_v = vertices[np.abs(vertices @ a_mat[i] - b_vec[i]) <= 1e-8 * (1.0 + abs(b_vec[i]))]
        on_r = rays[np.abs(rays @ a_mat[i]) <= 1e-8]
        span = np.vstack([on_v[1:] - on_v[0], on_r]) if len(on_v) else np.zeros((0, d))
        if len(span) and np.linalg.matrix_rank(span, tol=1e-8) >= d - 1:
            keep.append(i)
    if cost is not None and len(vertices) > 1:
        energy = np.einsum('ij,jk,ik->i', vertices, cost, vertices)
        vertices = vertices[np.argsort(energy, kind='stable')]
    return a_mat[keep], b_vec[keep], vertices, rays


def _ref_with_lineality(a_mat, b_vec, cost):
    """Return the reference of a set with a line: its pointed section in L-perp, plus +-L."""
    k, d = a_mat.shape
    if k == 0:
        basis = np.eye(d)
        return a_mat, b_vec, np.zeros((1, d)), np.vstack([basis, -basis])
    _, sv, vt = np.linalg.svd(a_mat)
    rank = int(np.sum(sv > 1e-9 * sv[0]))
    q, lines = vt[:rank].T, vt[rank:]
    aq = a_mat @ q
    if rank == 1:
        col = aq[:, 0]
        ys = [b / a for a, b in zip(col, b_vec)]
        ys = [y for y in ys if np.all(col * y >= b_vec - 1e-9 * (1.0 + np.max(np.abs(b_vec))))]
        if not ys:
            return None
        y_vertices = _ref_dedupe(np.array(ys).reshape(-1, 1), tol=1e-8)
        y_rays = np.array([[sg] for sg in (1.0, -1.0) if np.all(sg * col >= -TOL)]).reshape(-1, 1)
        keep = [i for i in range(k) if np.any(
            np.abs(y_vertices[:, 0] * col[i] - b_vec[i]) <= 1e-8 * (1 + abs(b_vec[i])))]
        a_keep, b_keep = a_mat[keep], b_vec[keep]
    else:
        section = _ref_from_h(aq, b_vec)
        if section is None:
            return None
        _, _, y_vertices, y_rays = section
        kept = {tuple(row) for row in section[0]}
        keep = [i for i in range(k) if tuple(aq[i]) in kept]
        a_keep, b_keep = a_mat[keep], b_vec[keep]
    vertices = y_vertices @ q.T
    if cost is not None and len(vertices) > 1:
        energy = np.einsum('ij,jk,ik->i', vertices, cost, vertices)
        vertices = vertices[np.argsort(energy, kind='stable')]
    return a_keep, b_keep, vertices, np.vstack([y_rays @ q.T, lines, -lines])


def _random_h(rng, kind, d):
    """Return ``(A, b)`` of one of the awkward kinds of H-representation."""
    k = int(rng.integers(1, 9))
    if kind == 'bounded':
        return rng.normal(size=(k + d + 1, d)), -rng.uniform(0.1, 1.0, k + d + 1)
    if kind == 'cone':
        return rng.normal(size=(k, d)) + np.eye(d)[-1] * 2.0, 0.3 * rng.normal(size=k)
    if kind == 'empty':
        n = rng.normal(size=d)
        return (np.vstack([n, -n, rng.normal(size=(k, d))]),
                np.concatenate([[1.0, 1.0], -rng.uniform(0.1, 1.0, k)]))
    if kind == 'integer':   # many planes through one point, parallel and repeated rows
        a = rng.integers(-2, 3, size=(k + 3, d)).astype(float)
        return a, rng.integers(-2, 2, size=len(a)).astype(float)
    if kind == 'redundant':
        a = rng.normal(size=(k + d, d))
        b = -rng.uniform(0.1, 1.0, len(a))
        return np.vstack([a, a[:2] * 3.0, a[:1] * 0.5]), np.concatenate([b, 3.0 * b[:2], [-9.0]])
    if kind == 'zero_rows':
        return (np.vstack([rng.normal(size=(k + d, d)), np.zeros((2, d))]),
                np.concatenate([-rng.uniform(0.1, 1.0, k + d), [-0.5, rng.choice([0.0, 1.0])]]))
    if kind == 'slab':      # contains a line: no vertex, a point of the section instead
        n = rng.normal(size=d)
        return np.vstack([n, -n]), np.array([-1.0, -1.0])
    if kind == 'flat':      # an equality pair: lower-dimensional
        n = rng.normal(size=d)
        return (np.vstack([n, -n, rng.normal(size=(k + d, d))]),
                np.concatenate([[0.3, -0.3], -rng.uniform(0.1, 1.0, k + d)]))
    # 'stack': a translated cone and a cone at the origin, as ImpulseSet.intersect makes
    first = ImpulseSet.translated_cone(rng.normal(size=d), rng.normal(size=(d, d)) + np.eye(d)[-1])
    second = ImpulseSet.translated_cone(np.zeros(d), np.eye(d) + 0.3 * rng.normal(size=(d, d)))
    return np.vstack([first.A, second.A]), np.concatenate([first.b, second.b])


KINDS = ('bounded', 'cone', 'empty', 'integer', 'redundant', 'zero_rows', 'slab', 'flat',
         'stack')


def _close(got, want):
    assert got.shape == want.shape
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)


# ----------------------------------------------------------------------------------------------
# Polyhedra
# ----------------------------------------------------------------------------------------------

@pytest.mark.parametrize('d', [3, 2])
@pytest.mark.parametrize('kind', KINDS)
def test_from_h_matches_the_per_row_reference(kind, d):
    rng = np.random.default_rng(sum(map(ord, kind)) + d)
    for trial in range(25):
        a_mat, b_vec = _random_h(rng, kind, d)
        q = rng.normal(size=(d, d))
        cost = q @ q.T + 0.1 * np.eye(d) if trial % 2 else None
        got = ImpulseSet.from_h(a_mat, b_vec, cost=cost)
        want = _ref_from_h(a_mat, b_vec, cost=cost)
        assert got.empty == (want is None)
        if want is None:
            continue
        for arr, ref in zip((got.A, got.b, got.vertices, got.generators), want):
            _close(arr, ref)
            assert not arr.flags.writeable


def test_cone_facets_match_the_reference():
    rng = np.random.default_rng(7)
    for _ in range(200):
        d = 3 if rng.random() < 0.8 else 2
        gens = rng.normal(size=(int(rng.integers(d, d + 6)), d))
        if rng.random() < 0.5:
            gens[:, -1] = np.abs(gens[:, -1]) + 0.2
        if rng.random() < 0.2:
            gens = np.vstack([gens, 2.0 * gens[:2]])
        try:
            want = _ref_cone_facets(gens)
        except DegenerateFixtureError:
            with pytest.raises(DegenerateFixtureError):
                cone_facets(gens)
            continue
        _close(cone_facets(gens), want)


def test_ray_intervals_match_the_definition():
    rng = np.random.default_rng(3)
    for _ in range(40):
        s = ImpulseSet.from_h(*_random_h(rng, 'stack', 3))
        if s.empty:
            continue
        g = rng.normal(size=(30, 3))
        g[0] = 0.0
        t_min, t_max = s.ray_intervals(g)
        for gi, lo, hi in zip(g, t_min, t_max):
            ag = s.A @ gi
            tol = TOL * np.linalg.norm(gi)
            lower = max([0.0] + [bk / a for a, bk in zip(ag, s.b) if a > tol])
            upper = min([np.inf] + [bk / a for a, bk in zip(ag, s.b) if a < -tol])
            blocked = any(abs(a) <= tol and bk > TOL * (1.0 + abs(bk)) for a, bk in zip(ag, s.b))
            if blocked or lower > upper:
                assert lo == np.inf and hi == -np.inf
            else:
                assert lo == pytest.approx(lower, rel=1e-12, abs=1e-15)
                assert hi == pytest.approx(upper, rel=1e-12, abs=1e-15)


# ----------------------------------------------------------------------------------------------
# Ranking
# ----------------------------------------------------------------------------------------------

@functools.lru_cache(maxsize=None)
def _case(name):
    problem = {'rectangle': example2_fixel_problem, 'egg': egg_fixel_problem,
               'l_bracket': l_bracket_fixel_problem}[name]()
    target = compute_seating_set(problem).seating_set
    part = problem.part
    region = compute_push_region(part.boundary, part.pose, target, 0.1, 0.01)
    return part, target, region


def _ref_candidates(runs, table):
    u = np.linspace(0.0, 1.0, GRID_POINTS)
    parts = []
    for index, run in enumerate(runs):
        cum = np.concatenate([[0.0], np.cumsum(run.lengths)])
        ell = u * cum[-1]
        which = np.clip(np.searchsorted(cum, ell, side='right') - 1, 0, len(run.lengths) - 1)
        parts.append((np.full(len(u), index), np.asarray(run.segments)[which],
                      np.asarray(run.tau0)[which], np.asarray(run.tau1)[which],
                      ell - cum[which], cum[which]))
    run_id, seg, t0, t1, local, start = (np.concatenate(x) for x in zip(*parts))
    tau = table.locate(seg, t0, t1, local)
    return run_id, seg, t0, t1, tau, start + table.within(seg, tau) - table.within(seg, t0)


def _ref_select(run_id, score, ell, run_lengths, max_points):
    order = np.lexsort((run_id, -score))
    order = order[np.isfinite(score[order])]
    chosen, seen = [], set()
    for i in order:
        if run_id[i] not in seen:
            seen.add(run_id[i])
            chosen.append(int(i))
    chosen = chosen[:max_points]
    separation = np.maximum(3.0 * run_lengths / (GRID_POINTS - 1), run_lengths / (max_points + 1))
    taken = {int(run_id[i]): [float(ell[i])] for i in chosen}
    for i in order:
        if len(chosen) >= max_points:
            break
        run = int(run_id[i])
        if int(i) in chosen or run not in taken:
            continue
        if all(abs(float(ell[i]) - e) >= separation[run] * (1.0 - 1e-9) for e in taken[run]):
            chosen.append(int(i))
            taken[run].append(float(ell[i]))
    chosen.sort(key=lambda i: (-score[i], int(run_id[i]), float(ell[i])))
    return chosen


@pytest.mark.parametrize('name', ['rectangle', 'egg', 'l_bracket'])
def test_candidates_match_the_per_run_loop(name):
    part, _, region = _case(name)
    table = ArcLengthTable.build(part.boundary)
    runs = _runs(region, part.boundary.n_segments)
    assert runs
    for got, want in zip(_candidates(runs, table), _ref_candidates(runs, table)):
        assert got.dtype.kind == want.dtype.kind
        assert np.array_equal(got, want)


def test_select_matches_the_reference():
    rng = np.random.default_rng(11)
    for _ in range(300):
        n_runs = int(rng.integers(1, 5))
        run_id = np.repeat(np.arange(n_runs), GRID_POINTS)
        lengths = rng.uniform(0.05, 2.0, n_runs)
        ell = np.tile(np.linspace(0.0, 1.0, GRID_POINTS), n_runs) * lengths[run_id]
        score = rng.choice([0.2, 0.5, 0.9, 1.0], size=len(run_id)) if rng.random() < 0.3 \
            else rng.random(len(run_id))
        score[rng.random(len(run_id)) < 0.2] = -np.inf
        max_points = int(rng.integers(1, 15))
        assert _select(run_id, score, ell, lengths, max_points) == \
            _ref_select(run_id, score, ell, lengths, max_points)


@pytest.mark.parametrize('name', ['rectangle', 'egg', 'l_bracket'])
def test_prebuilt_cone_and_memoised_candidates_give_the_same_points(name):
    from seating_planner.pushing import ranking
    part, target, region = _case(name)
    ranking._pose_free_candidates.cache_clear()
    plain = rank_push_points(part.boundary, part.pose, target, region, 0.1, 10)
    given = rank_push_points(part.boundary, part.pose, target, region, 0.1, 10,
                             cone=target_cone(target))      # candidates from the memo
    assert ranking._pose_free_candidates.cache_info().hits >= 1
    assert plain and len(plain) == len(given)
    for p, q in zip(plain, given):
        for key, value in vars(p).items():
            other = getattr(q, key)
            if isinstance(value, np.ndarray):
                assert np.array_equal(value, other, equal_nan=True)
            else:
                assert value == other or (value != value and other != other)
        for arr in (q.position, q.direction, q.impulse):
            assert not arr.flags.writeable


def _ref_ray_test(r, normal, w, target, cone):
    """Return ``(t_min, t_max, delta)`` with separate ray tests of the normals and the edges."""
    t_min, t_max = target.ray_intervals(w)
    k = len(r)
    if cone.whole:
        return t_min, t_max, np.full(k, 0.5 * np.pi)
    if cone.empty or len(cone.facets) == 0:
        return t_min, t_max, np.zeros(k)
    theta_n = np.arctan2(normal[:, 1], normal[:, 0])
    base = np.zeros((2, k, 3))
    base[0, :, 0] = 1.0
    base[0, :, 2] = -r[:, 1]
    base[1, :, 1] = 1.0
    base[1, :, 2] = r[:, 0]
    a, b = base @ cone.facets.T
    dist = np.abs(np.mod(theta_n[:, None] - np.arctan2(b, a) + np.pi, 2.0 * np.pi) - np.pi)
    bound = np.where(np.hypot(a, b) > 1e-12, 0.5 * np.pi - dist, 0.5 * np.pi)
    delta = np.clip(np.min(bound, axis=1) * (1.0 - 1e-6) - 1e-8, 0.0, 0.5 * np.pi)

    def edges_pass(r, normal, delta):
        c, s = np.cos(delta), np.sin(delta)
        nx, ny = normal[:, 0], normal[:, 1]
        rays = np.empty((len(delta), 2, 3))
        rays[:, 0, 0] = c * nx + s * ny
        rays[:, 0, 1] = -s * nx + c * ny
        rays[:, 1, 0] = c * nx - s * ny
        rays[:, 1, 1] = s * nx + c * ny
        rays[:, :, 2] = r[:, None, 0] * rays[:, :, 1] - r[:, None, 1] * rays[:, :, 0]
        lo, hi = target.ray_intervals(rays)
        return np.all(lo <= hi, axis=1)

    bad = np.flatnonzero(~edges_pass(r, normal, delta))
    lo, hi = np.zeros(len(bad)), delta[bad]
    for _ in range(40):                                 # bisection
        mid = 0.5 * (lo + hi)
        good = edges_pass(r[bad], normal[bad], mid)
        lo, hi = np.where(good, mid, lo), np.where(good, hi, mid)
    delta[bad] = lo
    return t_min, t_max, delta


def test_one_ray_test_matches_separate_ones():
    """Normal and edge wrenches in one ray_intervals call: the same intervals and margins."""
    rng = np.random.default_rng(21)
    bisected = 0
    for trial in range(60):
        target = ImpulseSet.from_h(*_random_h(rng, ('cone', 'stack', 'bounded')[trial % 3], 3))
        if target.empty:
            continue
        cone = target_cone(target)
        if trial % 2 and len(cone.facets):
            # Facets turned a little: their bound is often refused by the ray test, so the
            # bisection runs.
            axis = rng.normal(size=3)
            turn = Rotation.from_rotvec(0.2 * axis / np.linalg.norm(axis)).as_matrix()
            cone = dataclasses.replace(cone, facets=cone.facets @ turn.T)
        k = GRID_POINTS * int(rng.integers(1, 4))
        r = rng.normal(size=(k, 2))
        angle = rng.uniform(-np.pi, np.pi, k)
        normal = np.stack([np.cos(angle), np.sin(angle)], axis=1)
        w = np.column_stack([normal, r[:, 0] * normal[:, 1] - r[:, 1] * normal[:, 0]])
        got = _ray_test(r, normal, w, target, cone)
        want = _ref_ray_test(r, normal, w, target, cone)
        for a, b in zip(got, want):
            assert np.array_equal(a, b)
        if not (cone.whole or cone.empty or len(cone.facets) == 0):
            bisected += int(np.any(got[2] != _margin_bound(r, normal, cone)))
    assert bisected >= 5


def test_ranked_point_is_the_dataclass_construction():
    """The one-step PushPoint of a ranking has exactly the fields the constructor gives."""
    assert not hasattr(PushPoint, '__post_init__')
    rng = np.random.default_rng(5)
    for _ in range(20):
        values = dict(position=rng.normal(size=2), direction=rng.normal(size=2),
                      segment=int(rng.integers(0, 9)), tau=float(rng.random()),
                      min_impulse=float(rng.random()), max_impulse=float(rng.random() + 1.0),
                      impulse=rng.normal(size=3), angular_margin=float(rng.random()),
                      magnitude_tolerance=float(rng.random()),
                      position_tolerance=float(rng.random()), score=float(rng.random()))
        fast, plain = _ranked_point(**values), PushPoint(**values)
        assert type(fast) is PushPoint and sorted(vars(fast)) == sorted(vars(plain))
        for key, value in vars(plain).items():
            if isinstance(value, np.ndarray):
                assert np.array_equal(getattr(fast, key), value, equal_nan=True)
            else:
                assert getattr(fast, key) == value or (value != value and fast.tau == plain.tau)
        for arr in (fast.force, fast.simulated_impulse):
            assert not arr.flags.writeable


# ----------------------------------------------------------------------------------------------
# Bezier evaluation and the arc-length table
# ----------------------------------------------------------------------------------------------

def _ref_bezier_eval(ctrl, t):
    """Return the Bernstein sum by powers for every degree: sum_j C(d, j) t^j (1-t)^(d-j) B_j."""
    degree = ctrl.shape[-2] - 1
    j = np.arange(degree + 1)
    comb = np.array([float(math.comb(degree, int(i))) for i in j])
    tt = np.asarray(t, dtype=float)[..., None]
    basis = comb * tt ** j * (1.0 - tt) ** (degree - j)
    return np.sum(basis[..., None] * ctrl, axis=-2)


def _same_bits(a, b):
    return (a.shape == b.shape and np.array_equal(a, b, equal_nan=True)
            and np.array_equal(np.signbit(a), np.signbit(b)))


def test_bezier_eval_matches_the_bernstein_sum():
    """The closed forms of degrees 0 and 1 give the Bernstein sum's values, bit for bit."""
    rng = np.random.default_rng(31)
    special = np.array([0.0, -0.0, 1.0, 0.5, -0.25, 1.75, np.nan, np.inf, 1e-300, 1 - 1e-16])
    for trial in range(200):
        degree = trial % 4
        k = int(rng.integers(1, 40))
        ctrl = rng.normal(size=(k, degree + 1, 2)) * 10.0 ** rng.integers(-3, 3)
        ctrl[rng.random(ctrl.shape) < 0.05] = -0.0
        t = rng.random(k) if trial % 3 else rng.choice(special, size=k)
        nodes = rng.uniform(-0.5, 1.5, size=(k, 9))                  # (k, m) parameters
        with np.errstate(invalid='ignore', over='ignore'):          # inf * 0 at t = inf
            assert _same_bits(bezier_eval(ctrl, t), _ref_bezier_eval(ctrl, t))
            assert _same_bits(bezier_eval(ctrl[:, None], nodes),
                              _ref_bezier_eval(ctrl[:, None], nodes))
            assert _same_bits(bezier_eval(ctrl[0], special), _ref_bezier_eval(ctrl[0], special))


def _ref_within(boundary, table, seg, tau):
    tau = np.clip(tau, 0.0, 1.0)
    q = len(table.grid) - 1
    j = np.minimum((tau * q).astype(int), q - 1)
    hodo = bezier_derivative_ctrl(boundary.bezier()[seg])
    return table.cumulative[seg, j] + gauss_arc_lengths(hodo, table.grid[j], tau, order=8)


def _ref_locate(boundary, table, seg, t0, t1, ell):
    base = _ref_within(boundary, table, seg, t0)
    total = _ref_within(boundary, table, seg, t1) - base
    with np.errstate(divide='ignore', invalid='ignore'):
        frac = np.where(total > 0, ell / total, 0.0)
    tau = t0 + np.clip(frac, 0.0, 1.0) * (t1 - t0)
    if boundary.degree == 1:
        return tau
    hodo = bezier_derivative_ctrl(boundary.bezier()[seg])
    for _ in range(4):
        err = _ref_within(boundary, table, seg, tau) - base - ell
        speed = np.linalg.norm(_ref_bezier_eval(hodo, tau), axis=-1)
        step = np.where(speed > 0, err / np.where(speed > 0, speed, 1.0), 0.0)
        tau = np.clip(tau - step, t0, t1)
    return tau


@pytest.mark.parametrize('name', ['rectangle', 'egg', 'l_bracket'])
def test_arc_length_table_matches_separate_evaluations(name):
    """place: one basis evaluation per step gives the separate quadratures and tangents."""
    boundary = _case(name)[0].boundary
    table = ArcLengthTable.build(boundary)
    rng = np.random.default_rng(41)
    for _ in range(30):
        k = int(rng.integers(2, 70))
        seg = rng.integers(0, boundary.n_segments, k)
        t0 = rng.choice([0.0, 0.25, rng.random()], size=k)
        t1 = np.minimum(t0 + rng.choice([1.0, 0.5, rng.random()], size=k), 1.0)
        ell = rng.random(k) * _ref_within(boundary, table, seg, t1)
        tau, base, length, tangent, speed = table.place(seg, t0, t1, ell)
        assert np.array_equal(tau, _ref_locate(boundary, table, seg, t0, t1, ell))
        assert np.array_equal(table.locate(seg, t0, t1, ell), tau)
        assert np.array_equal(base, _ref_within(boundary, table, seg, t0))
        assert np.array_equal(length, _ref_within(boundary, table, seg, tau))
        assert np.array_equal(table.within(seg, tau), length)
        assert np.array_equal(tangent, boundary.tangent(seg, tau))
        assert np.array_equal(speed, np.linalg.norm(tangent, axis=1))
        assert np.array_equal(boundary.normals_from_tangents(tangent, speed),
                              boundary.inward_normal(seg, tau), equal_nan=True)


@pytest.mark.parametrize('memo_pieces', [0, 10 ** 6])
def test_both_candidate_memos_give_the_built_candidates(monkeypatch, memo_pieces):
    from seating_planner.pushing import ranking
    part, _, region = _case('egg')
    monkeypatch.setattr(ranking, 'MEMO_PIECES', memo_pieces)
    ranking._pose_free_candidates.cache_clear()
    ranking._large_pose_free_candidates.cache_clear()
    built = ranking._build_candidates(part.boundary, region.pieces)
    for _ in range(2):
        got = ranking._memoised_candidates(part.boundary, region.pieces)
        assert len(got) == len(built)
        for x, y in zip(got, built):
            assert x.dtype == y.dtype and x.shape == y.shape and x.tobytes() == y.tobytes()
    small, large = (ranking._pose_free_candidates.cache_info(),
                    ranking._large_pose_free_candidates.cache_info())
    used, unused = (large, small) if memo_pieces == 0 else (small, large)
    assert (used.hits, used.misses, unused.currsize) == (1, 1, 0)
