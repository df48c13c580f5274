"""
The MuJoCo oracle's robot tip (test/mujoco_oracle.py): outcomes that can fail.

A round tip on the rectangle's corner slips off it (the push that seats every
time as an applied force); the same tip on the top face seats; a tip aimed at a
fixel stops on it and never reaches the part behind it.
"""

from pathlib import Path

import mujoco_oracle
import numpy as np
import pytest

RECTANGLE = (Path(__file__).resolve().parents[1] / 'config' / 'scenarios' / 'verified_small'
             / 'rectangle_fixels.yaml')
#: Part size 1.5 m, mass 1 kg: force = mass x size / (0.5 s)^2.
FORCE = 6.0
ROUND = {'shape': 'round', 'radius': 0.015}
FLAT = {'shape': 'flat', 'width': 0.15}
CORNER = ((1.607, 0.968), (-0.748, -0.663))
#: Top-face pushes straight down the part's -y axis.  A flat plate on the first one seats
#: 0 / 8: as the part turns its contact moves to the plate's end, past the floor fixel
#: below, and the part creeps, balanced on that fixel.
TOP_FACE = {'round': ((0.971, 1.006), (-0.06, -0.998)),
            'flat': ((0.896, 1.011), (-0.06, -0.998))}


def test_round_tip_slips_off_the_corner():
    """The corner push seats as an applied force but not with a round tip."""
    point, direction = CORNER
    assert mujoco_oracle.seat_rate(RECTANGLE, point, direction, FORCE, rollouts=8) == 1.0
    rate = mujoco_oracle.seat_rate_tip(RECTANGLE, point, direction, FORCE, ROUND,
                                       rollouts=32)
    assert rate < 0.1


@pytest.mark.parametrize('tip', [ROUND, FLAT], ids=['round', 'flat'])
def test_face_push_seats_without_tunnelling(tip):
    """A push on the top face seats; the contacts at rest penetrate by micrometres."""
    point, direction = TOP_FACE[tip['shape']]
    rate, out = mujoco_oracle.seat_rate_tip(RECTANGLE, point, direction, FORCE, tip,
                                            rollouts=32, return_outcomes=True)
    assert rate > 0.8
    assert np.all(out['penetration_end'] < 1e-5)
    assert np.all(out['penetration'] < 1e-3)
    assert not np.any(out['tip_inside'])
    assert np.all(out['gaps'] > -1e-4)


@pytest.mark.parametrize('tip', [ROUND, FLAT], ids=['round', 'flat'])
def test_tip_stops_on_a_fixel(tip):
    """A line through the left stop is blocked: the tip rests on the fixel, the part stays."""
    doc = mujoco_oracle.read(RECTANGLE)
    point, direction = (-1.3, 0.0), (1.0, 0.0)
    assert mujoco_oracle.line_blocked(doc, point, direction, tip, 0.2)
    rate, out = mujoco_oracle.seat_rate_tip(RECTANGLE, point, direction, FORCE, tip,
                                            rollouts=4, return_outcomes=True, clearance=0.2,
                                            depth_every=1, horizon=2.0, early_stop=False)
    assert rate == 0.0
    surface = -1.0 - 2 * mujoco_oracle.SPHERE_RTOL * 1.5
    assert np.all(np.abs(out['front'][:, 0] - surface) < 1e-4)
    assert np.all(out['penetration'] < 1e-3)
    assert np.allclose(out['pose'], out['start'], atol=1e-9)


def test_lines_and_blocking():
    """The candidate lines point into the part; a notch narrower than a plate blocks it."""
    doc = mujoco_oracle.read(RECTANGLE)
    lines = mujoco_oracle.push_lines(doc, ROUND)
    assert len(lines) == 120 + 4 * 5
    clearance = mujoco_oracle.clearance_of(doc, doc['verify']['pose_uncertainty'])
    assert not mujoco_oracle.line_blocked(doc, *CORNER, ROUND, clearance)
    bracket = mujoco_oracle.read(RECTANGLE.parent / 'l_bracket.yaml')
    x, y, th = bracket['part']['pose']
    notch = (x - 0.25 * np.cos(th), y - 0.25 * np.sin(th))
    s, _ = mujoco_oracle.first_contact(bracket, notch, (-0.748, -0.663), FLAT)
    assert s < -0.05
    s, _ = mujoco_oracle.first_contact(bracket, notch, (-0.748, -0.663), ROUND)
    assert -0.02 < s < 0


@pytest.mark.slow
def test_search_finds_a_robust_flat_push():
    """The dense search with a flat plate on the rectangle finds a push seating >= 0.9."""
    best, confirmed = mujoco_oracle.best_push_tip(RECTANGLE, FLAT, rollouts_confirm=32)
    assert len(confirmed) == 5
    assert best[2] >= 0.9
    assert all(c[2] <= best[2] for c in confirmed)
