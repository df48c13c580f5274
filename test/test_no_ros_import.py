"""The library never imports ROS: only seating_planner.ros (node, params) and msg_adapters may."""

import json
from pathlib import Path
import subprocess
import sys

import pytest

ROOT = Path(__file__).resolve().parents[1]

PROBE = r"""
import importlib, json, pkgutil, sys
import seating_planner
prefix = 'seating_planner.'
names = sorted(m.name[len(prefix):]
               for m in pkgutil.walk_packages(seating_planner.__path__, prefix))
for name in names:
    if name not in ('ros.node', 'ros.params'):
        importlib.import_module('seating_planner.' + name)
ros = sorted(m for m in sys.modules
             if m.split('.')[0] in ('rclpy', 'rcl_interfaces', 'rosidl_parser', 'msg_adapters')
             or m.split('.')[0].endswith('_msgs') or m.split('.')[0].endswith('_srvs')
             or m.split('.')[0].startswith('seating_planner_interfaces'))
print(json.dumps({'modules': names, 'ros': ros}))
"""


#: The probe's line that leaves the ROS modules out; the tests replace it to choose.
SKIP_ROS = "if name not in ('ros.node', 'ros.params'):"


def probe(condition: str = SKIP_ROS) -> dict:
    """Run :data:`PROBE` in a fresh interpreter, importing the modules ``condition`` selects."""
    out = subprocess.run([sys.executable, '-c', PROBE.replace(SKIP_ROS, condition)], cwd=ROOT,
                         check=True, capture_output=True, text=True, timeout=120)
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_library_modules_import_no_ros():
    report = probe()
    assert {'dynamics.model', 'planner', 'scenario', 'cli', 'ros.node', 'ros.params'} <= \
        set(report['modules'])
    assert report['ros'] == []


@pytest.mark.ros
def test_the_probe_sees_ros_when_ros_node_is_imported():
    """Check the check: importing ros_node does pull rclpy and the messages in."""
    ros = probe('if True:')['ros']
    assert 'rclpy' in ros and 'msg_adapters' in ros
    assert 'seating_planner_interfaces' in ros and 'geometry_msgs' in ros


@pytest.mark.ros
def test_the_parameters_module_imports_messages_but_not_rclpy():
    """ros_params needs the parameter messages only: a client builds a NodeConfig without rclpy."""
    ros = probe("if name == 'ros.params':")['ros']
    assert 'rcl_interfaces' in ros
    assert not [m for m in ros if m.split('.')[0] in ('rclpy', 'msg_adapters')], ros
