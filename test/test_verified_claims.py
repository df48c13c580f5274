"""
Every verified push a plan reports carries its own rollouts (issue 19).

For the shipped verified scenarios and for fixtures that are not shipped
(``problems.UNSEEN_VERIFIED``, all with more than ``MAX_SCREENED`` candidates),
each reported push with rollouts is replayed through the public single-push
path (``push_spec`` of the reported point, ``simulate_push`` on each of the
first n draws of ``draw_perturbations``): the seated count, the failure
description and the hold time must equal the claim exactly.  Then the
independent oracle (test/mujoco_oracle.py) rolls each push out on 64 fresh
draws of its own: the claimed rate must be within 0.15.
"""

import functools

import mujoco_oracle
import numpy as np
from problems import SCENARIOS, UNSEEN_VERIFIED
import pytest
from seating_planner.execution.verification import (
    describe_failure, draw_perturbations, MAX_SCREENED, simulate_push)
from seating_planner.execution.verified_plan import push_spec
from seating_planner.planner import Planner
from seating_planner.scenario import load_scenario
import yaml

SHIPPED = ('rectangle_fixels', 'curved_bspline', 'l_bracket')
NAMES = SHIPPED + tuple(UNSEEN_VERIFIED)
#: How far a claimed rate may be from the oracle's on 64 rollouts (the issue's criterion).
ORACLE_TOLERANCE = 0.15


@pytest.fixture(scope='module')
def scenario_path(tmp_path_factory):
    folder = tmp_path_factory.mktemp('unseen')

    def path(name):
        if name in SHIPPED:
            return SCENARIOS / 'verified_small' / f'{name}.yaml'
        out = folder / f'{name}.yaml'
        if not out.exists():
            out.write_text(yaml.safe_dump(UNSEEN_VERIFIED[name]), encoding='utf-8')
        return out
    return path


@functools.lru_cache(maxsize=None)
def _plan(path):
    scenario = load_scenario(path)
    return scenario, Planner().plan(scenario)


def _claims(path):
    scenario, result = _plan(path)
    assert result.verified and result.status in ('ok', 'no_robust_push'), result.message
    claims = [p for p in result.push_points if p.rollouts]
    assert claims, result.message
    return scenario, result, claims


@pytest.mark.slow
@pytest.mark.parametrize('name', NAMES)
def test_every_claim_replays_exactly_through_the_single_push_path(name, scenario_path):
    scenario, result, claims = _claims(scenario_path(name))
    part, fixels, v = scenario.problem.part, scenario.fixels, scenario.verify
    tol = scenario.execution.seat_tolerance * float(part.boundary.scale)
    # the candidate count passes the screening cap: pushes past it are where claims went
    # to other pushes
    assert int(result.message.split(' candidate pushes')[0].split(' of ')[-1]) > MAX_SCREENED
    wrong = []
    for k, push in enumerate(claims):
        draws = draw_perturbations(part, fixels, push.rollouts, v.pose_uncertainty,
                                   v.friction_uncertainty, v.seed)
        spec = push_spec(scenario, push)
        outcomes = [simulate_push(part, fixels, spec, scenario.execution.mode, tol,
                                  pose=pose, friction=mu)[0]
                    for pose, mu in zip(draws.poses, draws.friction)]
        seated = sum(o.kind == 'seated' for o in outcomes)
        claimed = push.success_rate * push.rollouts
        times = [o.time for o in outcomes if o.kind == 'seated']
        if seated != claimed or describe_failure(outcomes, tol) != push.outcome or \
                not np.array_equal(max(times) if times else np.nan, push.hold_time,
                                   equal_nan=True):
            wrong.append((k + 1, push.source, push.position, push.direction, claimed, seated))
    assert not wrong, wrong


@pytest.mark.slow
@pytest.mark.parametrize('name', NAMES)
def test_every_claim_agrees_with_the_independent_oracle(name, scenario_path):
    path = scenario_path(name)
    _, _, claims = _claims(path)
    far = []
    for k, push in enumerate(claims):
        rate = mujoco_oracle.seat_rate(path, push.position, push.direction,
                                       float(np.linalg.norm(push.force)), rollouts=64)
        if abs(push.success_rate - rate) > ORACLE_TOLERANCE:
            far.append((k + 1, push.source, push.position, push.success_rate, rate))
    assert not far, far
