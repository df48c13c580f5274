"""
The node as its console script in a subprocess, called from this process (launch-free).

The node runs ``.venv/bin/seating_planner_node --ros-args --params-file
config/seating_planner.yaml`` in this module's own ROS domain (localhost only);
the test waits for its service with a bounded spin loop, checks an answer for
Example 2 against the library, and stops it with SIGTERM or SIGINT: the exit
code must be 0.  The subprocess is always killed in ``finally``.
"""

import os
from pathlib import Path
import signal
import subprocess
import sys
import time

from geometry_msgs.msg import PoseStamped
import msg_adapters as ma
import pytest
import rclpy
from rclpy.qos import QoSProfile
import ros_helpers as rh
from seating_planner_interfaces.msg import FixelArray, SeatingPlan
from seating_planner_interfaces.srv import PlanSeating
import yaml

pytestmark = pytest.mark.ros  # needs rclpy and the interfaces (conftest.py)

DOMAIN = rh.isolate_domain()


def start_node(tmp_path, params_file=rh.PARAMS_FILE, *extra):
    """Start the node script; its output goes to node.out and node.err in tmp_path."""
    return rh.start_node(params_file, DOMAIN, *extra, log_dir=tmp_path)


@pytest.mark.parametrize('sig', [signal.SIGTERM, signal.SIGINT])
def test_plan_across_processes_and_clean_exit_on_signal(tmp_path, sig):
    process = start_node(tmp_path, rh.PARAMS_FILE)
    try:
        with rh.ros_context(DOMAIN) as ctx:
            client = rclpy.create_node('process_test_client', context=ctx,
                                       start_parameter_services=False)
            plan = client.create_client(PlanSeating, '/seating_planner/plan')
            with rh.executor_with(ctx, client) as executor:
                rh.wait_for_service(executor, plan)
                assert process.poll() is None
                request = PlanSeating.Request(use_request_inputs=True,
                                              fixels=rh.example2_fixels())
                ma.pose_to_msg(rh.example2_pose(), request.part_pose)
                response = rh.call(executor, plan, request)
        status, lib, _ = rh.library_outcome(request.part_pose, request.fixels)
        assert response.status == status == rh.demo_status(), response.message
        got = ma.plan_from_msg(response)
        assert got.seating_set.A.shape == lib.seating.seating_set.A.shape
        assert abs(got.seating_set.A - lib.seating.seating_set.A).max() < 1e-12
        assert abs(got.min_effort_impulse - lib.min_effort.impulse).max() < 1e-7
        assert len(got.push_points) == len(lib.push_points)
        process.send_signal(sig)
        assert process.wait(timeout=30) == 0
        stderr = (tmp_path / 'node.err').read_text(errors='replace')
        assert 'Traceback' not in stderr, stderr
    finally:
        rh.kill(process)


def test_sigterm_while_planning_a_pose_stream(tmp_path):
    """SIGTERM in the middle of topic-driven replanning still exits cleanly with code 0."""
    process = start_node(tmp_path, rh.PARAMS_FILE)
    try:
        with rh.ros_context(DOMAIN) as ctx:
            client = rclpy.create_node('process_test_publisher', context=ctx,
                                       start_parameter_services=False)
            fixels = client.create_publisher(FixelArray, 'fixels', rh.LATCHED_QOS)
            poses = client.create_publisher(PoseStamped, 'part_pose', QoSProfile(depth=10))
            results = []
            client.create_subscription(SeatingPlan, '/seating_planner/plan_result',
                                       results.append, QoSProfile(depth=10))
            with rh.executor_with(ctx, client) as executor:
                rh.spin_until(executor, lambda: poses.get_subscription_count() > 0
                              and fixels.get_subscription_count() > 0, what='the node')
                fixels.publish(rh.fixel_array())
                x, y, theta = rh.example2_pose()
                end = time.monotonic() + rh.DEADLINE
                i = 0
                while len(results) < 5:  # stream until the node is replanning
                    assert time.monotonic() < end, 'no plan_result while streaming'
                    poses.publish(rh.pose_stamped((x + 1e-4 * (i % 100), y, theta),
                                                  client.get_clock().now().to_msg()))
                    executor.spin_once(timeout_sec=0.002)
                    i += 1
                process.send_signal(signal.SIGTERM)
                for i in range(100):  # keep the node busy while it shuts down
                    poses.publish(rh.pose_stamped((x, y, theta),
                                                  client.get_clock().now().to_msg()))
                    executor.spin_once(timeout_sec=0.001)
        assert process.wait(timeout=30) == 0
        stderr = (tmp_path / 'node.err').read_text(errors='replace')
        assert 'Traceback' not in stderr, stderr
    finally:
        rh.kill(process)


def test_invalid_params_file_exits_with_code_2(tmp_path):
    data = yaml.safe_load(rh.PARAMS_FILE.read_text(encoding='utf-8'))
    data['seating_planner']['ros__parameters']['part']['boundary']['points'] = \
        [-1.0, -1.0, -1.0, 1.0, 1.5, 1.0, 1.5, -1.0]
    bad = tmp_path / 'bad.yaml'
    bad.write_text(yaml.safe_dump(data), encoding='utf-8')
    process = start_node(tmp_path, bad)
    try:
        assert process.wait(timeout=60) == 2
        assert 'clockwise' in (tmp_path / 'node.err').read_text(errors='replace')
    finally:
        rh.kill(process)


HOLDS_A_DOMAIN = """
import domain_coordinator, sys
with domain_coordinator.domain_id() as domain:
    print(domain, flush=True)
    sys.stdin.read()  # hold it until the parent closes stdin
"""


def test_every_module_and_process_gets_a_domain_of_its_own(monkeypatch):
    """isolate_domain: ids in ROS 2's safe 1..100, none shared in this process or with another."""
    monkeypatch.setenv('ROS_DOMAIN_ID', str(DOMAIN))  # restored afterwards
    first, second = rh.isolate_domain(), rh.isolate_domain()
    assert len({DOMAIN, first, second}) == 3
    assert all(1 <= d <= 100 for d in (DOMAIN, first, second))
    other = subprocess.Popen([sys.executable, '-c', HOLDS_A_DOMAIN], stdin=subprocess.PIPE,
                             stdout=subprocess.PIPE, text=True)
    try:
        theirs = int(other.stdout.readline())
        assert theirs not in (DOMAIN, first, second)
        assert rh.isolate_domain() != theirs  # and this process cannot take theirs
    finally:
        other.stdin.close()
        other.wait(timeout=30)


ORPHANING_PARENT = """
import os, sys
sys.path.insert(0, sys.argv[1])
import ros_helpers as rh
node = rh.start_node(rh.PARAMS_FILE, int(sys.argv[2]), log_dir=rh.Path(sys.argv[3]))
print(node.pid, flush=True)
os._exit(1)  # as the hang guard ends a run: no finally, no kill
"""


def _gone(pid: int) -> bool:
    """Return whether process ``pid`` has exited (a zombie awaiting its reaper counts)."""
    try:
        status = Path(f'/proc/{pid}/status').read_text()
    except FileNotFoundError:
        return True
    return '\nState:\tZ' in status


@pytest.mark.skipif(not rh.DIE_WITH_PARENT, reason='no setpriv on this machine')
def test_a_node_does_not_outlive_the_test_process_that_started_it(tmp_path):
    parent = subprocess.run([sys.executable, '-c', ORPHANING_PARENT, str(rh.ROOT / 'test'),
                             str(DOMAIN), str(tmp_path)], capture_output=True, text=True,
                            timeout=60)
    assert parent.returncode == 1, parent.stderr
    pid = int(parent.stdout.split()[0])
    end = time.monotonic() + rh.DEADLINE
    while not _gone(pid):
        if time.monotonic() > end:
            os.kill(pid, signal.SIGKILL)
            raise AssertionError(f'node {pid} outlived the process that started it')
        time.sleep(0.05)
