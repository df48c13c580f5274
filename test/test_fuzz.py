"""
Hostile input, fuzzed (hypothesis, derandomized): the live node and the library's entry points.

Live node, in-process (node and client on one executor, a private context per
test, this module's own ROS domain on localhost, each test's node in its own
namespace so that no test talks to another's node):

* ``PlanSeating`` requests with NaN, +-inf, zero, tiny and huge (1e300) values
  in every float, non-unit and zero normals and quaternions, duplicate and
  coincident fixels, 0 to 1000 fixels.  :func:`expected_field` states which
  field the node must refuse first (STATUS_INVALID_INPUT, the message starts
  with that field); every other case must get exactly the library's answer
  (status, message and plan).  After every refused case the next valid call
  is checked against the library.  A DEGENERATE_FIXTURE answer counts only
  where the independent criterion of test/independent.py (singular values of
  W_n, rank of the seating cone's generators) agrees.
* ``part_pose`` and ``fixels`` on their topics, with empty, wrong, very long
  and non-ASCII frame ids and old, zero and future stamps, planned from the
  topics (service and ``~/plan_result``).
* parameter sets: an invalid value (wrong type, out of range, an open,
  clockwise, self-intersecting or degenerate boundary, too many segments...)
  is refused with a reason and the old value stays in force; a valid one is
  applied and the next plan equals the library's.

Library entry points (``scenario_from_dict`` with ``Planner.plan``, and the
CLI's ``main``) under mutated scenario dicts: only ``SeatingPlannerError``
subclasses (the CLI: exit 0 or 2), never another exception, a NaN in a
result, or a call longer than :data:`HANG_GUARD` (a hang guard, not a
performance target); a degenerate fixture only where the independent
criterion agrees.

``tools/fuzz.py`` (``make fuzz``) runs the same strategies for longer.
"""

from collections import Counter
from contextlib import redirect_stderr, redirect_stdout
import copy
import io
import json
import math
from pathlib import Path
import re
import tempfile
import threading
import time
from typing import NamedTuple, Optional, Tuple

from builtin_interfaces.msg import Time as TimeMsg
from geometry_msgs.msg import Point, PoseStamped, Vector3
from hypothesis import example, given, HealthCheck, settings
from hypothesis import strategies as st
import independent as ind
import msg_adapters as ma
import numpy as np
import pytest
import rclpy
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile
from rclpy.time import Duration
import ros_helpers as rh
from seating_planner import cli
from seating_planner.dynamics.model import UNIT_TOLERANCE
from seating_planner.errors import DegenerateFixtureError, SeatingPlannerError, SolverError
from seating_planner.planner import Planner
from seating_planner.ros.node import SeatingPlannerNode
from seating_planner.ros.params import DEFAULTS, MIN_RESOLUTION, PARAMETERS
from seating_planner.scenario import MAX_FRICTION, MAX_MAGNITUDE, scenario_from_dict
from seating_planner_interfaces.msg import Fixel as FixelMsg
from seating_planner_interfaces.msg import FixelArray
from seating_planner_interfaces.srv import PlanSeating
import yaml

pytestmark = pytest.mark.ros  # needs rclpy and the interfaces (conftest.py)

DOMAIN = rh.isolate_domain()

#: Generated examples per test (the live-node requests together are well over 2,000).
REQUEST_EXAMPLES = 2000
TOPIC_EXAMPLES = 300
PARAMETER_EXAMPLES = 200
LIBRARY_EXAMPLES = 1500
CLI_EXAMPLES = 300

#: Longest accepted library call [s]: only a hang guard (plans take milliseconds; the
#: planning time budget of a scenario is 2 s by default).
HANG_GUARD = 5.0

#: Longest wait for one service answer [s] (the node's planning time budget is 1 s).
CALL_DEADLINE = 15.0

#: The node's parameters in these tests (poses on topics are stale after 1000 s).
MAX_INPUT_AGE = 1000.0

#: Agreement of the node's warm-started least-effort impulse with a fresh planner's [N s].
EFFORT_TOLERANCE = 1e-5

FUZZ_SETTINGS = dict(derandomize=True, deadline=None, database=None, print_blob=True,
                     suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                            HealthCheck.large_base_example])

#: Floats that break things: non-finite, signed zero, tiny, huge, just past the limits.
SPECIAL_FLOATS = (math.nan, math.inf, -math.inf, 0.0, -0.0, 1e300, -1e300, 1e-300, 5e-324,
                  MAX_MAGNITUDE, -MAX_MAGNITUDE, MAX_MAGNITUDE * (1 + 1e-9), 1e7, 2.0, -1.0,
                  MAX_FRICTION, MAX_FRICTION * 1.001)
hostile_floats = st.one_of(st.sampled_from(SPECIAL_FLOATS),
                           st.floats(allow_nan=True, allow_infinity=True),
                           st.floats(-3.0, 3.0))

#: Frame ids: right, empty, wrong, very long, non-ASCII, almost right.
FRAME_IDS = ('fixture', '', 'world', 'f' * 10_000, 'fixtüre', 'fixture ', '/fixture')


# ------------------------------------------------------------------------------ inputs

#: A pose as (x, y, z, qx, qy, qz, qw) and a fixel as (px, py, pz, nx, ny, nz, friction).
Pose7 = Tuple[float, float, float, float, float, float, float]
Fixel7 = Tuple[float, float, float, float, float, float, float]


def pose7(x: float, y: float, theta: float) -> Pose7:
    """Return the 7 numbers of a planar pose message."""
    return (x, y, 0.0, 0.0, 0.0, math.sin(0.5 * theta), math.cos(0.5 * theta))


BASE_POSE = pose7(*rh.example2_pose())
BASE_FIXELS: Tuple[Fixel7, ...] = tuple(
    (f.position.x, f.position.y, f.position.z, f.normal.x, f.normal.y, f.normal.z, f.friction)
    for f in rh.example2_fixels())


def pose_msg(p: Pose7, msg=None):
    """Return (or fill) a ``geometry_msgs/Pose`` with the numbers of ``p``."""
    msg = ma.pose_to_msg((0.0, 0.0, 0.0)) if msg is None else msg
    (msg.position.x, msg.position.y, msg.position.z, msg.orientation.x, msg.orientation.y,
     msg.orientation.z, msg.orientation.w) = p
    return msg


def fixel_msgs(fixels):
    """Return ``Fixel`` messages for 7-number fixels."""
    return [FixelMsg(position=Point(x=f[0], y=f[1], z=f[2]),
                     normal=Vector3(x=f[3], y=f[4], z=f[5]), friction=f[6]) for f in fixels]


class RequestCase(NamedTuple):
    """One generated ``PlanSeating`` request."""

    pose: Pose7
    fixels: Tuple[Fixel7, ...]
    max_push_points: int
    use_request_inputs: bool = True

    def request(self) -> PlanSeating.Request:
        """Return the request message."""
        request = PlanSeating.Request(use_request_inputs=self.use_request_inputs,
                                      max_push_points=self.max_push_points,
                                      fixels=fixel_msgs(self.fixels))
        pose_msg(self.pose, request.part_pose)
        return request

    def __repr__(self) -> str:
        """Keep failure reports short for 1000 fixels."""
        fixels = self.fixels if len(self.fixels) <= 8 else \
            f'{self.fixels[:4]} ... ({len(self.fixels)} fixels) ... {self.fixels[-2:]}'
        return (f'RequestCase(pose={self.pose}, fixels={fixels}, max_push_points='
                f'{self.max_push_points}, use_request_inputs={self.use_request_inputs})')


#: Quaternion scale factors just inside and just outside the accepted squared norm.
QUATERNION_EDGE_SCALES = tuple(math.sqrt(1.0 + sign * k * ma.QUATERNION_TOLERANCE)
                               for sign in (-1.0, 1.0) for k in (0.99, 1.01))


@st.composite
def poses(draw) -> Pose7:
    """Return the Example 2 pose moved a little, with 0 to 2 numbers made hostile."""
    x, y, theta = rh.example2_pose()
    p = list(pose7(x + draw(st.floats(-0.05, 0.05)), y + draw(st.floats(-0.05, 0.05)),
                   theta + draw(st.floats(-0.1, 0.1))))
    special = draw(st.sampled_from(['none'] * 7 + ['zero_quaternion', 'scaled', 'tilted',
                                                   'replaced', 'replaced']))
    if special == 'zero_quaternion':
        p[3:] = [0.0, 0.0, 0.0, 0.0]
    elif special == 'scaled':
        factor = draw(st.sampled_from([0.0, 0.5, 1 + 1e-7, 1 + 1e-5, 2.0, 1e300, -1.0,
                                       *QUATERNION_EDGE_SCALES]))
        p[3:] = [factor * q for q in p[3:]]
    elif special == 'tilted':  # rotated about the x axis as well
        angle = draw(st.sampled_from([1e-4, 2e-3, 0.1, math.pi]))
        p[3] = math.sin(0.5 * angle)
        p[6] = math.cos(0.5 * angle)
        norm = math.sqrt(sum(q * q for q in p[3:]))
        p[3:] = [q / norm for q in p[3:]]
    elif special == 'replaced':
        for _ in range(draw(st.integers(1, 2))):
            p[draw(st.integers(0, 6))] = draw(hostile_floats)
    return tuple(p)


@st.composite
def fixel_lists(draw) -> Tuple[Fixel7, ...]:
    """
    Return Example 2's fixels varied: friction, normal, position, order, count, hostile numbers.

    Shapes: the three fixels (perturbed or not), permuted, with a duplicate or a coincident
    one, 0 to 2 of them, or 4 to 1000 (copies, possibly one hostile).
    """
    fixels = [list(f) for f in BASE_FIXELS]
    for f in fixels:
        f[6] = draw(st.sampled_from([0.1, 0.1, math.nan, 0.0, 0.5, 2.0, 100.0, MAX_FRICTION]))
        if draw(st.booleans()):
            angle = math.atan2(f[4], f[3]) + draw(st.floats(-0.2, 0.2))
            f[3], f[4] = math.cos(angle), math.sin(angle)
        if draw(st.booleans()):  # along the tangent, or back along the normal
            t, b = draw(st.floats(-0.3, 0.3)), draw(st.floats(0.0, 0.2))
            f[0] += -f[4] * t - f[3] * b
            f[1] += f[3] * t - f[4] * b
    shape = draw(st.sampled_from(['three'] * 7 + ['permuted', 'duplicate', 'coincident',
                                                  'few', 'many']))
    if shape == 'permuted':
        fixels = draw(st.permutations(fixels))
    elif shape == 'duplicate':
        i, j = draw(st.integers(0, 2)), draw(st.integers(0, 2))
        fixels[j] = list(fixels[i])
    elif shape == 'coincident':  # same position, another normal
        i, j = draw(st.integers(0, 2)), draw(st.integers(0, 2))
        fixels[j][:3] = fixels[i][:3]
    elif shape == 'few':
        fixels = fixels[:draw(st.integers(0, 2))]
    elif shape == 'many':
        count = draw(st.one_of(st.sampled_from([4, 5, 1000]), st.integers(4, 1000)))
        fixels = [list(fixels[k % 3]) for k in range(count)]
    for _ in range(draw(st.sampled_from([0] * 5 + [1, 1, 2]))):
        if fixels:
            fixels[draw(st.integers(0, len(fixels) - 1))][draw(st.integers(0, 6))] = \
                draw(hostile_floats)
    return tuple(tuple(f) for f in fixels)


@st.composite
def request_cases(draw) -> RequestCase:
    """Return a generated request (3 % ask for the topics' inputs, which this node lacks)."""
    return RequestCase(
        pose=draw(poses()), fixels=draw(fixel_lists()),
        max_push_points=draw(st.one_of(st.sampled_from([0, 0, 0, 1, 3, 2 ** 32 - 1]),
                                       st.integers(0, 2 ** 32 - 1))),
        use_request_inputs=draw(st.sampled_from([True] * 32 + [False])))


# ------------------------------------------------------------------------------ oracle

def _finite(*values) -> bool:
    return all(math.isfinite(v) for v in values)


def pose_field(p: Pose7) -> Optional[str]:
    """Return the field the node must refuse in a request pose, or None (the spec, restated)."""
    x, y, z, qx, qy, qz, qw = p
    if not _finite(x, y, z):
        return 'part_pose.position'
    if not _finite(qx, qy, qz, qw):
        return 'part_pose.orientation'
    squared = qx * qx + qy * qy + qz * qz + qw * qw
    if abs(squared - 1.0) > ma.QUATERNION_TOLERANCE:  # tf2: squared norm within 1e-2 of 1
        return 'part_pose.orientation'
    norm = math.sqrt(squared)
    if 2.0 * math.asin(min(1.0, math.hypot(qx / norm, qy / norm))) > ma.PLANAR_TOLERANCE:
        return 'part_pose.orientation'
    if max(abs(x), abs(y)) > MAX_MAGNITUDE:
        return 'part_pose.position'
    return None


def _friction(f: Fixel7) -> float:
    return DEFAULTS['default_fixel_friction'] if math.isnan(f[6]) else f[6]


def fixel_field(i: int, f: Fixel7) -> Optional[str]:
    """Return the field of fixel ``i`` the node must refuse on conversion, or None."""
    px, py, pz, nx, ny, nz, _ = f
    if not math.isfinite(pz):
        return f'fixels[{i}].position'
    if not math.isfinite(nz) or abs(nz) > UNIT_TOLERANCE:
        return f'fixels[{i}].normal'
    if not _finite(px, py):
        return f'fixels[{i}].position'
    if not _finite(nx, ny) or abs(math.hypot(nx, ny) - 1.0) > UNIT_TOLERANCE:
        return f'fixels[{i}].normal'
    if not math.isfinite(_friction(f)) or _friction(f) < 0.0:
        return f'fixels[{i}].friction'
    return None


def expected_field(pose: Pose7, fixels) -> Optional[str]:
    """
    Return the first field the node must refuse (STATUS_INVALID_INPUT), or None.

    Order: the pose, each fixel's conversion, the fixel count (3 for a body), then each
    fixel's magnitudes (position within +-MAX_MAGNITUDE, friction at most MAX_FRICTION).
    None: the library decides (geometry, degenerate fixture, or a plan).
    """
    field = pose_field(pose)
    if field:
        return field
    for i, f in enumerate(fixels):
        field = fixel_field(i, f)
        if field:
            return field
    if len(fixels) != 3:
        return 'fixels'
    for i, f in enumerate(fixels):
        if max(abs(f[0]), abs(f[1])) > MAX_MAGNITUDE:
            return f'fixels[{i}].position'
        if _friction(f) > MAX_FRICTION:
            return f'fixels[{i}].friction'
    return None


def _same(a: float, b: float) -> bool:
    return (math.isnan(a) and math.isnan(b)) or math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-12)


_NUMBER = re.compile(r'[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?')


def messages_match(got: str, expected: str) -> bool:
    """
    Return whether two plan messages are equal up to the last digit of their numbers.

    The text must be the same; numbers may differ by one unit in the last printed
    digit (relative 2e-3 covers the 4 significant digits of ``%.4g``).  The node's
    least-effort solver is warm-started and the reference's is fresh: on badly
    conditioned fixtures (friction 100) the costs differ by about 1e-5 relative,
    enough to change the printed 0.08819 into 0.0882.
    """
    if _NUMBER.split(got) != _NUMBER.split(expected):
        return False
    return all(math.isclose(float(a), float(b), rel_tol=2e-3, abs_tol=1e-12)
               for a, b in zip(_NUMBER.findall(got), _NUMBER.findall(expected)))


def assert_same_answer(msg, outcome) -> None:
    """Assert a node answer equals a library outcome ``(status, PlanResult or None, message)``."""
    status, lib, message = outcome
    got = ma.plan_from_msg(msg)
    # A plan cut short by its wall-clock time budget on either side (the machine stalled or
    # starved the process of CPU for about a second; seen once in a 100,000-request fuzz
    # run next to other test runs) differs in its region and pushes only: the impulse sets
    # and the least-effort impulse are complete before the region starts.
    partial = got.time_budget_reached or (lib is not None and lib.time_budget_reached)
    if partial:
        plans = (ma.STATUS_OK, ma.STATUS_NO_PUSH_REGION)
        assert got.status in plans and status in plans, got.message
        assert not got.time_budget_reached or 'planning time budget' in got.message
    else:
        assert got.status == status, \
            f'{ma.status_name(got.status)} {got.message!r} != {ma.status_name(status)} ' \
            f'{message!r}'
        # the node names the fixels when the library's degenerate-fixture error names no field
        named = status == ma.STATUS_DEGENERATE_FIXTURE and got.message == f'fixels: {message}'
        assert messages_match(got.message, message) or named, (got.message, message)
    if lib is None:
        assert got.seating_set.empty and not got.push_points and not got.region
        return
    for mine, theirs in ((got.seating_set, lib.seating.seating_set),
                         (got.stable_seating_set, lib.seating.stable_seating_set)):
        assert mine.empty == theirs.empty
        for name in ('A', 'b', 'vertices', 'generators'):
            np.testing.assert_allclose(getattr(mine, name), getattr(theirs, name),
                                       rtol=0, atol=1e-12, err_msg=name)
    # the node's least-effort solver is warm-started, the reference's is fresh: on fuzzed
    # (badly conditioned) inputs they agree to about 1e-6, on Example 2 to 1e-10
    np.testing.assert_allclose(got.min_effort_impulse, lib.min_effort.impulse, rtol=1e-5,
                               atol=EFFORT_TOLERANCE)
    assert np.all(np.isfinite(got.min_effort_impulse))
    if partial:
        return
    assert len(got.push_points) == len(lib.push_points)
    for mine, theirs in zip(got.push_points, lib.push_points):
        np.testing.assert_allclose(mine.position, theirs.position, rtol=0, atol=1e-12)
        np.testing.assert_allclose(mine.direction, theirs.direction, rtol=0, atol=1e-12)
        assert mine.segment == theirs.segment
        for name in ma.push.SCALAR_FIELDS:
            assert _same(getattr(mine, name), getattr(theirs, name)), name
    pieces = () if lib.push_region is None else tuple(lib.push_region.pieces)
    assert [(p.segment, p.tau0, p.tau1, p.status) for p in got.region] == \
        [(int(p.segment), float(p.tau0), float(p.tau1), str(p.status)) for p in pieces]


def assert_refused(msg, status: int, field: str) -> None:
    """Assert an error answer: ``status``, a message starting with ``field``, no result."""
    assert msg.status == status, \
        f'{ma.status_name(msg.status)} {msg.message!r}, expected {ma.status_name(status)} ' \
        f'naming {field!r}'
    assert msg.message.startswith(f'{field}:'), (field, msg.message[:300])
    assert msg.seating_set.empty and len(msg.push_points) == 0


def independent_verdict(problem) -> Optional[str]:
    """
    Return test/independent.py's verdict on ``problem``: None when it calls the fixture regular.

    The criterion shares no code with the library: the singular values of W_n
    (now and seated) and of the seating cone's generators, built from the
    problem's contact points, normals, gaps and frictions.
    """
    part = problem.part
    contacts = problem.contacts
    return ind.build([c.point for c in contacts], [c.normal for c in contacts],
                     [c.gap for c in contacts], [c.friction for c in contacts], part.mass,
                     part.inertia if part.kind == 'body' else None, part.velocity,
                     problem.time_step, seated_points=[c.seated_point for c in contacts]).verdict


def assert_degenerate_confirmed(problem, exc, counts: Optional[Counter]) -> None:
    """Assert that the independent criterion agrees with a DEGENERATE_FIXTURE answer; count it."""
    verdict = independent_verdict(problem)
    assert verdict is not None, \
        f'DEGENERATE_FIXTURE for a fixture test/independent.py calls regular: {exc}'
    if counts is not None:
        counts['degenerate_confirmed' if verdict.startswith('degenerate')
               else 'degenerate_too_close_to_call'] += 1


def library_answer(pose: Pose7, fixels, max_push_points: int = 0,
                   counts: Optional[Counter] = None, **parameters):
    """
    Return the library's outcome ``(status, PlanResult or None, message)`` for an input.

    A solver failure gives status None (see :func:`check_answer`); any exception other
    than a ``SeatingPlannerError`` is a library bug and propagates.  A degenerate-fixture
    answer counts only where the independent criterion agrees
    (:func:`assert_degenerate_confirmed`; counted in ``counts``).
    """
    try:
        result = rh.library_plan(pose_msg(pose), fixel_msgs(fixels), max_push_points,
                                 **parameters)
    except SolverError as exc:
        return None, None, str(exc)
    except SeatingPlannerError as exc:
        if isinstance(exc, DegenerateFixtureError):
            problem = rh.library_problem(pose_msg(pose), fixel_msgs(fixels), **parameters)[0]
            assert_degenerate_confirmed(problem, exc, counts)
        return ma.status_for_error(exc), None, ma.error_message(exc)
    return ma.RESULT_STATUS[result.status], result, '' if result.status == 'ok' else \
        result.message


def check_answer(pose: Pose7, fixels, max_push_points: int, msg, counts: Counter) -> bool:
    """
    Check a node answer for request-like inputs; return whether it was not a plan.

    Refusals must name :func:`expected_field`; other inputs must get the library's
    answer.  Where a fresh planner's least-effort solver fails on a valid input (OSQP
    and then its exact NNLS fallback; before the fallback, OSQP alone failed on about
    1 % of fixtures with frictions of 10 and more, none since), the warm-started node may
    fail the same way (STATUS_INTERNAL_ERROR) or succeed: both are accepted and counted.
    """
    field = expected_field(pose, fixels)
    if field is not None:
        assert_refused(msg, ma.STATUS_INVALID_INPUT, field)
        return True
    return compare_with_library(msg, library_answer(pose, fixels, max_push_points, counts),
                                counts)


def compare_with_library(msg, outcome, counts: Counter) -> bool:
    """Check a node answer against :func:`library_answer`; return whether it is not a plan."""
    if outcome[0] is None:
        counts['library_solver_failures'] += 1
        assert msg.status in (ma.STATUS_INTERNAL_ERROR, ma.STATUS_OK, ma.STATUS_NO_PUSH_REGION)
        assert msg.status != ma.STATUS_INTERNAL_ERROR or msg.message.startswith('OSQP'), \
            msg.message
        return True
    assert_same_answer(msg, outcome)
    if outcome[0] not in (ma.STATUS_OK, ma.STATUS_NO_PUSH_REGION):  # errors name a field
        assert ': ' in msg.message and ' ' not in msg.message.split(': ')[0], msg.message
        return True
    return False


# --------------------------------------------------------------------------- live node

class Live:
    """A node under test in namespace ``ns``, a client node with the service and publishers."""

    def __init__(self, executor, node, client, ns: str):
        self.executor, self.node, self.client, self.ns = executor, node, client, ns
        self.plan_client = client.create_client(PlanSeating, f'{ns}/seating_planner/plan')
        self.pose_pub = client.create_publisher(PoseStamped, 'part_pose', QoSProfile(depth=1))
        self.fixels_pub = client.create_publisher(FixelArray, 'fixels', rh.LATCHED_QOS)
        self.counts = Counter()
        self._reference = None
        rh.wait_for_service(executor, self.plan_client)
        rh.spin_until(executor, lambda: (self.pose_pub.get_subscription_count() >= 1
                                         and self.fixels_pub.get_subscription_count() >= 1),
                      what='the topics to match the node')

    def call(self, request) -> PlanSeating.Response:
        self.counts['calls'] += 1
        return rh.call(self.executor, self.plan_client, request, CALL_DEADLINE)

    def check_valid_call(self) -> None:
        """Call with the Example 2 request: the answer must equal the library's."""
        if self._reference is None:
            self._reference = library_answer(BASE_POSE, BASE_FIXELS)
            assert self._reference[0] in (ma.STATUS_OK, ma.STATUS_NO_PUSH_REGION)
        self.counts['valid_checks'] += 1
        assert_same_answer(self.call(RequestCase(BASE_POSE, BASE_FIXELS, 0).request()),
                           self._reference)

    def now(self, offset: float = 0.0) -> TimeMsg:
        return (self.client.get_clock().now() + Duration(seconds=offset)).to_msg()


def live_node(ns: str, **parameters):
    """Yield a :class:`Live` (a generator for a module fixture; node parameters as keywords)."""
    parameters.setdefault('max_input_age', MAX_INPUT_AGE)
    with rh.ros_context(DOMAIN) as ctx:
        node = SeatingPlannerNode(context=ctx, namespace=ns, start_parameter_services=False,
                                  parameter_overrides=rh.node_overrides(**parameters))
        client = rclpy.create_node('fuzz_client', namespace=ns, context=ctx,
                                   start_parameter_services=False)
        with rh.executor_with(ctx, node, client) as executor:
            yield Live(executor, node, client, ns)


@pytest.fixture(scope='module')
def request_live():
    """Return a live node for the request fuzz (no topic input ever)."""
    yield from live_node('/fuzz_requests')


@pytest.fixture(scope='module')
def topic_live():
    """Return a live node for the topic fuzz."""
    yield from live_node('/fuzz_topics')


@pytest.fixture(scope='module')
def parameter_live():
    """Return a live node for the parameter fuzz."""
    yield from live_node('/fuzz_parameters')


def test_the_oracle_refuses_what_the_library_refuses():
    """The oracle is the node's spec restated: it must agree with the library on samples."""
    assert expected_field(BASE_POSE, BASE_FIXELS) is None
    bad = list(BASE_FIXELS[1])
    bad[4] = 1.01
    assert expected_field(BASE_POSE, (BASE_FIXELS[0], tuple(bad), BASE_FIXELS[2])) == \
        'fixels[1].normal'
    assert expected_field(BASE_POSE[:3] + (0.0, 0.0, 0.0, 0.0), BASE_FIXELS) == \
        'part_pose.orientation'
    assert expected_field(BASE_POSE, BASE_FIXELS[:2]) == 'fixels'
    huge = (1e300,) + BASE_FIXELS[0][1:]
    assert expected_field(BASE_POSE, (huge,) + BASE_FIXELS[1:]) == 'fixels[0].position'


def check_request_case(live: Live, case: RequestCase, seen: Counter) -> None:
    """Send one generated request to a node without topic inputs and check the answer."""
    response = live.call(case.request())
    seen['requests'] += 1
    seen[ma.status_name(response.status)] += 1
    if not case.use_request_inputs:
        assert response.status == ma.STATUS_NO_INPUT, response.message
        assert '/part_pose' in response.message and '/fixels' in response.message
        return
    if check_answer(case.pose, case.fixels, case.max_push_points, response, seen):
        live.check_valid_call()  # the next valid call is still right


def explicit_examples(cases):
    """Decorate a ``@given(case=...)`` test with ``@example(case=c)`` for each of ``cases``."""
    def decorate(test):
        for case in reversed(cases):
            test = example(case=case)(test)
        return test
    return decorate


#: Outcomes every fuzz run must reach at least this many times.  The explicit examples
#: below guarantee it: hypothesis (6.131 and newer) mixes constants found in the source
#: of the local modules under test into its draws, so the generated mix of outcomes
#: shifts whenever the library's source changes (2000 requests gave 23, 17 and 6
#: degenerate fixtures for three trees whose plans are bit-for-bit equal).
COVERAGE_EACH = 3

_B = BASE_FIXELS
#: Explicit requests: three of each rare outcome (degenerate fixture: a fixel doubled;
#: no inputs: the topics asked for), and the plain and an invalid request.
REQUEST_COVERAGE = (
    [RequestCase(BASE_POSE, fixels, 0) for fixels in
     ((_B[0], _B[0], _B[2]), (_B[0], _B[1], _B[1]), (_B[0], _B[1], _B[0]))]
    + [RequestCase(BASE_POSE, _B, points, use_request_inputs=False) for points in (0, 1, 3)]
    + [RequestCase(BASE_POSE, _B, points) for points in (0, 1, 3)]
    + [RequestCase(BASE_POSE, _B[:k], 0) for k in (0, 1, 2)])


@pytest.mark.slow
def test_fuzzed_requests_get_the_right_status_and_field(request_live):
    live = request_live
    seen = Counter()

    @settings(max_examples=REQUEST_EXAMPLES, **FUZZ_SETTINGS)
    @given(case=request_cases())
    @explicit_examples(REQUEST_COVERAGE)
    def run(case: RequestCase):
        check_request_case(live, case, seen)

    run()
    print(f'request fuzz: {dict(seen)}, {live.counts["valid_checks"]} valid calls checked')
    assert seen['requests'] >= REQUEST_EXAMPLES
    # every outcome a request can have is reached (at least by the explicit examples:
    # the generated mix varies with the library's source, see REQUEST_COVERAGE)
    for name in ('OK', 'INVALID_INPUT', 'DEGENERATE_FIXTURE', 'NO_INPUT'):
        assert seen[name] >= COVERAGE_EACH, (name, dict(seen))
    # only where a fresh planner's solver fails as well (see check_answer)
    assert seen['INTERNAL_ERROR'] <= seen['library_solver_failures'], dict(seen)
    # every degenerate answer was checked against the independent criterion
    assert seen['degenerate_confirmed'] + seen['degenerate_too_close_to_call'] == \
        seen['DEGENERATE_FIXTURE'], dict(seen)


class TopicCase(NamedTuple):
    """Generated topic inputs: a pose (frame, stamp kind) and a fixture (frame)."""

    pose: Pose7
    pose_frame: str
    stamp: str
    fixels: Tuple[Fixel7, ...]
    fixels_frame: str
    max_push_points: int

    def __repr__(self) -> str:
        """Keep failure reports short."""
        return (f'TopicCase(pose={self.pose}, pose_frame={self.pose_frame[:20]!r} '
                f'({len(self.pose_frame)} chars), stamp={self.stamp!r}, '
                f'fixels={RequestCase(self.pose, self.fixels, 0)!r}, '
                f'fixels_frame={self.fixels_frame[:20]!r} ({len(self.fixels_frame)} chars), '
                f'max_push_points={self.max_push_points})')


@st.composite
def topic_cases(draw) -> TopicCase:
    """Return topic inputs: the right frame and a fresh stamp three times in four."""
    frames = st.sampled_from(('fixture',) * 12 + FRAME_IDS)
    return TopicCase(pose=draw(poses()), pose_frame=draw(frames),
                     stamp=draw(st.sampled_from(['fresh'] * 5 + ['old', 'zero', 'future'])),
                     fixels=draw(fixel_lists()), fixels_frame=draw(frames),
                     max_push_points=draw(st.sampled_from([0, 0, 1, 4])))


def check_topic_case(live: Live, case: TopicCase, seen: Counter) -> None:
    """Publish one generated pose and fixture, plan from the topics and check both answers."""
    node = live.node
    offsets = {'fresh': 0.0, 'old': -100 * MAX_INPUT_AGE, 'future': 100 * MAX_INPUT_AGE}
    before_pose, before_fixels = node._pose, node._fixels
    fixture = FixelArray(fixels=fixel_msgs(case.fixels))
    fixture.header.frame_id = case.fixels_frame
    msg = PoseStamped()
    msg.header.frame_id = case.pose_frame
    msg.header.stamp = TimeMsg() if case.stamp == 'zero' else live.now(offsets[case.stamp])
    pose_msg(case.pose, msg.pose)
    live.fixels_pub.publish(fixture)
    live.pose_pub.publish(msg)
    rh.spin_until(live.executor, lambda: (node._pose is not before_pose
                                          and node._fixels is not before_fixels
                                          and not node._dirty),
                  what='the node to take and plan both topics')
    plan = node.last_plan
    assert plan.header.stamp == msg.header.stamp
    response = live.call(PlanSeating.Request(use_request_inputs=False,
                                             max_push_points=case.max_push_points))
    seen['requests'] += 1
    seen[ma.status_name(response.status)] += 1
    pose_topic, fixels_topic = f'{live.ns}/part_pose', f'{live.ns}/fixels'
    for topic, frame in ((pose_topic, case.pose_frame), (fixels_topic, case.fixels_frame)):
        if frame != 'fixture':
            for answer in (response, plan):
                assert_refused(answer, ma.STATUS_INVALID_INPUT, topic)
                assert f'{frame!r}' in answer.message and "'fixture'" in answer.message
            return
    if case.stamp == 'old':
        for answer in (response, plan):
            assert_refused(answer, ma.STATUS_STALE_INPUT, pose_topic)
            assert f'max_input_age {MAX_INPUT_AGE:g} s' in answer.message
        return
    refused = check_answer(case.pose, case.fixels, case.max_push_points, response, seen)
    assert plan.status == response.status and plan.message == response.message
    if refused:
        live.check_valid_call()


#: Explicit topic inputs: three with a stale pose, three planned, three in a wrong frame.
TOPIC_COVERAGE = (
    [TopicCase(BASE_POSE, 'fixture', 'old', BASE_FIXELS, 'fixture', points)
     for points in (0, 1, 4)]
    + [TopicCase(BASE_POSE, 'fixture', 'fresh', BASE_FIXELS, 'fixture', points)
       for points in (0, 1, 4)]
    + [TopicCase(BASE_POSE, frame, 'fresh', BASE_FIXELS, 'fixture', 0)
       for frame in ('world', '', '/fixture')])


@pytest.mark.slow
def test_fuzzed_topics_get_the_right_status(topic_live):
    live = topic_live
    seen = Counter()

    @settings(max_examples=TOPIC_EXAMPLES, **FUZZ_SETTINGS)
    @given(case=topic_cases())
    @explicit_examples(TOPIC_COVERAGE)
    def run(case: TopicCase):
        check_topic_case(live, case, seen)

    run()
    print(f'topic fuzz: {dict(seen)}')
    assert seen['requests'] >= TOPIC_EXAMPLES
    for name in ('OK', 'INVALID_INPUT', 'STALE_INPUT'):
        assert seen[name] >= COVERAGE_EACH, (name, dict(seen))


# -------------------------------------------------------------------------- parameters

class ParameterCase(NamedTuple):
    """A parameter set: ``values`` (name, value) pairs, atomically; expected outcome."""

    values: Tuple[Tuple[str, object], ...]
    valid: bool
    reasons: Tuple[str, ...] = ()  # one of these is in the refusal's reason

    def __repr__(self) -> str:
        """Keep failure reports short for long boundaries and frame ids."""
        shown = [(n, v if len(repr(v)) < 200 else f'{repr(v)[:200]}...') for n, v in self.values]
        return f'ParameterCase({shown}, valid={self.valid}, reasons={self.reasons})'


_RANGES = {}
for _name, _default, _type, _, _extra in PARAMETERS:
    if 'floating_point_range' in _extra:
        _r = _extra['floating_point_range'][0]
        _RANGES[_name] = (_r.from_value, _r.to_value)
    if 'integer_range' in _extra:
        _r = _extra['integer_range'][0]
        _RANGES[_name] = (_r.from_value, _r.to_value)
assert _RANGES['push_region.resolution'][0] == MIN_RESOLUTION
DOUBLES = tuple(n for n, d, *_ in PARAMETERS if isinstance(d, float))
INTEGERS = tuple(n for n, d, *_ in PARAMETERS if isinstance(d, int) and not isinstance(d, bool))
BOOLS = tuple(n for n, d, *_ in PARAMETERS if isinstance(d, bool))
WRONG_TYPE = ('Wrong parameter type',)
#: Parameters that change the plan of a request, as the keywords of rh.library_outcome.
PLAN_PARAMETERS = ('part.mass', 'part.inertia', 'part.boundary.kind', 'part.boundary.points',
                   'time_step', 'default_fixel_friction', 'pusher.friction',
                   'push_region.resolution', 'push_region.max_push_points',
                   'push_region.require_stability')


@st.composite
def double_parameters(draw) -> ParameterCase:
    """Return a double parameter set to a hostile, an in-range or a wrongly typed value."""
    name = draw(st.sampled_from(DOUBLES))
    low, high = _RANGES[name]
    kind = draw(st.sampled_from(['in_range', 'in_range', 'hostile', 'hostile', 'wrong_type']))
    if kind == 'wrong_type':
        return ParameterCase(((name, draw(st.sampled_from([1, 'one', True, [1.0]]))),),
                             False, WRONG_TYPE)
    if kind == 'in_range':
        value = draw(st.floats(low, min(high, max(10.0 * max(low, 1e-3), 1.0))))
    else:
        value = draw(hostile_floats)
    valid = low <= value <= high
    if valid and name == 'part.density' and value != 0.0:
        # a density needs the outline of a drawing (part.boundary.file), which the base
        # configuration has not: the node refuses it and says why
        return ParameterCase(((name, value),), False, ('part.density: needs part.boundary.file',))
    return ParameterCase(((name, value),), valid, () if valid else (f'Parameter {name} out of '
                                                                    'range',))


@st.composite
def other_parameters(draw) -> ParameterCase:
    """Return an integer, bool or string parameter set (right and wrong values and types)."""
    kind = draw(st.sampled_from(['integer', 'bool', 'kind', 'frame']))
    if kind == 'integer':
        name = draw(st.sampled_from(INTEGERS))
        low, high = _RANGES[name]
        value = draw(st.one_of(st.integers(low - 2, low + 5), st.integers(high - 2, high + 2),
                               st.sampled_from([0, -1, 2 ** 62, 1.5, 'ten'])))
        if not isinstance(value, int):
            return ParameterCase(((name, value),), False, WRONG_TYPE)
        if name == 'part.boundary.max_segments' and low <= value < 4:  # the boundary has 4
            return ParameterCase(((name, value),), False, ('part.boundary.max_segments',))
        valid = low <= value <= high
        return ParameterCase(((name, value),), valid,
                             () if valid else (f'Parameter {name} out of range',))
    if kind == 'bool':
        name = draw(st.sampled_from(BOOLS))
        value = draw(st.sampled_from([True, False, 1, 'true']))
        valid = isinstance(value, bool)
        if name == 'push_region.check_certainty' and value is True:
            value = False  # valid but about 50 ms a push point: fuzzed in the library tests
        return ParameterCase(((name, value),), valid, () if valid else WRONG_TYPE)
    if kind == 'kind':
        value = draw(st.sampled_from(['polygon', 'bspline', 'circle', '', 'Polygon', 'k' * 5000]))
        valid = value in ('polygon', 'bspline')
        return ParameterCase((('part.boundary.kind', value),), valid,
                             () if valid else ('unknown boundary kind',))
    value = draw(st.sampled_from(FRAME_IDS))
    return ParameterCase((('fixture_frame', value),), bool(value),
                         () if value else ('non-empty',))


def _convex(draw, n: int) -> list:
    """Return a convex counter-clockwise polygon around the origin, flat."""
    angles = sorted(set(draw(st.lists(st.floats(0.0, 2 * math.pi, exclude_max=True),
                                      min_size=n, max_size=n))))
    gaps = np.diff(np.concatenate([angles, [angles[0] + 2 * math.pi]])) if angles else []
    radius = draw(st.floats(0.5, 3.0))
    if len(angles) < 3 or max(gaps) >= math.pi - 1e-3 or min(gaps) < 1e-3:
        angles = np.linspace(0.0, 2 * math.pi, max(n, 3), endpoint=False)
    pts = np.stack([radius * np.cos(angles), radius * np.sin(angles)], axis=1)
    return [float(v) for v in pts.ravel()]


@st.composite
def boundary_parameters(draw) -> ParameterCase:
    """Return a boundary: valid, or open, clockwise, self-intersecting, degenerate, too big."""
    name = 'part.boundary.points'
    kind = draw(st.sampled_from(['convex', 'rectangle', 'clockwise', 'odd', 'few', 'bowtie',
                                 'collinear', 'repeated', 'closed_explicitly', 'nonfinite',
                                 'huge', 'tiny', 'too_many', 'wrong_type', 'empty',
                                 'atomic_kind']))
    rect = [-1.0, -1.0, 1.5, -1.0, 1.5, 1.0, -1.0, 1.0]
    if kind == 'convex':
        return ParameterCase(((name, _convex(draw, draw(st.integers(3, 40)))),), True)
    if kind == 'rectangle':  # the default one, corners moved a little: still simple
        moved = [v + draw(st.floats(-0.1, 0.1)) for v in rect]
        return ParameterCase(((name, moved),), True)
    if kind == 'clockwise':
        pts = np.reshape(_convex(draw, draw(st.integers(3, 12))), (-1, 2))[::-1]
        return ParameterCase(((name, [float(v) for v in pts.ravel()]),), False, ('clockwise',))
    if kind == 'odd':
        return ParameterCase(((name, rect + [0.0]),), False, ('even number',))
    if kind == 'few':
        return ParameterCase(((name, rect[:2 * draw(st.integers(1, 2))]),), False,
                             ('at least 3 points',))
    if kind == 'bowtie':
        s = draw(st.floats(0.1, 10.0))
        return ParameterCase(((name, [0.0, 0.0, s, s, s, 0.0, 0.0, s]),), False,
                             ('intersects itself',))
    if kind == 'collinear':
        xs = sorted(set(draw(st.lists(st.floats(-2, 2), min_size=3, max_size=6))))
        if len(xs) < 3:
            xs = [0.0, 1.0, 2.0]
        return ParameterCase(((name, [v for x in xs for v in (x, 0.5 * x)]),), False,
                             ('intersects itself', 'no area', 'coincide'))
    if kind in ('repeated', 'closed_explicitly'):  # an "open" list that repeats its start
        pts = rect[:4] + rect[2:] if kind == 'repeated' else rect + rect[:2]
        return ParameterCase(((name, pts),), False, ('coincide',))
    if kind == 'nonfinite':
        pts = list(rect)
        pts[draw(st.integers(0, 7))] = draw(st.sampled_from([math.nan, math.inf, -math.inf]))
        return ParameterCase(((name, pts),), False, ('not finite',))
    if kind == 'huge':
        return ParameterCase(((name, [1e300 * v for v in rect]),), False,
                             (f'within +-{MAX_MAGNITUDE:g}',))
    if kind == 'tiny':  # refused (no area) or accepted: either way the node keeps answering
        return ParameterCase(((name, [1e-300 * v for v in rect]),), None)
    if kind == 'too_many':
        n = draw(st.sampled_from([1001, 10_000, 20_000]))
        angles = np.linspace(0.0, 2 * math.pi, n, endpoint=False)
        pts = np.stack([np.cos(angles), np.sin(angles)], axis=1)
        return ParameterCase(((name, [float(v) for v in pts.ravel()]),), False,
                             ('part.boundary.max_segments',))
    if kind == 'wrong_type':
        return ParameterCase(((name, [1, 2, 3, 4, 5, 6]),), False, WRONG_TYPE)
    if kind == 'empty':
        return ParameterCase(((name, []),), False, WRONG_TYPE)
    # a valid kind with an invalid boundary, atomically: nothing is applied
    return ParameterCase((('part.boundary.kind', 'bspline'), (name, rect[:6])), False,
                         ('at least 4 points',))


def parameter_cases():
    """Return the strategy of all generated parameter sets."""
    return st.one_of(double_parameters(), other_parameters(), boundary_parameters())


def _values_equal(a, b) -> bool:
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    if hasattr(a, '__len__') and not isinstance(a, str):
        return list(a) == list(b)
    return a == b


def check_parameter_case(live: Live, case: ParameterCase, seen: Counter) -> None:
    """Set one generated parameter set; check refusal (old values) or application."""
    node = live.node
    names = [name for name, _ in case.values]
    before = {name: node.get_parameter(name).value for name in names}
    config = node.config
    result = node.set_parameters_atomically(
        [Parameter(name, value=value) for name, value in case.values])
    try:
        _check_parameter_result(live, case, seen, result, names, before, config)
    finally:  # back to the defaults for the next example, even after a failed check
        if result.successful:
            restore = node.set_parameters_atomically(
                [Parameter(name, value=before[name]) for name in names])
            assert restore.successful, restore.reason
    live.check_valid_call()


def _check_parameter_result(live: Live, case: ParameterCase, seen: Counter, result, names,
                            before, config) -> None:
    node = live.node
    seen['sets'] += 1
    if case.valid is not None:
        assert result.successful == case.valid, result.reason
    if not result.successful:
        seen['refused'] += 1
        assert result.reason
        if case.reasons:
            assert any(r in result.reason for r in case.reasons), result.reason
        for name in names:  # the old value stays in force
            assert _values_equal(node.get_parameter(name).value, before[name]), name
        assert node.config is config
        return
    seen['applied'] += 1
    for name, value in case.values:
        assert _values_equal(node.get_parameter(name).value, value), name
    assert node.config is not config
    response = live.call(RequestCase(BASE_POSE, BASE_FIXELS, 0).request())
    changed = {name.replace('.', '__'): value for name, value in case.values
               if name in PLAN_PARAMETERS}
    budget = dict(case.values).get('push_region.time_budget', 1.0)
    if budget < 0.1:  # may run out on Example 2: a partial plan that says so
        assert response.status in (ma.STATUS_OK, ma.STATUS_NO_PUSH_REGION)
        assert response.message == '' or 'time budget' in response.message
        seen['budget_runs'] += 1
    else:
        compare_with_library(response, library_answer(BASE_POSE, BASE_FIXELS, counts=seen,
                                                      **changed), seen)


def test_fuzzed_parameters_are_refused_with_a_reason_or_applied(parameter_live):
    live = parameter_live
    seen = Counter()

    @settings(max_examples=PARAMETER_EXAMPLES, **FUZZ_SETTINGS)
    @given(case=parameter_cases())
    def run(case: ParameterCase):
        check_parameter_case(live, case, seen)

    run()
    print(f'parameter fuzz: {dict(seen)}')
    assert seen['sets'] >= PARAMETER_EXAMPLES
    assert seen['refused'] >= 50 and seen['applied'] >= 50, dict(seen)


# ----------------------------------------------------------------------------- library

TEMPLATES = tuple(yaml.safe_load(path.read_text(encoding='utf-8'))
                  for path in sorted((rh.ROOT / 'config' / 'scenarios').glob('*.yaml')))

#: Replacements of a leaf: hostile numbers, wrong types, huge lists.
leaf_values = st.one_of(hostile_floats, st.sampled_from(
    [None, 'text', '', [], {}, True, False, -1, 0, 10 ** 30, [1.0] * 5, [[0.0, 0.0]] * 3,
     {'x': 1}]))


def _leaves(data, path=()):
    """Yield the path of every leaf (and every list) of a parsed scenario."""
    if isinstance(data, dict):
        for key, value in data.items():
            yield from _leaves(value, path + (key,))
    elif isinstance(data, list):
        yield path
        for i, value in enumerate(data):
            yield from _leaves(value, path + (i,))
    else:
        yield path


def _get(data, path):
    for key in path:
        data = data[key]
    return data


def _set(data, path, value):
    _get(data, path[:-1])[path[-1]] = value


def field_of(path) -> str:
    """Return the library's field name of a leaf path (vector components dropped)."""
    name = ''
    for key in path:
        if isinstance(key, int):
            if name in ('fixels', 'contacts'):
                name += f'[{key}]'
            else:
                break
        else:
            name += f'.{key}' if name else key
    return name


class ScenarioCase(NamedTuple):
    """A mutated scenario dict and the field it must be refused for (or None: any outcome)."""

    data: dict
    field: Optional[str]

    def __repr__(self) -> str:
        """Keep failure reports readable."""
        text = repr(self.data)
        return f'ScenarioCase({text[:3000]}{"..." if len(text) > 3000 else ""}, {self.field!r})'


@st.composite
def scenario_cases(draw) -> ScenarioCase:
    """
    Return a shipped scenario with 0 to 3 mutations.

    A mutation replaces a leaf (number, string, bool, list) by a hostile value, deletes or
    adds a key, or reshapes the input: 0 to 1000 fixels, coincident fixels, open,
    clockwise, self-intersecting or degenerate boundaries, mass 0, friction < 0, extreme
    push-region settings.  A single mutation that puts a non-number into a number is
    refused naming that field.
    """
    data = copy.deepcopy(draw(st.sampled_from(TEMPLATES)))
    count = draw(st.sampled_from([0, 1, 1, 1, 2, 3]))
    field = None
    for _ in range(count):
        what = draw(st.sampled_from(
            ['leaf'] * 6 + ['delete', 'unknown', 'fixels', 'boundary', 'physics', 'region']))
        leaves = list(_leaves(data))
        if what == 'leaf' and leaves:
            path = draw(st.sampled_from(leaves))
            old = _get(data, path) if path else data
            new = copy.deepcopy(draw(leaf_values))  # never a shared (or cyclic) list
            if not path:
                data = new
                continue
            _set(data, path, new)
            numeric = isinstance(old, (int, float)) and path[0] not in ('name', 'description')
            if count == 1 and numeric and (isinstance(new, str) or (
                    isinstance(new, float) and not math.isfinite(new))):
                field = field_of(path)
        elif what == 'delete' and isinstance(data, dict) and leaves:
            path = draw(st.sampled_from([p for p in leaves if p and isinstance(p[-1], str)]
                                        or [('name',)]))
            parent = _get(data, path[:-1]) if path else None
            if isinstance(parent, dict):
                parent.pop(path[-1], None)
        elif what == 'unknown' and isinstance(data, dict):
            data[draw(st.sampled_from(['colour', 'part_pose', 'Fixels']))] = 1
        elif what == 'fixels' and isinstance(data, dict) and \
                isinstance(data.get('fixels'), list):
            items = data['fixels'] or [{'position': [0.0, 0.0], 'normal': [1.0, 0.0]}]
            shape = draw(st.sampled_from(['count', 'coincident', 'duplicate']))
            if shape == 'count':
                n = draw(st.one_of(st.sampled_from([0, 1, 2, 4, 1000]), st.integers(0, 1000)))
                data['fixels'] = [copy.deepcopy(items[k % len(items)]) for k in range(n)]
            elif len(items) >= 2 and shape == 'coincident':
                # (an earlier mutation may have put anything where a fixel or its position was)
                if all(isinstance(item, dict) for item in items[:2]) and \
                        isinstance(items[0].get('position'), list):
                    items[1]['position'] = list(items[0]['position'])
            elif len(items) >= 2:
                items[1] = copy.deepcopy(items[0])
        elif what == 'boundary' and isinstance(data, dict) and isinstance(data.get('part'), dict):
            points = draw(st.sampled_from([
                [[0, 0], [1, 0], [1, 1]],                           # valid triangle
                [[0, 0], [0, 1], [1, 1], [1, 0]],                   # clockwise
                [[0, 0], [1, 1], [1, 0], [0, 1]],                   # self-intersecting
                [[0, 0], [1, 0], [2, 0]],                           # degenerate (a line)
                [[0, 0], [1, 0], [1, 1], [0, 0]],                   # open list, closed again
                [[0, 0], [1, 0]], [[0, 0, 0], [1, 0, 0], [1, 1, 0]], [],
                [[-1e300, -1e300], [1e300, -1e300], [1e300, 1e300]],
                [[-1e-300, -1e-300], [1e-300, -1e-300], [1e-300, 1e-300], [-1e-300, 1e-300]],
                [[math.cos(a), math.sin(a)] for a in np.linspace(0, 6.28, 200, endpoint=False)],
            ]))
            data['part']['boundary'] = {'kind': draw(st.sampled_from(['polygon', 'bspline'])),
                                        'points': points}
        elif what == 'physics' and isinstance(data, dict) and isinstance(data.get('part'), dict):
            target = draw(st.sampled_from(['mass0', 'inertia0', 'friction', 'velocity',
                                           'time_step']))
            if target == 'mass0':
                data['part']['mass'] = 0.0
            elif target == 'inertia0':
                data['part']['inertia'] = draw(st.sampled_from([0.0, 1e-300, 1e300]))
            elif target == 'friction':
                items = data.get('fixels') or data.get('contacts')
                for item in items if isinstance(items, list) else []:
                    if isinstance(item, dict):
                        item['friction'] = draw(st.sampled_from([-0.1, -1e300, 1e300, 1e3]))
            elif target == 'velocity':
                data['part']['velocity'] = [draw(hostile_floats) for _ in range(3)]
            else:
                data['time_step'] = draw(st.sampled_from([0.0, 1e-300, 1e-9, 1e300]))
        elif what == 'region' and isinstance(data, dict):
            data['push_region'] = {
                'resolution': draw(st.sampled_from([0.01, 1e-9, 1e-300, 1e300, 0.0])),
                'max_push_points': draw(st.sampled_from([1, 10, 10 ** 9, 0])),
                'require_stability': draw(st.booleans()),
                'check_certainty': draw(st.booleans()),
                'simulate_substeps': draw(st.sampled_from([0, 0, 1, 40])),
                # (None, no budget, is the caller's choice to wait: not fuzzed)
                'time_budget': draw(st.sampled_from([2.0, 0.5, 1e-3, 0.0, math.nan]))}
            data['pusher'] = {'friction': draw(st.sampled_from([0.0, 0.3, 5.0, -0.1]))}
    return ScenarioCase(data, field)


def bounded(function, *args):
    """Run ``function(*args)`` in a thread; fail when it takes longer than :data:`HANG_GUARD`."""
    box = {}

    def target():
        start = time.perf_counter()
        try:
            box['value'] = function(*args)
        except BaseException as exc:  # re-raised in the caller's thread
            box['error'] = exc
        box['elapsed'] = time.perf_counter() - start

    thread = threading.Thread(target=target, daemon=True)
    thread.start()
    thread.join(HANG_GUARD)
    assert not thread.is_alive(), f'a call took longer than {HANG_GUARD} s (hang guard)'
    if 'error' in box:
        raise box['error']
    return box['value'], box['elapsed']


def assert_no_nan(result) -> None:
    """Assert a plan has no NaN (infinite magnitudes are allowed where documented)."""
    seating = result.seating
    for s in (seating.seating_set, seating.stable_seating_set,
              seating.frictional_stable_seating_set):
        for name in ('A', 'b', 'vertices', 'generators'):
            arr = getattr(s, name)
            assert arr is None or not np.any(np.isnan(arr)), name
    assert np.all(np.isfinite(result.min_effort.impulse)) and math.isfinite(
        result.min_effort.cost)
    if result.push_region is not None:
        for piece in result.push_region.pieces:
            assert _finite(piece.tau0, piece.tau1), piece
    for p in result.push_points:
        values = [*p.position, *p.direction, *p.impulse, p.tau, p.min_impulse, p.max_impulse,
                  p.angular_margin, p.magnitude_tolerance, p.position_tolerance, p.score]
        assert not any(math.isnan(v) for v in values), p


def plan_dict(data):
    """Load and plan a scenario dict; return the result or the library error."""
    try:
        return Planner().plan(scenario_from_dict(copy.deepcopy(data)))
    except SeatingPlannerError as exc:
        return exc


def check_library_case(case: ScenarioCase, seen: Counter) -> float:
    """Check one scenario case with the library; return the elapsed time [s]."""
    outcome, elapsed = bounded(plan_dict, case.data)
    if isinstance(outcome, DegenerateFixtureError):      # the scenario itself loaded
        assert_degenerate_confirmed(scenario_from_dict(copy.deepcopy(case.data)).problem,
                                    outcome, seen)
    if isinstance(outcome, SeatingPlannerError):
        seen[type(outcome).__name__] += 1
        assert str(outcome)
        if case.field is not None:
            assert (outcome.field or '').startswith(case.field), (case.field, str(outcome))
    else:
        assert case.field is None, f'not refused: {case.field}'
        seen[outcome.status] += 1
        seen['time_budget_reached'] += outcome.time_budget_reached
        assert_no_nan(outcome)
    return elapsed


@pytest.mark.slow
def test_library_entry_points_raise_only_library_errors():
    seen = Counter()
    slowest = [0.0]

    @settings(max_examples=LIBRARY_EXAMPLES, **FUZZ_SETTINGS)
    @given(case=scenario_cases())
    def run(case: ScenarioCase):
        slowest[0] = max(slowest[0], check_library_case(case, seen))

    run()
    print(f'library fuzz: {dict(seen)}; slowest call {slowest[0]:.3f} s')
    assert seen['ok'] >= 20 and seen['ScenarioError'] >= 20 and seen['GeometryError'] >= 5, \
        dict(seen)
    # every degenerate fixture was checked against the independent criterion
    assert seen['degenerate_confirmed'] + seen['degenerate_too_close_to_call'] == \
        seen['DegenerateFixtureError'], dict(seen)


def run_cli(path: Path):
    """Run the CLI's main in-process; return (exit code, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        try:
            code = cli.main(['plan', str(path), '--json'])
        except SystemExit as exc:  # argparse
            code = exc.code
    return code, out.getvalue(), err.getvalue()


def test_cli_exits_cleanly_on_hostile_scenarios():
    seen = Counter()
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / 'scenario.yaml'

        @settings(max_examples=CLI_EXAMPLES, **FUZZ_SETTINGS)
        @given(case=scenario_cases(),
               garbage=st.one_of(st.none(), st.text(max_size=50), st.binary(max_size=50)))
        def run(case: ScenarioCase, garbage):
            if garbage is None:
                path.write_text(yaml.safe_dump(case.data), encoding='utf-8')
            elif isinstance(garbage, str):
                path.write_text(garbage, encoding='utf-8')
            else:
                path.write_bytes(garbage)
            (code, out, err), _ = bounded(run_cli, path)
            seen[code] += 1
            assert code in (0, 2), (code, err[-2000:])
            assert 'Traceback' not in err
            doc = json.loads(out)
            if code == 0:
                assert doc['status'] in ('ok', 'no_push_region')
            else:
                assert doc['message'] and err.startswith('seating-planner: error: '), err
                assert err.count('\n') == 1, err

        run()
    print(f'CLI fuzz: exit codes {dict(seen)}')
    assert seen[0] >= 5 and seen[2] >= 20, dict(seen)


def test_messages_match_up_to_the_last_printed_digit():
    base = ('seating set with 3 facets; least-effort impulse cost 0.08819; no boundary point '
            'seats the part (0 m undecided at resolution 0.01 m)')
    assert messages_match(base.replace('0.08819', '0.0882'), base)
    assert not messages_match(base.replace('0.08819', '0.0891'), base)
    assert not messages_match(base.replace('3 facets', '4 facets'), base)
    assert not messages_match(base.replace('no boundary', 'a boundary'), base)
