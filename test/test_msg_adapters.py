"""msg_adapters: round trips library -> message -> library, and clear errors on bad messages."""

import array
import dataclasses
import math
from pathlib import Path
from types import SimpleNamespace

from geometry_msgs.msg import Pose, PoseStamped
import msg_adapters as ma
import numpy as np
import pytest
from seating_planner.dynamics.model import Fixel, Part, problem_from_fixels
from seating_planner.errors import (
    DegenerateFixtureError, GeometryError, InvalidInputError, NoPushRegionError, ScenarioError,
    SeatingPlannerError, SolverError)
from seating_planner.geometry import Boundary
from seating_planner.planner import Planner
from seating_planner.pushing.push_region import RegionPiece as LibraryPiece
from seating_planner.pushing.ranking import PushPoint
from seating_planner.scenario import load_scenario, Scenario
from seating_planner.sets.polyhedra import ImpulseSet
from seating_planner_interfaces.msg import Fixel as FixelMsg
from seating_planner_interfaces.msg import ImpulseSet as ImpulseSetMsg
from seating_planner_interfaces.msg import SeatingPlan
from seating_planner_interfaces.srv import PlanSeating
from visualization_msgs.msg import Marker

pytestmark = pytest.mark.ros  # needs rclpy and the interfaces (conftest.py)

RECTANGLE = np.array([[-1.0, -1.0], [1.5, -1.0], [1.5, 1.0], [-1.0, 1.0]])
FIXELS = (Fixel((-1.0, 0.0), (1.0, 0.0), 0.1, name='fixels[0]'),
          Fixel((0.0, -1.0), (0.0, 1.0), 0.1, name='fixels[1]'),
          Fixel((1.0, -1.0), (0.0, 1.0), 0.1, name='fixels[2]'))
POSE = (0.1, 0.05, 0.02)


@pytest.fixture(scope='module')
def example2_result():
    """Return the library plan of Example 2 at the demo pose."""
    part = Part(mass=1.0, inertia=1.0, pose=POSE, boundary=Boundary('polygon', RECTANGLE))
    problem = problem_from_fixels(part, FIXELS, 1.0)
    return Planner().plan(Scenario(problem=problem, fixels=FIXELS, name='example2'))


@pytest.fixture(scope='module')
def curved_result():
    """Return the library plan of the shipped curved B-spline scenario (it has push points)."""
    root = Path(__file__).resolve().parents[1]
    return Planner().plan(load_scenario(root / 'config' / 'scenarios' / 'curved_bspline.yaml'))


def fake_push_point(i: int, unbounded: bool = False) -> PushPoint:
    """Return a library PushPoint with made-up values."""
    return PushPoint(
        position=np.array([0.25 * i, -1.0]), direction=np.array([0.6, 0.8]), segment=i % 4,
        tau=0.1 * i, min_impulse=0.5 + i, max_impulse=math.inf if unbounded else 2.0 + i,
        angular_margin=0.3, magnitude_tolerance=math.inf if unbounded else math.log(2.0),
        position_tolerance=0.2, score=1.0 / (i + 1), impulse=np.array([0.1, 0.2, 0.3]),
        certainty='certain' if i % 2 else 'unchecked',
        certain_min_impulse=0.6 + i if i % 2 else math.nan,
        certain_max_impulse=1.5 + i if i % 2 else math.nan)


FAKE_REGION = SimpleNamespace(pieces=(
    LibraryPiece(segment=0, tau0=0.0, tau1=0.5, status='in', arc_length=1.25),
    LibraryPiece(segment=0, tau0=0.5, tau1=1.0, status='partial', arc_length=1.25),
    LibraryPiece(segment=1, tau0=0.0, tau1=1.0, status='out', arc_length=2.0),
    LibraryPiece(segment=2, tau0=0.0, tau1=1.0, status='in', arc_length=2.5),
    LibraryPiece(segment=3, tau0=0.0, tau1=1.0, status='out', arc_length=2.0),
))


def assert_same_set(a: ImpulseSet, b: ImpulseSet) -> None:
    """Assert two impulse sets are equal array for array (bit for bit)."""
    assert a.empty == b.empty
    for name in ('A', 'b', 'vertices', 'generators'):
        x, y = getattr(a, name), getattr(b, name)
        assert x.shape == y.shape, name
        assert np.array_equal(x, y), name
    if a.apex is None:
        assert b.apex is None
    else:
        assert np.array_equal(a.apex, b.apex)


def assert_same_push_point(lib, fields) -> None:
    """Assert a push point read back from a message equals the library's."""
    assert np.array_equal(fields.position, np.asarray(lib.position, dtype=float))
    assert np.array_equal(fields.direction, np.asarray(lib.direction, dtype=float))
    assert fields.segment == lib.segment
    for name in ma.push.SCALAR_FIELDS:
        assert np.array_equal(getattr(fields, name), float(getattr(lib, name)),
                              equal_nan=True), name
    assert np.array_equal(fields.impulse, np.asarray(lib.impulse, dtype=float))
    assert fields.certainty == lib.certainty
    assert fields.execution == lib.execution and fields.source == lib.source
    assert fields.outcome == lib.outcome and fields.rollouts == lib.rollouts
    assert np.array_equal(fields.force, np.asarray(lib.force, dtype=float), equal_nan=True)
    for name in ma.push.VERIFY_FIELDS:
        assert np.array_equal(getattr(fields, name), float(getattr(lib, name)),
                              equal_nan=True), name


def verified(obj, **fields):
    """Return ``obj`` (a library dataclass) with verification fields set."""
    return dataclasses.replace(obj, **fields)


def verified_push_point(i: int, execution: str = 'hold') -> PushPoint:
    """Return a made-up push point as the verification fills it."""
    force = np.array([1.5 * i, -2.0]) if execution == 'hold' else np.full(2, math.nan)
    return verified(fake_push_point(i), execution=execution, force=force,
                    hold_time=0.25 * i if execution == 'hold' else math.nan,
                    success_rate=0.9, success_lower=0.5 + 0.01 * i, rollouts=32 + i,
                    outcome='seated' if i % 2 else 'jammed: contacts 1, 2 hold, gap 3 open 4.2 mm',
                    source=('region', 'boundary', 'vertex')[i % 3])


# ------------------------------------------------------------------------------ pose

@pytest.mark.parametrize('theta', np.linspace(-math.pi + 1e-9, math.pi, 25))
def test_pose_round_trip(theta):
    pose = (0.3, -1.25, float(theta))
    back = ma.pose_from_msg(ma.pose_to_msg(pose))
    assert back[:2] == pose[:2]
    assert abs(math.remainder(back[2] - pose[2], 2 * math.pi)) < 1e-12


def test_pose_stamped_and_pose_give_the_same_pose():
    msg = PoseStamped()
    ma.pose_to_msg(POSE, msg.pose)
    assert ma.pose_from_msg(msg) == ma.pose_from_msg(msg.pose)
    assert np.allclose(ma.pose_from_msg(msg), POSE, rtol=0, atol=1e-15)


def test_pose_quaternion_within_tolerance_is_renormalised():
    msg = ma.pose_to_msg(POSE)
    scale = math.sqrt(1.0 + 0.5 * ma.QUATERNION_TOLERANCE)  # squared norm 1 + tol / 2
    msg.orientation.z *= scale
    msg.orientation.w *= scale
    assert np.allclose(ma.pose_from_msg(msg), POSE, rtol=0, atol=1e-12)


def test_pose_hand_typed_four_digit_quaternion_is_accepted():
    """The issue's pose: length 1.0000021, as a user types it from a 4-digit printout."""
    msg = Pose()
    msg.orientation.z, msg.orientation.w = -0.04498, 0.99899
    x, y, theta = ma.pose_from_msg(msg)
    assert theta == pytest.approx(2.0 * math.atan2(-0.04498, 0.99899), abs=1e-12)
    assert (x, y) == (0.0, 0.0)


@pytest.mark.parametrize('w', [math.sqrt(1.0 - 0.99 * ma.QUATERNION_TOLERANCE),
                               math.sqrt(1.0 + 0.99 * ma.QUATERNION_TOLERANCE)])
def test_pose_quaternion_inside_tf2_tolerance_is_normalised(w):
    msg = Pose()
    msg.orientation.w = w
    assert ma.pose_from_msg(msg) == (0.0, 0.0, 0.0)


@pytest.mark.parametrize('quaternion', [(0.0, 0.0, 0.0, 1.0 + 1e-2), (0.0, 0.0, 0.0, 0.99),
                                        (0.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.6, 0.9)])
def test_pose_non_unit_quaternion_is_rejected(quaternion):
    msg = Pose()
    o = msg.orientation
    o.x, o.y, o.z, o.w = quaternion
    with pytest.raises(InvalidInputError) as info:
        ma.pose_from_msg(msg, 'request.part_pose')
    assert info.value.field == 'request.part_pose.orientation'
    assert 'unit quaternion' in info.value.message


@pytest.mark.parametrize('where, value', [
    ('position.x', math.nan), ('position.y', math.inf), ('position.z', -math.inf),
    ('orientation.x', math.nan), ('orientation.w', math.inf)])
def test_pose_non_finite_is_rejected(where, value):
    msg = ma.pose_to_msg(POSE)
    part, component = where.split('.')
    setattr(getattr(msg, part), component, value)
    with pytest.raises(InvalidInputError) as info:
        ma.pose_from_msg(msg)
    assert info.value.field == f'part_pose.{part}'
    assert 'finite' in info.value.message


@pytest.mark.parametrize('axis', ['x', 'y'])
def test_pose_roll_or_pitch_is_rejected_beyond_the_tolerance(axis):
    tilt = 10 * ma.PLANAR_TOLERANCE
    msg = Pose()
    setattr(msg.orientation, axis, math.sin(tilt / 2))
    msg.orientation.w = math.cos(tilt / 2)
    with pytest.raises(InvalidInputError) as info:
        ma.pose_from_msg(msg)
    assert info.value.field == 'part_pose.orientation'
    assert 'z axis' in info.value.message


def test_pose_small_tilt_is_accepted_and_the_yaw_kept():
    tilt, yaw = 0.1 * ma.PLANAR_TOLERANCE, 0.7
    # roll about x, then yaw about z: q = q_z(yaw) * q_x(tilt)
    cr, sr, cy, sy = math.cos(tilt / 2), math.sin(tilt / 2), math.cos(yaw / 2), math.sin(yaw / 2)
    msg = Pose()
    msg.orientation.x, msg.orientation.y = cy * sr, sy * sr
    msg.orientation.z, msg.orientation.w = sy * cr, cy * cr
    assert abs(ma.pose_from_msg(msg)[2] - yaw) < 1e-9


# ---------------------------------------------------------------------------- fixels

def test_fixel_round_trip():
    for fixel in FIXELS:
        back = ma.fixel_from_msg(ma.fixel_to_msg(fixel), fixel.name)
        assert np.array_equal(back.position, fixel.position)
        assert np.array_equal(back.normal, fixel.normal)
        assert back.friction == fixel.friction
        assert back.name == fixel.name


def test_fixel_array_round_trip():
    msg = ma.fixel_array_to_msg(FIXELS, 'fixture')
    assert msg.header.frame_id == 'fixture'
    back = ma.fixels_from_msgs(msg.fixels)
    assert [f.name for f in back] == ['fixels[0]', 'fixels[1]', 'fixels[2]']
    for a, b in zip(back, FIXELS):
        assert np.array_equal(a.position, b.position) and np.array_equal(a.normal, b.normal)


def _fixel_msg(normal=(0.0, 1.0, 0.0), friction=0.1, position=(0.0, -1.0, 0.0)):
    msg = FixelMsg(friction=friction)
    msg.position.x, msg.position.y, msg.position.z = position
    msg.normal.x, msg.normal.y, msg.normal.z = normal
    return msg


@pytest.mark.parametrize('kwargs, field, text', [
    ({'normal': (0.0, 1.1, 0.0)}, 'normal', 'unit vector'),
    ({'normal': (0.0, 0.0, 0.0)}, 'normal', 'unit vector'),
    ({'normal': (0.0, 0.8, 0.6)}, 'normal', 'fixture plane'),
    ({'normal': (math.nan, 1.0, 0.0)}, 'normal', 'finite'),
    ({'position': (math.inf, 0.0, 0.0)}, 'position', 'finite'),
    ({'position': (0.0, 0.0, math.nan)}, 'position', 'finite'),
    ({'friction': -0.1}, 'friction', '>= 0'),
    ({'friction': math.inf}, 'friction', 'finite'),
    ({'friction': math.nan}, 'friction', 'finite'),
])
def test_fixel_bad_values_are_rejected_naming_the_field(kwargs, field, text):
    msgs = [ma.fixel_to_msg(FIXELS[0]), _fixel_msg(**kwargs)]
    with pytest.raises(InvalidInputError) as info:
        ma.fixels_from_msgs(msgs, 'fixels')
    assert info.value.field == f'fixels[1].{field}'
    assert text in info.value.message


def test_fixel_nan_friction_takes_the_default():
    assert ma.fixel_from_msg(_fixel_msg(friction=math.nan), default_friction=0.3).friction == 0.3
    assert ma.fixel_from_msg(_fixel_msg(friction=0.2), default_friction=0.3).friction == 0.2


def _same_fixels(got, want):
    assert len(got) == len(want)
    for a, b in zip(got, want):
        assert np.array_equal(a.position, b.position) and np.array_equal(a.normal, b.normal)
        assert (a.friction, a.name) == (b.friction, b.name)


def test_memoised_fixels_match_the_per_message_conversion():
    """fixels_from_msgs (memoised on the numbers) gives what fixel_from_msg gives, never stale."""
    rng = np.random.default_rng(8)
    for trial in range(60):
        n = int(rng.integers(0, 5))
        angles = rng.uniform(-np.pi, np.pi, n)
        frictions = np.where(rng.random(n) < 0.3, math.nan, rng.uniform(0.0, 0.5, n))
        msgs = [_fixel_msg(normal=(math.cos(a), math.sin(a), float(rng.choice([0.0, -0.0]))),
                           friction=float(f), position=tuple(rng.normal(size=3).tolist()))
                for a, f in zip(angles.tolist(), frictions.tolist())]
        default = (None, 0.25)[trial % 2]
        prefix = ('fixels', 'request.fixels')[trial % 3 == 0]
        if default is None and np.isnan(frictions).any():
            with pytest.raises(InvalidInputError):
                ma.fixels_from_msgs(msgs, prefix, default)
            continue
        assert all(type(v) is float for m in msgs for v in (m.position.x, m.normal.z, m.friction))
        want = tuple(ma.fixel_from_msg(m, f'{prefix}[{i}]', default) for i, m in enumerate(msgs))
        _same_fixels(ma.fixels_from_msgs(msgs, prefix, default), want)
        _same_fixels(ma.fixels_from_msgs(msgs, prefix, default), want)       # from the memo
        if n:
            msgs[-1].position.x += 0.5                      # a changed fixture is converted anew
            _same_fixels(ma.fixels_from_msgs(msgs, prefix, default), want[:-1] + (
                ma.fixel_from_msg(msgs[-1], f'{prefix}[{n - 1}]', default),))


def test_fixel_messages_holding_other_types_are_checked_as_before():
    """Values that are not floats (a message filled by hand) skip the memo and its packing."""
    good, bad = ma.fixel_to_msg(FIXELS[0]), ma.fixel_to_msg(FIXELS[1])
    bad.friction = True                                    # would pack as 1.0
    with pytest.raises(InvalidInputError) as info:
        ma.fixels_from_msgs([good, bad])
    assert info.value.field == 'fixels[1].friction'
    whole = ma.fixel_to_msg(FIXELS[1])
    whole.position.x = 0                                   # an int: converted, not rejected
    assert ma.fixels_from_msgs([good, whole])[1].position[0] == 0.0


# ----------------------------------------------------------------------- impulse sets

def _sets(result):
    seating = result.seating
    # Built field by field: a bounded set (no rays) and an empty one.
    corners = np.array([[x, y, z] for x in (0.0, 1.0) for y in (0.0, 2.0) for z in (0.0, 3.0)])
    cube = ImpulseSet(A=np.vstack([np.eye(3), -np.eye(3)]),
                      b=np.array([0.0, 0.0, 0.0, -1.0, -2.0, -3.0]), vertices=corners,
                      generators=np.zeros((0, 3)))
    empty = ImpulseSet(A=np.zeros((0, 3)), b=np.zeros(0), vertices=np.zeros((0, 3)),
                       generators=np.zeros((0, 3)), empty=True)
    return [seating.seating_set, seating.stable_seating_set,
            seating.frictional_stable_seating_set, cube, empty]


def test_impulse_set_round_trip(example2_result):
    sets = _sets(example2_result)
    assert sets[-1].empty and len(sets[-2].vertices) == 8
    for impulse_set in sets:
        msg = ma.impulse_set_to_msg(impulse_set)
        assert isinstance(msg.a, array.array) and msg.a.typecode == 'd'
        assert len(msg.a) == 3 * len(impulse_set.A)
        if impulse_set.empty:
            assert msg.empty and np.all(np.isnan(msg.apex))
        else:
            assert np.array_equal(msg.apex, impulse_set.apex)
        back = ma.impulse_set_from_msg(msg)
        assert_same_set(back, impulse_set)
        assert not back.A.flags.writeable


def test_impulse_set_survives_serialisation(example2_result):
    from rclpy.serialization import deserialize_message, serialize_message
    impulse_set = example2_result.seating.seating_set
    wire = serialize_message(ma.impulse_set_to_msg(impulse_set))
    assert_same_set(ma.impulse_set_from_msg(deserialize_message(wire, ImpulseSetMsg)),
                    impulse_set)


def test_impulse_set_none_is_sent_empty():
    msg = ma.impulse_set_to_msg(None)
    assert msg.empty and len(msg.a) == 0 and np.all(np.isnan(msg.apex))


def test_impulse_set_bad_messages_are_rejected():
    msg = ImpulseSetMsg(a=[1.0, 0.0, 0.0, 1.0], b=[0.0])
    with pytest.raises(InvalidInputError) as info:
        ma.impulse_set_from_msg(msg, 'seating_set')
    assert info.value.field == 'seating_set.a'
    msg = ImpulseSetMsg(a=[1.0, 0.0, 0.0], b=[0.0, 1.0])
    with pytest.raises(InvalidInputError) as info:
        ma.impulse_set_from_msg(msg, 'seating_set')
    assert info.value.field == 'seating_set.b'


def test_impulse_set_2d_is_refused():
    square = ImpulseSet(A=np.vstack([np.eye(2), -np.eye(2)]), b=np.array([0, 0, -1.0, -1.0]),
                        vertices=np.array([[0, 0], [1, 0], [1, 1], [0, 1.0]]),
                        generators=np.zeros((0, 2)))
    with pytest.raises(InvalidInputError):
        ma.impulse_set_to_msg(square)


# ------------------------------------------------------------------ push points, region

@pytest.mark.parametrize('unbounded', [False, True])
@pytest.mark.parametrize('index', [2, 3])
def test_push_point_round_trip(unbounded, index):
    point = fake_push_point(index, unbounded)
    msg = ma.push_point_to_msg(point)
    assert msg.position.z == 0.0 and msg.direction.z == 0.0
    assert math.isinf(msg.max_impulse) == unbounded
    assert_same_push_point(point, ma.push_point_from_msg(msg))


@pytest.mark.parametrize('execution', ['hold', 'strike'])
@pytest.mark.parametrize('index', [1, 2, 3])
def test_verified_push_point_round_trip(execution, index):
    point = verified_push_point(index, execution)
    msg = ma.push_point_to_msg(point)
    assert msg.force.z == 0.0 and msg.execution == execution
    if execution == 'hold':
        assert (msg.force.x, msg.force.y) == (1.5 * index, -2.0)
    else:
        assert math.isnan(msg.force.x) and math.isnan(msg.force.y)
    assert msg.rollouts == 32 + index and msg.success_lower == 0.5 + 0.01 * index
    back = ma.push_point_from_msg(msg)
    assert_same_push_point(point, back)
    assert not back.force.flags.writeable


def test_unverified_push_point_carries_the_unverified_values():
    fields = ma.push_point_from_msg(ma.push_point_to_msg(fake_push_point(1)))
    assert (fields.execution, fields.rollouts, fields.outcome, fields.source) == \
        ('hold', 0, '', 'region')
    assert np.isnan(fields.force).all()
    assert all(math.isnan(getattr(fields, name)) for name in ma.push.VERIFY_FIELDS)


def test_library_push_points_round_trip(curved_result):
    assert curved_result.push_points
    msgs = ma.push_points_to_msgs(curved_result.push_points)
    for lib, msg in zip(curved_result.push_points, msgs, strict=True):
        assert_same_push_point(lib, ma.push_point_from_msg(msg))


def test_region_round_trip():
    msg = ma.region_to_msg(FAKE_REGION, SeatingPlan())
    assert list(msg.region_status) == [SeatingPlan.REGION_IN, SeatingPlan.REGION_PARTIAL,
                                       SeatingPlan.REGION_OUT, SeatingPlan.REGION_IN,
                                       SeatingPlan.REGION_OUT]
    back = ma.region_from_msg(msg)
    assert back == tuple(ma.RegionPiece(p.segment, p.tau0, p.tau1, p.status)
                         for p in FAKE_REGION.pieces)
    assert ma.region_from_msg(ma.region_to_msg(None, PlanSeating.Response())) == ()


def test_library_region_round_trip(curved_result):
    assert curved_result.push_region is not None
    back = ma.region_from_msg(ma.region_to_msg(curved_result.push_region, SeatingPlan()))
    assert back == tuple(ma.RegionPiece(int(p.segment), float(p.tau0), float(p.tau1),
                                        str(p.status))
                         for p in curved_result.push_region.pieces)


def test_region_bad_values_are_rejected():
    bad = SimpleNamespace(pieces=[LibraryPiece(segment=0, tau0=0.0, tau1=1.0, status='up',
                                               arc_length=1.0)])
    with pytest.raises(InvalidInputError):
        ma.region_to_msg(bad, SeatingPlan())
    msg = SeatingPlan(region_segment=[0, 1], region_tau0=[0.0], region_tau1=[1.0],
                      region_status=[1])
    with pytest.raises(InvalidInputError):
        ma.region_from_msg(msg)
    msg = SeatingPlan(region_segment=[0], region_tau0=[0.0], region_tau1=[1.0],
                      region_status=[7])
    with pytest.raises(InvalidInputError) as info:
        ma.region_from_msg(msg)
    assert info.value.field == 'region_status'


# ----------------------------------------------------------------------------- plans

@pytest.mark.parametrize('cls', [SeatingPlan, PlanSeating.Response])
def test_plan_round_trip(example2_result, cls):
    result = dataclasses.replace(
        example2_result, push_region=FAKE_REGION,
        push_points=tuple(fake_push_point(i, i == 0) for i in range(3)))
    cut_short = dataclasses.replace(result, time_budget_reached=True,
                                    message='planning time budget of 1 s reached')
    for res in (example2_result, result, cut_short):
        msg = ma.plan_to_msg(res, cls())
        fields = ma.plan_from_msg(msg)
        assert fields.status == ma.RESULT_STATUS[res.status]
        assert fields.time_budget_reached == res.time_budget_reached
        assert fields.message == ('' if res.status == 'ok' and not res.time_budget_reached
                                  else res.message)
        assert_same_set(fields.seating_set, res.seating.seating_set)
        assert_same_set(fields.stable_seating_set, res.seating.stable_seating_set)
        assert np.array_equal(fields.min_effort_impulse, res.min_effort.impulse)
        assert len(fields.push_points) == len(res.push_points)
        for lib, got in zip(res.push_points, fields.push_points):
            assert_same_push_point(lib, got)
        expected = () if res.push_region is None else tuple(
            ma.RegionPiece(p.segment, p.tau0, p.tau1, p.status) for p in res.push_region.pieces)
        assert fields.region == expected


def test_plan_no_push_region_status_keeps_the_sets(example2_result):
    result = dataclasses.replace(example2_result, status='no_push_region',
                                 message='no point of the boundary seats the part')
    msg = ma.plan_to_msg(result, PlanSeating.Response())
    assert msg.status == ma.STATUS_NO_PUSH_REGION
    assert msg.message == 'no point of the boundary seats the part'
    assert_same_set(ma.impulse_set_from_msg(msg.seating_set), result.seating.seating_set)


def test_plan_no_robust_push_status_keeps_the_push_points(example2_result):
    points = tuple(verified_push_point(i) for i in range(3))
    result = verified(example2_result, status='no_robust_push', verified=True,
                      push_points=points, message='no push reached success_lower >= 0.5')
    msg = ma.plan_to_msg(result, SeatingPlan())
    assert msg.status == ma.STATUS_NO_ROBUST_PUSH and msg.verified
    assert ma.status_name(msg.status) == 'NO_ROBUST_PUSH'
    fields = ma.plan_from_msg(msg)
    assert fields.verified and fields.message == 'no push reached success_lower >= 0.5'
    for lib, got in zip(points, fields.push_points, strict=True):
        assert_same_push_point(lib, got)
    ma.error_to_msg(ma.STATUS_INTERNAL_ERROR, 'boom', msg)
    assert not msg.verified


@pytest.mark.parametrize('flags', [{'verified': True},
                                   {'verified': True, 'verification_cancelled': True},
                                   {'verified': False, 'verification_cancelled': True}])
def test_plan_verified_or_stopped_early_says_so_even_when_ok(example2_result, flags):
    text = 'verified 3 of 10 candidates; verification cancelled: partial result'
    result = verified(example2_result, status='ok', message=text, **flags)
    msg = ma.plan_to_msg(result, PlanSeating.Response())
    assert msg.status == ma.STATUS_OK and msg.verified == flags['verified']
    assert msg.message == text
    plain = verified(example2_result, status='ok')
    assert ma.plan_to_msg(plain, SeatingPlan()).message == ''
    assert not ma.plan_to_msg(plain, SeatingPlan()).verified


def test_plan_unknown_status_is_refused(example2_result):
    with pytest.raises(InvalidInputError):
        ma.plan_to_msg(dataclasses.replace(example2_result, status='maybe'), SeatingPlan())


def test_error_to_msg_resets_every_result_field(example2_result):
    msg = ma.plan_to_msg(dataclasses.replace(
        example2_result, push_region=FAKE_REGION, push_points=(fake_push_point(1),)),
        PlanSeating.Response())
    msg.time_budget_reached = True
    ma.error_to_msg(ma.STATUS_INVALID_INPUT, 'part_pose.position: must be finite', msg)
    fields = ma.plan_from_msg(msg)
    assert fields.status == ma.STATUS_INVALID_INPUT
    assert not fields.time_budget_reached
    assert fields.message == 'part_pose.position: must be finite'
    assert fields.seating_set.empty and fields.stable_seating_set.empty
    assert np.all(np.isnan(fields.min_effort_impulse))
    assert fields.push_points == () and fields.region == ()


@pytest.mark.parametrize('exc, status', [
    (InvalidInputError('x', field='f'), ma.STATUS_INVALID_INPUT),
    (ScenarioError('x'), ma.STATUS_INVALID_INPUT),
    (GeometryError('x'), ma.STATUS_INVALID_INPUT),
    (DegenerateFixtureError('x'), ma.STATUS_DEGENERATE_FIXTURE),
    (NoPushRegionError('x'), ma.STATUS_NO_PUSH_REGION),
    (SolverError('x'), ma.STATUS_INTERNAL_ERROR),
    (SeatingPlannerError('x'), ma.STATUS_INTERNAL_ERROR),
    (RuntimeError('x'), ma.STATUS_INTERNAL_ERROR),
    (ValueError('x'), ma.STATUS_INTERNAL_ERROR),
])
def test_status_for_error(exc, status):
    assert ma.status_for_error(exc) == status


def test_error_message_names_the_field():
    assert ma.error_message(InvalidInputError('must be finite', field='a.b')) == \
        'a.b: must be finite'
    assert ma.error_message(RuntimeError('boom')) == 'RuntimeError: boom'
    assert ma.status_name(ma.STATUS_STALE_INPUT) == 'STALE_INPUT'
    assert ma.status_name(77) == 'UNKNOWN(77)'


# ---------------------------------------------------------------------------- markers

def test_markers_without_region(example2_result):
    result = dataclasses.replace(example2_result, push_region=None, push_points=())
    markers = ma.plan_markers(result, 'fixture').markers
    assert markers[0].action == Marker.DELETEALL
    by_ns = {}
    for m in markers[1:]:
        by_ns.setdefault(m.ns, []).append(m)
        assert m.header.frame_id == 'fixture'
    outline = by_ns['boundary'][0]
    assert outline.type == Marker.LINE_STRIP
    assert len(outline.points) == 5 and outline.points[0] == outline.points[-1]
    assert len(by_ns['fixels']) == 1 + len(FIXELS)
    assert 'push_points' not in by_ns
    assert by_ns['status'][0].text == 'OK'


def test_markers_with_region_and_push_points(example2_result):
    result = dataclasses.replace(example2_result, push_region=FAKE_REGION,
                                 push_points=tuple(fake_push_point(i) for i in range(4)))
    markers = ma.plan_markers(result, 'fixture').markers
    outline = [m for m in markers if m.ns == 'boundary'][0]
    assert outline.type == Marker.LINE_LIST
    assert len(outline.points) == len(outline.colors) == 2 * len(FAKE_REGION.pieces)
    arrows = [m for m in markers if m.ns == 'push_points']
    assert [m.id for m in arrows] == [0, 1, 2, 3]
    head = arrows[0].points[1]
    assert (head.x, head.y) == (0.0, -1.0)


def test_markers_after_an_error():
    markers = ma.plan_markers(None, 'fixture', status=ma.STATUS_INVALID_INPUT,
                              message='fixels: no fixels given').markers
    assert [m.action for m in markers] == [Marker.DELETEALL, Marker.ADD]
    assert markers[1].text == 'INVALID_INPUT: fixels: no fixels given'


# --------------------------------------------------------------------------- progress

def test_progress_to_feedback():
    from seating_planner.execution.verification import VerifyProgress
    none_yet = ma.progress_to_feedback(VerifyProgress(candidates_checked=0, candidates_total=20,
                                                      rollouts_done=6, rollouts_total=380,
                                                      best=None))
    assert (none_yet.candidates_checked, none_yet.candidates_total, none_yet.rollouts_done,
            none_yet.rollouts_total, none_yet.has_best) == (0, 20, 6, 380, False)
    best = verified_push_point(2)
    msg = ma.progress_to_feedback(VerifyProgress(3, 20, 120, 380, best))
    assert msg.has_best and (msg.candidates_checked, msg.rollouts_done) == (3, 120)
    assert_same_push_point(best, ma.push_point_from_msg(msg.best))
