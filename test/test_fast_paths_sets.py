"""
The impulse-set shortcuts decide exactly as the code they skip.

Determinant and cross-product bounds stand in for singular value decompositions
(``ImpulseSet.from_h``, ``translated_cone``, ``cone_facets``, ``check_fixture``,
the facet test), a few rows are deduplicated in Python floats, the columns of
eq (21) are memoised, and ``target_cone`` normalises in one pass.  Each is compared,
bit for bit, with the straightforward path on seeded random inputs built to straddle
the thresholds (condition ratios and facet spans near 1e-9 and 1e-8, near-duplicate
rows at the tolerance).
"""

import math

import numpy as np
from problems import egg_fixel_problem, example2_fixel_problem, l_bracket_fixel_problem
import pytest
from seating_planner.dynamics.model import build_model
from seating_planner.errors import DegenerateFixtureError
from seating_planner.pushing.push_region import cones
from seating_planner.sets import polyhedra, rows as row_ops, seating_set
from seating_planner.sets.polyhedra import ImpulseSet
from seating_planner.sets.rows import (
    dedupe_rows, first_rows_broadcast, normalised_rows, singular_value_bounds)
from seating_planner.sets.seating_set import _paper_form, check_fixture, compute_seating_set
from test_fast_paths import _random_h, KINDS


def _matrix(rng, d, ratio):
    """Return a d x d matrix with sigma_min / sigma_max = ratio, random scale and axes."""
    u, _ = np.linalg.qr(rng.normal(size=(d, d)))
    v, _ = np.linalg.qr(rng.normal(size=(d, d)))
    sv = np.sort(np.concatenate([[1.0, ratio], rng.uniform(ratio, 1.0, d - 2)]))[::-1]
    return 10.0 ** rng.uniform(-3, 3) * (u * sv) @ v.T


def _near_degenerate_h(rng, d):
    """Return ``(A, b)`` close to a threshold: nearly flat, nearly repeated or a tiny facet."""
    kind = rng.integers(3)
    k = int(rng.integers(d, d + 5))
    eps = 10.0 ** rng.uniform(-11.5, -6.5)
    if kind == 0:       # rows nearly in a hyperplane (rank d - 1 up to eps)
        a = rng.normal(size=(k, d))
        a[:, -1] = eps * rng.normal(size=k)
        return a, -rng.uniform(0.1, 1.0, k)
    if kind == 1:       # near-duplicate rows, off by about the deduplication tolerance
        a = rng.normal(size=(k, d))
        b = -rng.uniform(0.1, 1.0, k)
        a /= np.linalg.norm(a, axis=1)[:, None]
        off = 1e-9 * rng.uniform(0.5, 2.0) * rng.choice([-1.0, 1.0], size=d)
        return np.vstack([a, a[:2] + off]), np.concatenate([b, b[:2] + off[0]])
    # a cone cut by a plane eps from its apex: a facet whose vertices are eps apart
    gens = np.eye(d) + 0.3 * rng.normal(size=(d, d))
    cone = ImpulseSet.translated_cone(np.zeros(d), gens)
    cut = -gens.sum(axis=0)
    return np.vstack([cone.A, cut]), np.concatenate([cone.b, [-eps * np.linalg.norm(cut)]])


def _plain(monkeypatch):
    """Disable every shortcut: the singular values and the broadcast decide everything."""
    monkeypatch.setattr(polyhedra, 'singular_value_bounds', lambda rows: (0.0, math.inf))
    monkeypatch.setattr(seating_set, 'singular_value_bounds', lambda rows: (0.0, math.inf))
    monkeypatch.setattr(polyhedra, '_surely_pointed', lambda abs_dets, k, d: False)
    monkeypatch.setattr(polyhedra, '_spans_facet', lambda span, d: False)
    monkeypatch.setattr(row_ops, 'SMALL_DEDUPE', 1)


def _outcome(f, *args, **kwargs):
    """Return the arrays of an ImpulseSet (or the array) f gives, or the error class."""
    try:
        out = f(*args, **kwargs)
    except (DegenerateFixtureError, np.linalg.LinAlgError) as exc:
        return type(exc)
    if isinstance(out, ImpulseSet):
        return (out.empty, out.A, out.b, out.vertices, out.generators)
    return out


def _same(x, y):
    if isinstance(x, tuple):
        assert len(x) == len(y)
        for p, q in zip(x, y):
            _same(p, q)
    elif isinstance(x, np.ndarray):
        assert x.shape == y.shape and x.tobytes() == y.tobytes()    # bit for bit
    else:
        assert x == y


def _cases(seed, n=150):
    rng = np.random.default_rng(seed)
    for trial in range(n):
        d = 3 if trial % 4 else 2
        if trial % 3 == 0:
            yield 'from_h', d, _random_h(rng, KINDS[trial % len(KINDS)], d)
        elif trial % 3 == 1:
            yield 'from_h', d, _near_degenerate_h(rng, d)
        else:
            ratio = 10.0 ** rng.uniform(-10.5, -7.5)
            gens = _matrix(rng, d, ratio)
            if rng.random() < 0.5:
                yield 'cone', d, (rng.normal(size=d), gens)
            else:
                yield 'facets', d, (np.vstack([gens, rng.normal(size=(int(rng.integers(3)), d))]),)


def _run(kind, args):
    if kind == 'from_h':
        return _outcome(ImpulseSet.from_h, *args)
    if kind == 'cone':
        return _outcome(ImpulseSet.translated_cone, *args)
    return _outcome(polyhedra.cone_facets, *args)


def test_set_construction_is_the_same_without_the_shortcuts(monkeypatch):
    fast = [(kind, args, _run(kind, args)) for kind, _, args in _cases(11)]
    _plain(monkeypatch)
    errors = 0
    for kind, args, got in fast:
        want = _run(kind, args)
        _same(got, want)
        errors += isinstance(want, type)
    assert 0 < errors < len(fast)       # both outcomes occur: the inputs reach the thresholds


def test_check_fixture_raises_exactly_when_the_singular_values_say_so(monkeypatch):
    rng = np.random.default_rng(5)
    mats = [_matrix(rng, d, 10.0 ** rng.uniform(-10.0, -8.0)) for d in (2, 3) for _ in range(150)]

    def outcomes():
        out = []
        for w in mats:
            try:
                check_fixture(w)
                out.append(None)
            except DegenerateFixtureError as exc:
                out.append(str(exc))
        return out

    fast = outcomes()
    _plain(monkeypatch)
    assert fast == outcomes()
    assert 0 < sum(o is None for o in fast) < len(fast)


def test_singular_value_bounds_bound_the_singular_values():
    rng = np.random.default_rng(2)
    decided = 0
    for trial in range(2000):
        d = 2 + trial % 2
        m = _matrix(rng, d, 10.0 ** rng.uniform(-11.0, -7.0))
        low, high = singular_value_bounds(m.tolist())
        sv = np.linalg.svd(m, compute_uv=False)
        # bounds up to the rounding of the determinant (about 1e-16 F^d)
        assert low <= sv[-1] + 1e-14 * high and high >= sv[0] * (1 - 1e-12)
        if low > 2e-9 * high:
            decided += 1
            assert sv[-1] > 1e-9 * sv[0]
    assert 0 < decided < 2000


def test_few_rows_deduplicate_as_the_broadcast():
    rng = np.random.default_rng(4)
    for _ in range(3000):
        n, c = int(rng.integers(2, 13)), int(rng.integers(1, 5))
        base = rng.normal(size=(n, c)) * 10.0 ** rng.uniform(-2, 2)
        src = rng.integers(0, n, size=n)
        near = base[src] + 1e-9 * np.maximum(1.0, np.abs(base[src]).max(axis=1))[:, None] \
            * rng.choice([-1.5, -1.0, -0.5, 0.0, 0.5, 1.0, 1.5], size=(n, c))
        rows = np.where(rng.random(n)[:, None] < 0.5, near, base)
        want = rows[first_rows_broadcast(rows, 1e-9)]
        got = dedupe_rows(rows)
        assert got.shape == want.shape and got.tobytes() == want.tobytes()


# ----------------------------------------------------------------------------------------------
# Seating set and target cone against the code they replaced
# ----------------------------------------------------------------------------------------------

PROBLEMS = (example2_fixel_problem, egg_fixel_problem, l_bracket_fixel_problem)


def _ref_paper_k(model, signs):
    nc = model.n_contacts
    idx = [nc + 2 * i + (0 if signs[i] > 0 else 1) for i in range(nc)]
    idx += [4 * nc + i for i in range(nc)]
    idx += [5 * nc + 2 * i + (1 if signs[i] > 0 else 0) for i in range(nc)]
    idx += [7 * nc + i for i in range(nc)]
    return np.hstack([np.eye(4 * nc), -model.B])[:, idx]


@pytest.mark.parametrize('make', PROBLEMS)
def test_paper_form_columns_match_the_index_list(make):
    model = build_model(make())
    rng = np.random.default_rng(1)
    for _ in range(8):
        signs = rng.choice([-1, 1], size=model.n_contacts)
        paper = _paper_form(model, signs)
        want = _ref_paper_k(model, signs)
        assert np.array_equal(paper.K, want)
        assert paper.KinvP.tobytes() == np.linalg.solve(want, model.P).tobytes()
        assert paper.minus_Kinv_a.tobytes() == (-np.linalg.solve(want, model.a)).tobytes()


def _ref_generators(model, signs):
    gens = []
    for i in range(model.n_contacts):
        mu = model.mu[i]
        if signs[i] != 0 or mu == 0.0:
            edge = -int(signs[i]) if mu > 0.0 else 0
            gens.append(-(model.W_n[:, i] + edge * mu * model.W_t[:, i]))
        else:
            for edge in (1, -1):
                gens.append(-(model.W_n[:, i] + edge * mu * model.W_t[:, i]))
    return np.array(gens)


def _ref_target_cone(target):
    none = np.zeros((0, 3))
    scale = 1.0 + float(np.max(np.abs(target.b), initial=0.0))
    if float(target.margin(np.zeros(3))) > 1e-9 * scale:
        return cones.TargetCone(False, True, none, none, np.zeros((3, 0)), none)
    verts = np.asarray(target.vertices, dtype=float).reshape(-1, 3)
    big = np.linalg.norm(verts, axis=1) > 1e-12 * scale
    gens = cones._unit(np.vstack([verts[big], target.generators]))
    gens = gens[np.linalg.norm(gens, axis=1) > 0]
    facets = polyhedra.cone_facets(gens)
    zero = np.zeros(len(gens))
    sx, sy, sz = gens.T
    maps = np.stack([np.stack([zero, -sz, sy], axis=1), np.stack([sz, zero, -sx], axis=1),
                     np.stack([-sy, sx, zero], axis=1)])
    return cones.TargetCone(False, False, gens, facets, maps.reshape(3, 3 * len(gens)),
                            target.A[target.b > 1e-9 * scale])


@pytest.mark.parametrize('make', PROBLEMS)
@pytest.mark.parametrize('mu', [0.0, 0.1, 0.6])
def test_seating_sets_and_target_cones_match_the_replaced_code(make, mu):
    problem = make()
    model = build_model(problem)
    model = type(model)(**{**vars(model), 'mu': np.full(model.n_contacts, mu)})
    result = compute_seating_set(problem, model, frictional=True)
    assert result.seating_set.generators.tobytes() == \
        _ref_generators(model, result.sliding).tobytes()
    assert result.seating_set.generators.flags.c_contiguous     # as the gathered rows are
    for target in (result.seating_set, result.stable_seating_set,
                   result.frictional_stable_seating_set):
        if target.empty:
            continue
        got, want = cones.target_cone(target), _ref_target_cone(target)
        for field in ('empty', 'whole', 'generators', 'facets', 'cross_maps', 'blocking'):
            a, b = getattr(got, field), getattr(want, field)
            assert (a.shape == b.shape and a.tobytes() == b.tobytes()) if \
                isinstance(a, np.ndarray) else a == b, field
        assert got.cross_maps.flags.c_contiguous


# ----------------------------------------------------------------------------------------------
# The model and the set inequalities in plain floats, against the plain formulas
# ----------------------------------------------------------------------------------------------

def _ref_normalised(a_mat, b_vec):
    """Return the rows of ``from_h`` before its vertices: the plain numpy formulas, or None."""
    norms = np.linalg.norm(a_mat, axis=1)
    zero = norms <= 1e-9 * max(1.0, float(np.max(norms, initial=0.0)))
    if np.any(b_vec[zero] > 1e-9):
        return None
    rows = np.hstack([a_mat[~zero], b_vec[~zero, None]]) / norms[~zero, None]
    return rows[first_rows_broadcast(rows, 1e-9)] if len(rows) > 1 else rows


def test_set_rows_normalise_as_the_plain_formulas():
    rng = np.random.default_rng(12)
    for trial in range(4000):
        d = 3 if trial % 3 else 2
        k = int(rng.integers(0, 14))
        a = rng.normal(size=(k, d)) * 10.0 ** rng.uniform(-3, 3, size=(k, 1))
        b = rng.normal(size=k)
        if k:
            pick = rng.random(k)
            a[pick < 0.15] *= 1e-12                                   # zero rows
            b[pick < 0.08] = -np.abs(b[pick < 0.08])                  # ... most satisfiable
            copy = rng.integers(0, k, size=k)
            dup = pick > 0.8
            a[dup], b[dup] = 3.0 * a[copy[dup]], 3.0 * b[copy[dup]]   # repeated planes
            if trial % 50 == 0:
                a[0, 0] = [np.nan, np.inf][trial % 100 // 50]
        want = _ref_normalised(a, b)
        got = normalised_rows(a, b)
        if want is None:
            assert got is None
            continue
        assert got.shape == want.shape and got.flags.c_contiguous
        assert got.tobytes() == want.tobytes()


def test_contact_jacobians_are_the_stacked_rows():
    from seating_planner.geometry import cross2
    from seating_planner.dynamics.model import contact_jacobians, rot90
    rng = np.random.default_rng(3)
    for nc in (1, 2, 3, 5):
        for _ in range(200):
            points = rng.normal(size=(nc, 2)) * 10.0 ** rng.uniform(-3, 1)
            normals = rng.normal(size=(nc, 2))
            tangents = rot90(normals)
            for dof in (2, 3):
                w_n, w_t = contact_jacobians(points, normals, dof)
                for got, direction in ((w_n, normals), (w_t, tangents)):
                    want = np.array([*direction.T, cross2(points, direction)][:dof],
                                    order='F' if dof == 3 else 'C')
                    assert got.shape == want.shape and got.strides == want.strides
                    assert got.tobytes() == want.tobytes()


def test_memoised_boundary_check_refuses_every_time():
    from seating_planner.errors import InvalidInputError
    from seating_planner.geometry import Boundary
    from seating_planner.dynamics.model import Part
    from seating_planner.checks import MAX_MAGNITUDE
    from seating_planner.input.validation import check_part
    square = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]
    far = [[x * 2.0 * MAX_MAGNITUDE, y] for x, y in square]
    for _ in range(2):
        check_part(Part(1.0, 1.0, boundary=Boundary('polygon', np.array(square))))
        with pytest.raises(InvalidInputError) as info:
            check_part(Part(1.0, 1.0, boundary=Boundary('polygon', np.array(far))))
        assert info.value.field == 'part.boundary.points'
