"""Package metadata: versions agree, package.xml files are valid, scripts are installed."""

import ast
from importlib import metadata
from pathlib import Path

from catkin_pkg.package import parse_package
import installed
import pytest

ROOT = Path(__file__).resolve().parents[1]
SCRIPTS = {
    'seating-planner': 'seating_planner.cli:main',
    'seating_planner_node': 'seating_planner.ros.node:main',
}


def setup_py_keywords():
    """Return the literal keyword arguments of the setup() call in setup.py."""
    tree = ast.parse((ROOT / 'setup.py').read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and getattr(node.func, 'id', None) == 'setup':
            out = {}
            for kw in node.keywords:
                try:
                    out[kw.arg] = ast.literal_eval(kw.value)
                except ValueError:
                    pass  # e.g. name=package_name, data_files with glob()
            return out
    raise AssertionError('no setup() call in setup.py')


def test_versions_agree():
    version = setup_py_keywords()['version']
    assert parse_package(str(ROOT / 'package.xml')).version == version
    assert parse_package(str(ROOT / 'interfaces' / 'package.xml')).version == version


def test_package_xml_is_valid():
    pkg = parse_package(str(ROOT / 'package.xml'))  # validates (e-mail, format, ...)
    assert pkg.name == 'seating_planner'
    assert pkg.package_format == 3
    assert pkg.get_build_type() == 'ament_python'
    exec_deps = {d.name for d in pkg.exec_depends}
    assert {'rclpy', 'seating_planner_interfaces', 'python3-numpy'} <= exec_deps
    assert {'ament_flake8', 'ament_pep257', 'python3-pytest'} <= {
        d.name for d in pkg.test_depends}


def test_interfaces_package_xml_is_valid():
    pkg = parse_package(str(ROOT / 'interfaces' / 'package.xml'))
    assert pkg.name == 'seating_planner_interfaces'
    assert pkg.get_build_type() == 'ament_cmake'
    assert [g.name for g in pkg.member_of_groups] == ['rosidl_interface_packages']


def test_console_scripts_declared():
    text = (ROOT / 'setup.py').read_text()
    for name, target in SCRIPTS.items():
        assert '%s = %s' % (name, target) in text


def test_console_scripts_installed():
    """
    The scripts are where the installer puts them.

    colcon: <prefix>/lib/seating_planner, found through the ament index (what `ros2 run`
    uses); `pip install -e .`: the venv's bin.
    """
    try:
        dist = metadata.distribution('seating_planner')
    except metadata.PackageNotFoundError:
        pytest.skip('seating_planner is not installed in this interpreter')
    eps = {ep.name: ep.value for ep in dist.entry_points if ep.group == 'console_scripts'}
    assert eps == SCRIPTS
    bindir = installed.scripts_dir()
    for name in SCRIPTS:
        assert (bindir / name).is_file(), bindir / name
    # The data_files (ament index marker, package.xml, config) are not checked: an
    # editable install (setuptools PEP 660) does not install data_files at all; a
    # wheel (`pip install .`, colcon) puts them in <prefix>/share.
