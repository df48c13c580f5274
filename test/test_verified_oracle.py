"""
The verified top push against an independent MuJoCo oracle (test/mujoco_oracle.py).

For each shipped scenario with a boundary and fixels, the verified copy
(config/scenarios/verified_small/: an applied force, hold, 32 rollouts, pose +-0.003 x size and
+-0.003 rad, friction +-20 %) is planned; the top push is then rolled out 64
times by the oracle, with its own perturbations, model and gap computation.
"""

import functools

import mujoco_oracle
import numpy as np
from problems import SCENARIOS
import pytest
from seating_planner.execution.verification import hold_force
from seating_planner.planner import Planner
from seating_planner.scenario import load_scenario

VERIFIED = SCENARIOS / 'verified_small'
NAMES = ('rectangle_fixels', 'curved_bspline', 'l_bracket')
#: Oracle seat rate the top push must reach (the issue's criterion).  On the curved part
#: the best pushes seat in about 0.9 to 0.95 only (a band about 1.5 cm long of the
#: boundary; the failures are jams with gap 2 open just beyond the tolerance): the oracle
#: measures 58 of 64 there, one rollout above the bound (doc/verification.md).
REQUIRED = {'rectangle_fixels': 0.9, 'curved_bspline': 0.9, 'l_bracket': 0.9}


@functools.lru_cache(maxsize=None)
def verified(name):
    return Planner().plan(load_scenario(VERIFIED / f'{name}.yaml'))


@functools.lru_cache(maxsize=None)
def oracle_rate(name, index=0):
    push = verified(name).push_points[index]
    return mujoco_oracle.seat_rate(VERIFIED / f'{name}.yaml', push.position, push.direction,
                                   float(np.linalg.norm(push.force)))


@pytest.mark.parametrize('name', NAMES)
def test_top_push_seats_in_the_independent_oracle(name):
    result = verified(name)
    assert result.verified and result.status == 'ok', result.message
    top = result.push_points[0]
    assert top.rollouts in (32, 64)     # 64: confirmed on 32 fresh draws
    rate = oracle_rate(name)
    assert rate >= REQUIRED[name], (name, top, rate)
    assert abs(top.success_rate - rate) <= 0.15, (name, top.success_rate, rate)


def test_rectangle_top_push_is_robust_where_todays_is_not():
    scenario = load_scenario(SCENARIOS / 'rectangle_fixels.yaml')
    today = Planner().plan(scenario).push_points[0]
    path = VERIFIED / 'rectangle_fixels.yaml'
    today_rate = mujoco_oracle.seat_rate(path, today.position, today.direction,
                                         hold_force(scenario.problem.part))
    assert today_rate < 0.9
    assert oracle_rate('rectangle_fixels') >= 0.9
    assert oracle_rate('rectangle_fixels') > today_rate


def test_oracle_can_fail_a_push():
    # the oracle is not a rubber stamp: a push that jams (straight down at the middle of
    # the rectangle's top edge) seats in none of its rollouts
    path = VERIFIED / 'rectangle_fixels.yaml'
    scenario = load_scenario(path)
    pose = scenario.problem.part.pose
    c, s = np.cos(pose[2]), np.sin(pose[2])
    point = pose[:2] + np.array([[c, -s], [s, c]]) @ np.array([0.0, 1.0])
    direction = np.array([[c, -s], [s, c]]) @ np.array([0.0, -1.0])
    assert mujoco_oracle.seat_rate(path, point, direction, hold_force(scenario.problem.part),
                                   rollouts=8) == 0.0
