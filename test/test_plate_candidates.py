"""
A flat plate resting on two points of the part: flush and straddling lines.

Known answers on hand-made outlines (a rectangle's faces, a V-notch's level
chord), and on the shipped parts a check by the independent oracle's own
sweep (``mujoco_oracle.first_contact``: its own outline and plate profile): a
straddling plate first touches the part exactly at its chord, with a corner.
"""

import math

import mujoco_oracle
import numpy as np
from problems import SCENARIOS
import pytest
from seating_planner.execution.mujoco_model import outline
from seating_planner.geometry import pose_matrix
from seating_planner.pushing.plate_candidates import flush_lines, plate_candidates, straddle_lines
from seating_planner.scenario import load_scenario

RECTANGLE = np.array([[-1.0, -0.5], [1.0, -0.5], [1.0, 0.5], [-1.0, 0.5]])
#: A unit square whose top is a V-notch: its walls are x = +-2 (y - 0.5).
V_NOTCH = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [0.0, 0.5], [-1.0, 1.0]])


def _lines(lines):
    return [(tuple(np.round(p, 9)), tuple(np.round(d, 9))) for p, d in lines]


#: The rectangle with a dent 0.2 m wide and 0.05 m deep in its top face.
DENTED = np.array([[-1.0, -0.5], [1.0, -0.5], [1.0, 0.5], [0.1, 0.5], [0.0, 0.45],
                   [-0.1, 0.5], [-1.0, 0.5]])


def test_a_plate_is_flush_across_a_dent_no_wider_than_itself():
    assert flush_lines(RECTANGLE, 0.5) == []            # faces are not flush lines
    assert straddle_lines(RECTANGLE, 0.5, 2.0) == []    # convex: nothing to straddle
    assert _lines(flush_lines(DENTED, 0.5)) == [((0.0, 0.5), (0.0, -1.0))]
    assert flush_lines(DENTED, 0.15) == []              # the dent is wider than the plate
    # ... which then straddles it, its corners on the dent's walls
    lines = straddle_lines(DENTED, 0.15, 2.0)
    assert lines and all(abs(p[0]) < 0.1 and 0.45 < p[1] < 0.5 for p, _ in lines)


def test_flush_lines_of_a_curve_are_its_bridges():
    angles = np.arange(64) * 2 * math.pi / 64
    circle = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    assert flush_lines(circle, 0.25) == []              # chords of a convex curve
    # the V-notch's bridge from (1, 1) to (-1, 1), 2 m, pushed straight down
    assert _lines(flush_lines(V_NOTCH, 2.0)) == [((0.0, 1.0), (0.0, -1.0))]
    assert flush_lines(V_NOTCH, 1.9) == []


def test_a_plate_straddles_a_v_notch():
    lines = straddle_lines(V_NOTCH, 0.5, 2.0)
    assert lines
    # the level chord: the walls are 0.5 m apart at y = 0.625
    level = [(p, d) for p, d in lines if abs(d[0]) < 0.02]
    assert level, lines
    p, d = level[0]
    assert np.allclose(d, (0.0, -1.0), atol=0.02) and np.allclose(p, (0.0, 0.625), atol=0.01)
    for p, d in lines:
        assert d[1] < 0.0                                     # into the notch
        e = np.array([-d[1], d[0]])
        for corner in (p + 0.25 * e, p - 0.25 * e):
            wall = abs(abs(corner[0]) - 2.0 * (corner[1] - 0.5))
            assert wall < 1e-9 and 0.5 <= corner[1] <= 1.0, (p, d, corner)


@pytest.mark.parametrize('name', ['l_bracket', 'curved_bspline'])
def test_straddling_plates_touch_at_their_chord_by_the_oracle(name):
    path = SCENARIOS / 'verified' / f'{name}.yaml'
    doc = mujoco_oracle.read(path)
    size = mujoco_oracle.size_of(doc)
    width = 0.25 * size
    boundary = load_scenario(path).problem.part.boundary
    lines = straddle_lines(outline(boundary), width, size)
    assert len(lines) >= 10
    plate = {'shape': 'flat', 'width': width}
    for point, direction in lines:
        s, contact = mujoco_oracle.first_contact(doc, point, direction, plate,
                                                 pose=(0.0, 0.0, 0.0))
        # the face reaches the chord before any other point of the part ...
        assert abs(s) <= 1e-3 * size, (point, direction, s)
        # ... and touches it near a corner, not between them (within 1 % of the size: on
        # the curved part's shallow valley the walls are within 0.1 rad of the face)
        side = float(np.dot(contact - point, (-direction[1], direction[0])))
        assert abs(abs(side) - 0.5 * width) <= 0.01 * size, (point, direction, side)


def test_plate_candidates_keep_the_goal_line_at_the_start_pose():
    scenario = load_scenario(SCENARIOS / 'verified' / 'curved_bspline.yaml')
    part = scenario.problem.part
    poly = outline(part.boundary)
    pose = np.asarray(part.pose, dtype=float)
    width, size = 0.25, float(part.boundary.scale)
    cands = plate_candidates(poly, pose, width, 32, size)
    flush = flush_lines(poly, width)
    goal = flush + straddle_lines(poly, width, size)
    assert [c.source for c in cands] == ['flush'] * len(flush) + \
        ['straddle'] * (len(goal) - len(flush))
    rot, _ = pose_matrix(pose)
    for cand, (point, direction) in zip(cands, goal):
        assert np.allclose(rot @ cand.position + pose[:2], point, atol=1e-12)
        assert np.allclose(rot @ cand.direction, direction, atol=1e-12)
        assert 0 <= cand.segment < part.boundary.n_segments and 0.0 <= cand.tau < 1.0
