"""
Helpers shared by the ROS tests and the ROS benchmark: isolation, waiting, Example 2 inputs.

Isolation: :func:`isolate_domain` gives each test module its own ``ROS_DOMAIN_ID``
(reserved by ``domain_coordinator``) and restricts discovery to this machine; each test runs
in a private :class:`rclpy.context.Context` (:func:`ros_context`).  Waiting is
a bounded ``spin_once`` loop on a condition (:func:`spin_until`); the deadline
only guards against a hang, no test sleeps and then asserts.
"""

from contextlib import contextmanager, ExitStack
import functools
import math
import os
from pathlib import Path
import shutil
import signal
import subprocess
import time

import domain_coordinator
from geometry_msgs.msg import PoseStamped
import installed
import msg_adapters as ma
import numpy as np
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from seating_planner.dynamics.model import Fixel, Part, problem_from_fixels
from seating_planner.errors import SeatingPlannerError
from seating_planner.geometry import Boundary
from seating_planner.planner import Planner
from seating_planner.ros.params import read_params_file
from seating_planner.scenario import PusherConfig, PushRegionConfig, Scenario
from seating_planner_interfaces.msg import FixelArray
import yaml

ROOT = Path(__file__).resolve().parents[1]
PARAMS_FILE = ROOT / 'config' / 'seating_planner.yaml'
FIXTURE_FILE = ROOT / 'config' / 'example2_fixture.yaml'
NODE_SCRIPT = installed.script('seating_planner_node')

#: Overall failure guard of every wait [s] (never reached when things work).
DEADLINE = 30.0

#: The domains reserved by :func:`isolate_domain`, held until the process ends.
_RESERVED_DOMAINS = ExitStack()

#: Command prefix that makes a child get SIGTERM when this process dies (util-linux
#: ``setpriv``, part of every Debian and Ubuntu system; empty elsewhere).
DIE_WITH_PARENT = ('setpriv', '--pdeathsig', 'TERM', '--') if shutil.which('setpriv') else ()

#: A max_input_age large enough that no test pose ages by accident [s].
LARGE_AGE = 1e6

LATCHED_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)


def isolate_domain() -> int:
    """
    Reserve a ROS domain for the caller, on localhost only, and return it.

    The domain comes from ``domain_coordinator`` (ROS 2's own test-isolation
    tool, as in ament_cmake_ros's isolated tests): an id in 1..100, the range
    ROS 2 documents as safe on Linux, held by a bound port so that no other
    process on the machine that reserves its domain the same way (every test
    module and benchmark here), and no other caller in this one, gets it while
    this process lives.  A node started by hand with that ``ROS_DOMAIN_ID`` is
    not kept out.  Sets ``ROS_DOMAIN_ID`` and
    ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` in ``os.environ`` (so
    subprocesses inherit them); call before ``rclpy.init``.  Test modules pass
    the returned id on explicitly (:func:`ros_context`, :func:`domain_env`),
    since modules collected later set the variable again.
    """
    domain = _RESERVED_DOMAINS.enter_context(domain_coordinator.domain_id())
    os.environ['ROS_DOMAIN_ID'] = str(domain)
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    os.environ.pop('ROS_STATIC_PEERS', None)
    return domain


def domain_env(domain: int) -> dict:
    """Return a copy of ``os.environ`` for a subprocess in ROS domain ``domain`` (localhost)."""
    env = dict(os.environ)
    env['ROS_DOMAIN_ID'] = str(domain)
    # A crash of the child (SIGSEGV, SIGABRT) prints every thread's Python stack on its stderr.
    env['PYTHONFAULTHANDLER'] = '1'
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env.pop('ROS_STATIC_PEERS', None)
    return env


@contextmanager
def ros_context(domain: int = None):
    """Yield a private, initialised rclpy context (in ``domain``, default: the environment's)."""
    domain = int(os.environ['ROS_DOMAIN_ID']) if domain is None else domain
    ctx = Context()
    rclpy.init(context=ctx, domain_id=domain)
    try:
        yield ctx
    finally:
        rclpy.try_shutdown(context=ctx)


@contextmanager
def executor_with(ctx, *nodes):
    """Yield a SingleThreadedExecutor of ``ctx`` spinning ``nodes``; destroy all afterwards."""
    executor = SingleThreadedExecutor(context=ctx)
    try:
        for node in nodes:
            executor.add_node(node)
        yield executor
    finally:
        executor.shutdown()
        for node in nodes:
            node.destroy_node()


def spin_until(executor, condition, deadline: float = DEADLINE, what: str = 'condition'):
    """Spin ``executor`` once at a time until ``condition()`` holds; fail after ``deadline``."""
    end = time.monotonic() + deadline
    while not condition():
        if time.monotonic() > end:
            raise AssertionError(f'timed out after {deadline:g} s waiting for {what}')
        executor.spin_once(timeout_sec=0.05)


def start_node(params_file: Path, domain: int, *extra: str, log_dir: Path = None,
               tag: str = 'node') -> subprocess.Popen:
    """
    Start ``seating_planner_node`` on a params file in ROS domain ``domain``.

    ``extra`` are more ``--ros-args`` arguments.  With ``log_dir`` its output
    goes to ``<tag>.out`` and ``<tag>.err`` there; otherwise it is inherited.
    The node gets SIGTERM when this process dies (:data:`DIE_WITH_PARENT`), so
    that a run ended by the hang guard's ``os._exit`` leaves no node behind in
    a domain that the next run may be given.
    """
    command = [*DIE_WITH_PARENT, str(NODE_SCRIPT), '--ros-args', '--params-file',
               str(params_file), *extra]
    if log_dir is None:
        return subprocess.Popen(command, cwd=ROOT, env=domain_env(domain))
    with open(log_dir / f'{tag}.out', 'wb') as out, open(log_dir / f'{tag}.err', 'wb') as err:
        return subprocess.Popen(command, cwd=ROOT, env=domain_env(domain), stdout=out,
                                stderr=err)


def terminate(process: subprocess.Popen, timeout: float = 30.0) -> int:
    """Send SIGTERM (if still running), wait, SIGKILL after ``timeout``; return the exit code."""
    if process.poll() is None:
        process.send_signal(signal.SIGTERM)
    try:
        return process.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        process.kill()
        return process.wait()


def kill(process: subprocess.Popen) -> None:
    """Kill the process if it is still running, and reap it."""
    if process.poll() is None:
        process.kill()
    process.wait(timeout=30)


def spin_until_time(executor, when: float) -> None:
    """Spin ``executor`` until ``time.perf_counter()`` reaches ``when`` (paced publishing)."""
    while True:
        remaining = when - time.perf_counter()
        if remaining <= 0:
            return
        executor.spin_once(timeout_sec=remaining)


#: A request unanswered for this long is sent again [s] (see :func:`call`).
RESEND_AFTER = 3.0


def call(executor, client, request, deadline: float = DEADLINE,
         resend_after: float = RESEND_AFTER):
    """
    Call a service and spin until the answer arrives; return the response.

    A request unanswered after ``resend_after`` seconds is withdrawn and sent
    again, until ``deadline``.  ``service_is_ready()`` can be true before the
    service's response writer has matched the client's response reader, and
    the first response is then lost: a known race of ROS 2 service discovery
    (ros2/rmw_fastrtps#392 and #842), seen here in about one run in ten of
    the ROS test modules.  The same happens after a SIGKILL, while the dead
    node's endpoints are still in the discovery data.  Every request sent by
    these tests can be answered twice without harm.
    """
    end = time.monotonic() + deadline
    while True:
        future = client.call_async(request)
        wait = max(0.0, min(resend_after, end - time.monotonic()))
        try:
            spin_until(executor, future.done, wait, f'an answer of {client.srv_name}')
            return future.result()
        except AssertionError:
            client.remove_pending_request(future)
            if time.monotonic() >= end:
                raise AssertionError(f'timed out after {deadline:g} s waiting for an answer '
                                     f'of {client.srv_name}') from None


def wait_for_service(executor, client, deadline: float = DEADLINE) -> None:
    """Spin until ``client``'s service is available."""
    spin_until(executor, lambda: client.service_is_ready(), deadline,
               f'the service {client.srv_name}')


@functools.lru_cache(maxsize=None)
def load_fixture(path: Path = FIXTURE_FILE):
    """Return ``(frame_id, fixels, pose)`` of a fixture file (library fixels, (x, y, theta))."""
    data = yaml.safe_load(Path(path).read_text(encoding='utf-8'))
    fixels = tuple(
        Fixel(position=f['position'], normal=f['normal'],
              friction=f.get('friction', yaml_parameters()['default_fixel_friction']),
              name=f'fixels[{i}]')
        for i, f in enumerate(data['fixels']))
    return data['frame_id'], fixels, tuple(float(v) for v in data['part_pose'])


def example2_fixels():
    """Return the Example 2 fixels as ``Fixel`` messages."""
    return [ma.fixel_to_msg(f) for f in load_fixture()[1]]


def example2_pose():
    """Return the Example 2 demo pose ``(x, y, theta)``."""
    return load_fixture()[2]


def fixel_array(frame_id: str = 'fixture', fixels=None, stamp=None) -> FixelArray:
    """Return a ``FixelArray`` (the Example 2 fixels by default)."""
    fixels = load_fixture()[1] if fixels is None else fixels
    return ma.fixel_array_to_msg(fixels, frame_id, stamp)


def pose_stamped(pose, stamp, frame_id: str = 'fixture') -> PoseStamped:
    """Return a ``PoseStamped`` for ``(x, y, theta)`` with the given stamp (a ``Time`` msg)."""
    msg = PoseStamped()
    msg.header.frame_id = frame_id
    msg.header.stamp = stamp
    ma.pose_to_msg(pose, msg.pose)
    return msg


def node_overrides(**values):
    """Return ``parameter_overrides`` (``max_input_age`` large unless given); dots as ``__``."""
    values = {k.replace('__', '.'): v for k, v in values.items()}
    values.setdefault('max_input_age', LARGE_AGE)
    return [Parameter(name, value=value) for name, value in values.items()]


def yaml_parameters(path: Path = PARAMS_FILE) -> dict:
    """Return the node parameters of a params file, flattened to dotted names (a new dict)."""
    return dict(_yaml_parameters(Path(path)))


@functools.lru_cache(maxsize=None)
def _yaml_parameters(path: Path) -> dict:
    return read_params_file(path)


def library_problem(pose_msg, fixel_msgs, **parameters):
    """
    Return ``(problem, values, fixels)``: the library's problem for a node input.

    The values are config/seating_planner.yaml updated by ``parameters`` (dots
    written as ``__``); see :func:`library_plan`.
    """
    values = yaml_parameters()
    values.update({k.replace('__', '.'): v for k, v in parameters.items()})
    points = np.array(values['part.boundary.points'], dtype=float).reshape(-1, 2)
    boundary = Boundary(kind=values['part.boundary.kind'], points=points)
    part = Part(mass=values['part.mass'], inertia=values['part.inertia'],
                velocity=(0.0, 0.0, 0.0), pose=ma.pose_from_msg(pose_msg), boundary=boundary)
    fixels = ma.fixels_from_msgs(fixel_msgs, 'fixels', values['default_fixel_friction'])
    return problem_from_fixels(part, fixels, values['time_step']), values, fixels


def library_plan(pose_msg, fixel_msgs, max_push_points: int = 0, **parameters):
    """
    Plan the same input as the node would, with the library alone and a fresh Planner.

    The scenario is built here from the library's own types (not with the
    node's code) from config/seating_planner.yaml updated by ``parameters``
    (dots written as ``__``); the messages are converted by the same adapters
    as in the node, so the numbers fed to the library are identical.
    """
    problem, values, fixels = library_problem(pose_msg, fixel_msgs, **parameters)
    region = PushRegionConfig(
        resolution=values['push_region.resolution'],
        max_push_points=max_push_points or values['push_region.max_push_points'],
        require_stability=values['push_region.require_stability'])
    scenario = Scenario(problem=problem, pusher=PusherConfig(values['pusher.friction']),
                        push_region=region, fixels=fixels, name='reference')
    return Planner().plan(scenario)


def library_outcome(pose_msg, fixel_msgs, max_push_points: int = 0, **parameters):
    """
    Return what the node should answer for an input, from the library alone.

    Returns
    -------
    tuple
        ``(status, result, message)``: the status code, the ``PlanResult``
        (None when the library raised) and the message the node must send
        (the library's error message, or '' for a plan with status 'ok').

    """
    try:
        result = library_plan(pose_msg, fixel_msgs, max_push_points, **parameters)
    except SeatingPlannerError as exc:
        return ma.status_for_error(exc), None, ma.error_message(exc)
    except Exception as exc:  # a library bug: the node answers INTERNAL_ERROR
        return ma.STATUS_INTERNAL_ERROR, None, ma.error_message(exc)
    message = '' if result.status == 'ok' else result.message
    return ma.RESULT_STATUS[result.status], result, message


def demo_status() -> int:
    """Return the status the library gives the demo input (Example 2 at the demo pose)."""
    return library_outcome(ma.pose_to_msg(example2_pose()), example2_fixels())[0]


def percentile(values, q: float) -> float:
    """Return the q-th percentile of ``values`` (nan when empty)."""
    return float(np.percentile(values, q)) if len(values) else math.nan
