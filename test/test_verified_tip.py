"""
Verified pushes of a robot's tip, sensorless, against the independent tip oracle.

The shipped verified scenarios (config/scenarios/verified/: a real cell's errors,
pose +-1 % of the part size and +-0.02 rad, fixel and pusher friction +-30 %) are
planned with a round tip and with a flat plate.  Each reported claim must replay
exactly through the public single-push path (``simulate_push`` with the tip, on
its draws) and agree within 0.15 (or three standard errors of the difference, for
mid-range rates) with the oracle (test/mujoco_oracle.py:
``seat_rate_tip``, 64 fresh draws: its own model of the tip, its own perturbations,
no code shared).  Where a robust push exists the top push must seat in at least
0.9 of the oracle's rollouts; where none does (a round tip on the tee of
``problems.UNSEEN_VERIFIED``: the oracle's own dense search, ``best_push_tip``,
finds none), the plan must say ``no_robust_push``.
"""

import copy
import functools

import mujoco_oracle
import numpy as np
from problems import SCENARIOS, UNSEEN_VERIFIED
import pytest
from seating_planner.execution.verification import draw_perturbations, simulate_push
from seating_planner.execution.verified_plan import push_spec, scenario_tip
from seating_planner.planner import Planner
from seating_planner.scenario import scenario_from_dict
import yaml

VERIFIED = SCENARIOS / 'verified'
#: Claimed rates within this of the oracle's on 64 rollouts (the issue's criterion) ...
ORACLE_TOLERANCE = 0.15
#: ... or within this many standard errors of the difference of the two binomial rates,
#: where binomial noise alone exceeds 0.15: a push that seats 12 of its 32 rollouts and
#: 13 of the oracle's 64 differs by 0.17 with a standard error of 0.10 (about 60 claims
#: are compared per run; near a rate of 1, where decisions are made, 0.15 is the bound).
ORACLE_SIGMAS = 3.0


def _tolerance(claimed, n, oracle, m=64):
    se = np.sqrt(claimed * (1 - claimed) / n + oracle * (1 - oracle) / m)
    return max(ORACLE_TOLERANCE, ORACLE_SIGMAS * float(se))


#: What the plan must do, from the oracle's dense search (120 lines and vertex directions
#: per tip, the best 5 confirmed on 64 draws; doc/verification.md) and from the oracle's
#: rates of the planner's own pushes: 'robust': a push that seats >= 0.9 exists, and the
#: top push must reach it; 'fair': the best found is below 0.9, the plan says
#: ``no_robust_push``, and its top push must seat in at least 0.75 of the oracle's
#: rollouts.  A plate straddling the bracket's notch or the curved part's shallow valley
#: (source 'straddle') seats 64 / 64 in the oracle; its dense search, which has no such
#: lines, finds 0.375 and 1.00 there.
EXPECTED = {
    ('rectangle_fixels', 'round'): 'robust',
    ('rectangle_fixels', 'flat'): 'robust',
    ('l_bracket', 'round'): 'robust',
    ('l_bracket', 'flat'): 'robust',
    ('curved_bspline', 'round'): 'fair',
    ('curved_bspline', 'flat'): 'robust',
}
CASES = sorted(EXPECTED)


def _size(doc):
    return max(abs(v) for p in doc['part']['boundary']['points'] for v in p)


def _oracle_tip(doc, shape):
    """Return the tip of the library's default size, described for the oracle."""
    size = _size(doc)
    return {'shape': 'round', 'radius': 0.01 * size} if shape == 'round' else \
        {'shape': 'flat', 'width': 0.25 * size}


@pytest.fixture(scope='module')
def scenario_file(tmp_path_factory):
    folder = tmp_path_factory.mktemp('tips')

    def path(name, shape):
        out = folder / f'{name}_{shape}.yaml'
        if not out.exists():
            doc = yaml.safe_load((VERIFIED / f'{name}.yaml').read_text(encoding='utf-8'))
            doc['pusher']['tip'] = {'shape': shape}
            out.write_text(yaml.safe_dump(doc), encoding='utf-8')
        return out
    return path


@functools.lru_cache(maxsize=None)
def _plan(path):
    doc = yaml.safe_load(path.read_text(encoding='utf-8'))
    scenario = scenario_from_dict(doc)
    return doc, scenario, Planner().plan(scenario)


@pytest.mark.slow
@pytest.mark.parametrize('name, shape', CASES)
def test_every_tip_claim_replays_exactly(name, shape, scenario_file):
    _, scenario, result = _plan(scenario_file(name, shape))
    assert result.verified, result.message
    part, fixels, v = scenario.problem.part, scenario.fixels, scenario.verify
    tol = scenario.execution.seat_tolerance * float(part.boundary.scale)
    tip = scenario_tip(scenario)
    assert tip is not None and tip.shape == shape
    wrong = []
    for k, push in enumerate(p for p in result.push_points if p.rollouts):
        draws = draw_perturbations(part, fixels, push.rollouts, v.pose_uncertainty,
                                   v.friction_uncertainty, v.seed, scenario.pusher.friction,
                                   v.pusher_friction_uncertainty)
        spec = push_spec(scenario, push)
        seated = sum(simulate_push(part, fixels, spec, 'hold', tol, pose=pose, friction=mu,
                                   tip=tip, pusher_friction=mu_p)[0].kind == 'seated'
                     for pose, mu, mu_p in zip(draws.poses, draws.friction,
                                               draws.pusher_friction))
        if seated != push.success_rate * push.rollouts:
            wrong.append((k + 1, push.source, push.position, push.success_rate, seated))
    assert not wrong, wrong


@pytest.mark.slow
@pytest.mark.parametrize('name, shape', CASES)
def test_tip_claims_agree_with_the_independent_oracle(name, shape, scenario_file):
    path = scenario_file(name, shape)
    doc, _, result = _plan(path)
    tip = _oracle_tip(doc, shape)
    pusher_error = doc['verify']['pusher_friction_uncertainty']
    rates, far = [], []
    for k, push in enumerate(p for p in result.push_points if p.rollouts):
        rate = mujoco_oracle.seat_rate_tip(path, push.position, push.direction,
                                           float(np.linalg.norm(push.force)), tip,
                                           rollouts=64,
                                           pusher_friction_uncertainty=pusher_error)
        rates.append(rate)
        if abs(push.success_rate - rate) > _tolerance(push.success_rate, push.rollouts, rate):
            far.append((k + 1, push.source, push.position, push.rollouts,
                        push.success_rate, rate))
    assert not far, far
    expected = EXPECTED[(name, shape)]
    if expected == 'robust':
        assert result.status == 'ok' and rates[0] >= 0.9, (result.message, rates[0])
    else:
        # no push seats >= 0.9: the plan says so, with a top push that still does its best
        assert expected == 'fair'
        assert result.status == 'no_robust_push' and rates[0] >= 0.75, \
            (result.message, rates[0])


@pytest.mark.slow
def test_no_robust_push_is_what_the_oracle_finds_too(tmp_path):
    # a round tip on the tee (a fixture not shipped), under a real cell's errors: the
    # oracle's dense search finds nothing near 0.9 either
    doc = copy.deepcopy(UNSEEN_VERIFIED['tee'])
    size = _size(doc)
    doc['verify'].update(pose_uncertainty=[0.01 * size, 0.01 * size, 0.02],
                         friction_uncertainty=0.3, pusher_friction_uncertainty=0.3)
    doc['pusher']['tip'] = {'shape': 'round'}
    path = tmp_path / 'tee_round.yaml'
    path.write_text(yaml.safe_dump(doc), encoding='utf-8')
    _, _, result = _plan(path)
    best, _ = mujoco_oracle.best_push_tip(path, _oracle_tip(doc, 'round'),
                                          pusher_friction_uncertainty=0.3)
    assert best[2] < 0.75, best
    top = result.push_points[0]
    assert result.status == 'no_robust_push', result.message
    assert 'no robust push: the best seats in' in result.message
    assert abs(top.success_rate - best[2]) <= ORACLE_TOLERANCE, (top.success_rate, best)
