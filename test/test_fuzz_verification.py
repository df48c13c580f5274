"""
Verification runs, fuzzed (hypothesis, derandomized): every push keeps its own rollouts.

Random candidate counts around the screening cap, random ``keep``, refinement
rounds, confirmation and stops (a cancel after a number of polls, a time
budget on a fake clock): whatever the run did, each trial is the push it was
given or made as (the same spec, the same label), its rollouts ran on draws
0 .. n - 1, n is a whole number of stages, and replaying the trial's spec
through ``simulate_push`` on those draws gives the same end, bit for bit.
The screening constants are made small (``unittest.mock.patch``) so that an
example takes a fraction of a second; the code paths are the same.
"""

from types import SimpleNamespace
from unittest import mock

from hypothesis import given, HealthCheck, settings, strategies as st
import numpy as np
from problems import SCENARIOS
import pytest
from seating_planner.execution import verification
from seating_planner.execution.verification import (
    draw_perturbations, hold_force, PushSpec, simulate_push, verify_pushes)
from seating_planner.execution.verified_plan import push_spec
from seating_planner.planner import Planner
from seating_planner.scenario import load_scenario

SETTINGS = dict(derandomize=True, deadline=None, database=None, print_blob=True,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
RECTANGLE = load_scenario(SCENARIOS / 'verified_small' / 'rectangle_fixels.yaml')
PART, FIXELS, VERIFY = RECTANGLE.problem.part, RECTANGLE.fixels, RECTANGLE.verify
TOL = RECTANGLE.execution.seat_tolerance * float(PART.boundary.scale)
#: The rectangle's corners (part frame), counter-clockwise.
CORNERS = np.asarray(PART.boundary.points, dtype=float)


def _push(edge: int, t: float, turn: float) -> PushSpec:
    """Return a push at fraction t of an edge, along its inward normal turned by ``turn``."""
    a, b = CORNERS[edge], CORNERS[(edge + 1) % len(CORNERS)]
    tangent = (b - a) / np.linalg.norm(b - a)
    normal = np.array([-tangent[1], tangent[0]])
    c, s = np.cos(turn), np.sin(turn)
    direction = np.array([c * normal[0] - s * normal[1], s * normal[0] + c * normal[1]])
    return PushSpec(a + t * (b - a), direction, hold_force(PART))


@st.composite
def runs(draw):
    cap = draw(st.integers(3, 7))
    screen = draw(st.integers(1, 3))
    return SimpleNamespace(
        constants=dict(MAX_SCREENED=cap, SCREEN_ROLLOUTS=screen,
                       RACE_ROLLOUTS=draw(st.integers(1, 3)),
                       RACE_MIN_SEATED=draw(st.integers(0, 2)),
                       REFINE_ROUNDS=draw(st.integers(0, 3)),
                       REFINE_TOP=draw(st.integers(1, 3)),
                       CONFIRM_TOP=draw(st.integers(0, 3))),
        pushes=[_push(draw(st.integers(0, 3)), draw(st.floats(0.05, 0.95)),
                      draw(st.floats(-0.6, 0.6)))
                for _ in range(draw(st.integers(0, cap + 3)))],
        keep=draw(st.integers(1, cap + 2)),
        rollouts=draw(st.integers(1, screen + 3)),
        new_per_round=draw(st.integers(0, 3)),
        stop_after=draw(st.one_of(st.none(), st.integers(0, 40))),
        budget_ticks=draw(st.one_of(st.none(), st.integers(0, 40))))


def _check_trial(trial, stages):
    n = trial.stats.n
    assert n in stages, (n, stages)
    assert [o.draw for o in trial.stats.outcomes] == list(range(n))
    if not n:
        return
    draws = draw_perturbations(PART, FIXELS, n, VERIFY.pose_uncertainty,
                               VERIFY.friction_uncertainty, VERIFY.seed)
    for j, outcome in enumerate(trial.stats.outcomes):
        again, _ = simulate_push(PART, FIXELS, trial.spec, 'hold', TOL,
                                 pose=draws.poses[j], friction=draws.friction[j])
        assert again.kind == outcome.kind, (trial.label, j)
        np.testing.assert_array_equal(again.pose, outcome.pose)


@pytest.mark.slow
@settings(max_examples=25, **SETTINGS)
@given(case=runs())
def test_every_trial_keeps_its_own_rollouts(case):
    made = {}

    def neighbours(trial, round_):
        out = []
        for k in range(case.new_per_round):
            shifted = PushSpec(trial.spec.point + 0.01 * (k + 1) * np.array([0.3, -0.2]),
                               trial.spec.direction, trial.spec.magnitude)
            label = ('near', trial.label, round_, k)
            made[label] = shifted
            out.append(verification.PushTrial(spec=shifted, label=label))
        return out

    polls = [0]

    def should_stop():
        polls[0] += 1
        return case.stop_after is not None and polls[0] > case.stop_after

    clock = [0.0]

    def tick():
        clock[0] += 1.0
        return clock[0]

    fake_time = SimpleNamespace(perf_counter=tick)
    deadline = None if case.budget_ticks is None else float(case.budget_ticks)
    with mock.patch.multiple(verification, time=fake_time, **case.constants):
        run = verify_pushes(PART, FIXELS, case.pushes, case.rollouts,
                            VERIFY.pose_uncertainty, VERIFY.friction_uncertainty, 'hold', TOL,
                            case.keep, seed=VERIFY.seed, should_stop=should_stop,
                            deadline=deadline, neighbours=neighbours, threads=2)
    given_count = len(case.pushes)
    assert len(run.trials) == given_count + len(made)
    for i, (trial, spec) in enumerate(zip(run.trials, case.pushes)):
        assert trial.spec is spec and trial.label == i
    for trial in run.trials[given_count:]:
        assert trial.spec is made[trial.label]
    screening = given_count > case.keep
    screen = min(case.rollouts, case.constants['SCREEN_ROLLOUTS']) if screening \
        else case.rollouts
    race = min(case.constants['RACE_ROLLOUTS'], screen) if screening else screen
    stages = {0, race, screen, case.rollouts, 2 * case.rollouts}
    cap = case.constants['MAX_SCREENED']
    for trial in run.trials[cap:given_count] if screening else ():
        assert trial.stats.n == 0        # past the screening cap: never rolled out
    for trial in run.trials:
        _check_trial(trial, stages)
    assert run.rollouts_done >= sum(t.stats.n for t in run.trials)
    if run.cancelled:
        assert case.stop_after is not None
    if run.budget_reached:
        assert deadline is not None


@pytest.mark.slow
@pytest.mark.parametrize('stop_after', [3, 11, 40])
def test_a_stopped_plan_reports_only_pushes_with_their_own_rollouts(stop_after):
    # the planner's whole path (candidates, order, refinement, ranking) stopped part way:
    # each reported push with rollouts replays exactly from the reported point
    polls = [0]

    def should_stop():
        polls[0] += 1
        return polls[0] > stop_after

    result = Planner().plan(RECTANGLE, should_stop=should_stop)
    assert result.verification_cancelled
    claims = [p for p in result.push_points if p.rollouts]
    for push in claims:
        draws = draw_perturbations(PART, FIXELS, push.rollouts, VERIFY.pose_uncertainty,
                                   VERIFY.friction_uncertainty, VERIFY.seed)
        spec = push_spec(RECTANGLE, push)
        seated = sum(simulate_push(PART, FIXELS, spec, 'hold', TOL, pose=pose,
                                   friction=mu)[0].kind == 'seated'
                     for pose, mu in zip(draws.poses, draws.friction))
        assert seated == push.success_rate * push.rollouts, push
