"""
Every reported impulse set against an independent construction (test/independent.py).

Random fixtures (hypothesis, derandomized): friction 0 to 5, parts at rest and
moving, contacts that stick (v_t = 0), unequal mass and inertia, point parts
(2 dof), time steps 0.01 to 1 s.  Each is planned through the scenario
entry point (``scenario_from_dict``, ``Planner.plan``, the CLI's JSON); the
seating set, the stable seating set and the frictional one are compared on
sampled impulses with the construction of test/independent.py, which builds
W_n and W_t itself and decides membership by NNLS and LP, not with the
library's facets.  Samples within 1e-6 (relative) of a face are not compared.
DEGENERATE_FIXTURE is accepted only where the independent criterion (the
singular values of W_n, the rank of the generators) says so; every other
fixture must plan with status ``ok``.  benchmarks/study_oracles.py runs the
same check on many more fixtures.
"""

from collections import Counter
import math

from hypothesis import given, HealthCheck, settings
from hypothesis import strategies as st
import independent as ind
import numpy as np
from seating_planner.cli import plan_to_dict
from seating_planner.errors import DegenerateFixtureError
from seating_planner.planner import Planner
from seating_planner.scenario import scenario_from_dict

#: Impulses sampled per fixture.
SAMPLES = 48

#: Least agreement accepted on the compared samples (the aim, and the result so far, is 1).
AGREEMENT = 0.995

ORACLE_SETTINGS = dict(derandomize=True, deadline=None, database=None,
                       suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])


def _angle_unit(a: float) -> list:
    return [math.cos(a), math.sin(a)]


def random_fixture(rng: np.random.Generator, max_friction: float = 5.0) -> dict:
    """
    Return a scenario dict: a body (3 contacts) or a point (2), random geometry and friction.

    Drawn from ``rng`` (the strategy :func:`fixtures` draws its seed: so the
    proportions below hold, which hypothesis' own biased draws would not
    keep).  Bodies have fixture-like geometry (points around the
    centre of mass, normals inward within 1.2 rad) or arbitrary points and
    normals.

    Friction per contact from [0, 1] or, one draw in three, [0, max_friction];
    sometimes one coefficient for all, sometimes zero.  The part is at rest or
    moving; ``stick`` makes one contact (or, with all gaps closed, every one)
    stick: the gaps are then chosen so that the end-of-step velocity has no
    tangential component there.
    """
    point = rng.random() < 0.25
    dof = 2 if point else 3
    high = max_friction if rng.random() < 1.0 / 3.0 else min(1.0, max_friction)
    mode = rng.choice(['each', 'each', 'same', 'zero'])
    if mode == 'each':
        mu = rng.uniform(0.0, high, size=dof)
    elif mode == 'same':
        mu = np.full(dof, rng.uniform(0.0, high))
    else:
        mu = np.zeros(dof)
    h = float(10.0 ** rng.uniform(-2, 0))
    mass = float(10.0 ** rng.uniform(-1, 1))
    inertia = None if point else float(mass * 10.0 ** rng.uniform(-4, 0))
    if point:
        points = np.zeros((2, 2))
        normals = np.array([_angle_unit(a) for a in rng.uniform(0.0, 2.0 * math.pi, size=2)])
    elif rng.random() < 0.7:
        # Fixture-like: points around the centre of mass, normals inward, tilted.
        angles = rng.uniform(0.0, 2.0 * math.pi, size=3)
        radius = rng.uniform(0.02, 0.3)
        points = radius * np.array([_angle_unit(a) for a in angles])
        normals = np.array([_angle_unit(a + math.pi + t)
                            for a, t in zip(angles, rng.uniform(-1.2, 1.2, size=3))])
    else:
        points = rng.uniform(-0.2, 0.2, size=(3, 2))
        normals = np.array([_angle_unit(a) for a in rng.uniform(0.0, 2.0 * math.pi, size=3)])
    moving = rng.random() < 0.5
    velocity = rng.uniform(-0.5, 0.5, size=dof) * ([1, 1] if point else [1, 1, 10])
    if not moving:
        velocity = np.zeros(dof)
    stick = rng.choice(['none', 'none', 'one', 'all'])
    gaps = rng.uniform(0.0, 0.01, size=dof) * (rng.random(dof) < 0.9)
    if stick != 'none':
        gaps = _sticking_gaps(points, normals, dof, h, rng, stick == 'all')
    contacts = [{'point': [float(x) for x in points[i]], 'normal': [float(x) for x in normals[i]],
                 'gap': float(gaps[i]), 'friction': float(mu[i])} for i in range(dof)]
    part = {'kind': 'point' if point else 'body', 'mass': mass, 'velocity': velocity.tolist()}
    if not point:
        part['inertia'] = inertia
    return {'name': 'oracle', 'time_step': h, 'part': part, 'contacts': contacts}


def three_fixels_one_friction(rng: np.random.Generator) -> dict:
    """Return a body fixture of :func:`random_fixture` with one friction from [0, 1] for all."""
    while True:
        data = random_fixture(rng, max_friction=1.0)
        if data['part']['kind'] == 'body':
            break
    mu = float(rng.uniform(0.0, 1.0))
    for contact in data['contacts']:
        contact['friction'] = mu
    return data


@st.composite
def fixtures(draw, max_friction: float = 5.0):
    """Return :func:`random_fixture` for a drawn seed."""
    return random_fixture(np.random.default_rng(draw(st.integers(0, 2**32 - 1))), max_friction)


@st.composite
def issue_fixtures(draw):
    """Return :func:`three_fixels_one_friction` for a drawn seed."""
    return three_fixels_one_friction(np.random.default_rng(draw(st.integers(0, 2**32 - 1))))


def _sticking_gaps(points, normals, dof, h, rng, every: bool) -> np.ndarray:
    """Return gaps whose seating velocity nu+ does not slide at contact 0 (all gaps 0: none)."""
    if every:
        return np.zeros(dof)
    w_n, w_t = ind.wrench_matrices(points, normals, dof)
    # nu+ orthogonal to W_t,0 with W_n^T nu+ < 0 (gaps = -h W_n^T nu+ > 0).
    basis = np.linalg.svd(w_t[:, :1].T)[2][1:]            # (dof - 1, dof), orthogonal to W_t,0
    for _ in range(50):
        nu = rng.normal(size=dof - 1) @ basis
        gaps = -h * (w_n.T @ nu)
        if np.all(gaps > 0):
            return 0.01 * gaps / np.max(gaps)
    return np.zeros(dof)


def _independent(data) -> ind.IndependentSets:
    part = data['part']
    contacts = data['contacts']
    return ind.build([c['point'] for c in contacts], [c['normal'] for c in contacts],
                     [c['gap'] for c in contacts], [c.get('friction', 0.0) for c in contacts],
                     part['mass'], part.get('inertia'), part['velocity'], data['time_step'])


def check_fixture(data, rng: np.random.Generator, figures: Counter,
                  samples: int = SAMPLES) -> None:
    """
    Plan ``data`` and compare every set with the independent construction; count figures.

    Raises AssertionError on a disagreement: a degenerate answer the criterion
    does not share, a regular fixture that does not plan ``ok``, or agreement
    below :data:`AGREEMENT` on the compared samples of a set.
    """
    sets = _independent(data)
    figures['fixtures'] += 1
    if sets.verdict is not None and sets.verdict.startswith('gray'):
        figures['gray'] += 1
        return
    try:
        result = Planner().plan(scenario_from_dict(data))
    except DegenerateFixtureError as exc:
        assert sets.verdict is not None, f'DEGENERATE_FIXTURE for a regular fixture: {exc}'
        figures['degenerate'] += 1
        return
    assert sets.verdict is None, f'planned although {sets.verdict}'
    assert result.status == 'ok', result.message
    figures['ok'] += 1
    doc = plan_to_dict(result)
    closure = ind.positively_spans(sets.frictional)
    assert doc['force_closure'] is closure
    figures['force_closure'] += closure
    figures['sticking'] += bool(sets.sticking.any())
    figures['point'] += sets.dof == 2
    figures['seating_whole_space'] += result.seating.seating_set.whole_space
    figures['seating_not_pointed'] += not result.seating.seating_set.pointed
    seating = result.seating
    reported = {'seating': seating.seating_set, 'stable': seating.stable_seating_set,
                'frictional': seating.frictional_stable_seating_set}
    if closure:
        assert doc['frictional_stable_seating_set'] == doc['seating_set']
    assert doc['seating_set']['whole_space'] is ind.positively_spans(sets.gens)
    points = ind.samples(sets, rng, samples)
    for which, impulse_set in reported.items():
        agree = compared = 0
        for p in points:
            verdict = ind.classify(sets, p, which)
            figures[f'{which}_{"in" if verdict > 0 else "out" if verdict < 0 else "excluded"}'] \
                += 1
            if verdict == 0:
                continue
            compared += 1
            # The set as reported, {A p >= b}: contains() adds an absolute tolerance of
            # 1e-9 (1 + |p|), coarse for impulses of 1e-6 N s.
            agree += bool(impulse_set.margin(p) >= 0.0) == (verdict > 0)
        figures['compared'] += compared
        figures['agreed'] += agree
        assert compared == 0 or agree >= AGREEMENT * compared, \
            f'{which}: {agree} of {compared} samples agree'


def _report(name: str, f: Counter) -> None:
    print(f'{name}: {dict(f)}; agreement {f["agreed"]} of {f["compared"]} '
          f'({f["agreed"] / max(f["compared"], 1):.4%})')


def test_sets_agree_with_the_independent_construction():
    figures = Counter()

    @settings(max_examples=50, **ORACLE_SETTINGS)
    @given(data=fixtures(max_friction=5.0), seed=st.integers(0, 2**32 - 1))
    def run(data, seed):
        check_fixture(data, np.random.default_rng(seed), figures=figures)

    run()
    _report('oracle, friction up to 5', figures)
    # The strategy reaches the unusual cases, and both sides of every set were compared.
    assert figures['ok'] >= 40, dict(figures)
    assert figures['force_closure'] >= 5 and figures['sticking'] >= 5, dict(figures)
    assert figures['point'] >= 5 and figures['seating_not_pointed'] >= 3, dict(figures)
    for which in ('seating', 'stable', 'frictional'):
        assert figures[f'{which}_in'] >= 50 and figures[f'{which}_out'] >= 50, dict(figures)


def test_three_fixels_with_one_friction_up_to_1():
    # The issue's population: one friction coefficient drawn from [0, 1] for all fixels.
    figures = Counter()

    @settings(max_examples=20, **ORACLE_SETTINGS)
    @given(data=issue_fixtures(), seed=st.integers(0, 2**32 - 1))
    def run(data, seed):
        check_fixture(data, np.random.default_rng(seed), figures)

    run()
    _report('oracle, one friction up to 1', figures)
    assert figures['ok'] >= 15 and figures['force_closure'] >= 3, dict(figures)
    assert figures['point'] == 0, dict(figures)


def test_degenerate_fixtures_are_degenerate_for_both():
    # Parallel normals (a point part), concurrent lines of action (a body): W_n singular.
    rng = np.random.default_rng(0)
    parallel = {'time_step': 0.1, 'part': {'kind': 'point', 'mass': 1.0, 'velocity': [0, 0]},
                'contacts': [{'point': [0, 0], 'normal': [1, 0], 'gap': 0.01, 'friction': 0.2},
                             {'point': [0, 0], 'normal': [-1, 0], 'gap': 0.01, 'friction': 0.2}]}
    concurrent = {'time_step': 0.1, 'part': {'mass': 1.0, 'inertia': 0.01,
                                             'velocity': [0, 0, 0]},
                  'contacts': [{'point': [-0.1, 0], 'normal': [1, 0], 'gap': 0.01},
                               {'point': [0, -0.1], 'normal': [0, 1], 'gap': 0.01},
                               {'point': [0.1, 0.1], 'normal': [-0.6, -0.8], 'gap': 0.01}]}
    # A body whose third normal passes through the intersection of the first two lines
    # (the origin here): W_n has a zero moment row combination.
    concurrent['contacts'][2]['point'] = [0.06, 0.08]
    # W_n = I, but sliding with friction 1 at both contacts of a point makes the two
    # generators -(n_i - sign(v_t,i) t_i) parallel: a flat seating cone.
    flat = {'time_step': 0.1, 'part': {'kind': 'point', 'mass': 1.0, 'velocity': [0, 0]},
            'contacts': [{'point': [0, 0], 'normal': [1, 0], 'gap': 0.01, 'friction': 1.0},
                         {'point': [0, 0], 'normal': [0, 1], 'gap': 0.02, 'friction': 1.0}]}
    figures = Counter()
    for data in (parallel, concurrent, flat):
        assert _independent(data).verdict.startswith('degenerate')
        check_fixture(data, rng, figures)
    assert figures['degenerate'] == 3


def test_the_issue_fixture_plans_in_force_closure():
    data = {'time_step': 0.1, 'part': {'mass': 1.0, 'inertia': 0.01, 'velocity': [0, 0, 0]},
            'contacts': [
                {'point': [-0.1, 0.0], 'normal': [1.0, 0.0], 'gap': 0.002, 'friction': 0.3},
                {'point': [0.0, -0.1], 'normal': [0.0, 1.0], 'gap': 0.004, 'friction': 0.3},
                {'point': [0.08, 0.06], 'normal': [-0.6, -0.8], 'gap': 0.001, 'friction': 0.3}]}
    figures = Counter()
    check_fixture(data, np.random.default_rng(1), figures, samples=90)
    assert figures['ok'] == 1 and figures['force_closure'] == 1
    # Both members and non-members were compared, for every set.
    for which in ('seating', 'stable', 'frictional'):
        assert figures[f'{which}_in'] >= 5 and figures[f'{which}_out'] >= 5, dict(figures)
    assert figures['agreed'] == figures['compared']
