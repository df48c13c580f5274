"""
Shared pytest configuration: derandomized hypothesis, and the ``ros`` marker's fast loop.

Hypothesis draws its examples from a fixed seed and keeps no example
database, so a run in CI sees exactly the examples a developer saw.

A test module that needs ROS (rclpy, the messages, seating_planner_interfaces)
says so with the line ``pytestmark = pytest.mark.ros``.  When ``-m`` deselects
``ros`` (``make test-lib``: ``-m 'not ros'``) such modules are not even imported,
so the library tests run before the interfaces are built.
"""

import itertools
from pathlib import Path
import re

from _pytest.mark.expression import Expression
from hypothesis import settings

settings.register_profile('deterministic', derandomize=True, database=None, deadline=None,
                          print_blob=True)
settings.load_profile('deterministic')

ROS_MODULE_MARK = 'pytestmark = pytest.mark.ros'


def _deselects_ros(config) -> bool:
    """Return whether the ``-m`` expression rejects every test marked ``ros``, whatever else."""
    text = config.getoption('markexpr')
    if not text:
        return False
    expression = Expression.compile(text)
    others = sorted(set(re.findall(r'[A-Za-z_][\w.]*', text)) - {'and', 'or', 'not', 'ros'})
    for values in itertools.product((False, True), repeat=len(others)):
        marks = {'ros'} | {name for name, on in zip(others, values) if on}
        if expression.evaluate(lambda name, **kwargs: name in marks):
            return False
    return True


def pytest_ignore_collect(collection_path: Path, config):
    """Skip importing a ROS test module when the run deselects ``ros`` (see the module doc)."""
    if collection_path.suffix != '.py' or not collection_path.name.startswith('test_'):
        return None
    if _deselects_ros(config) and ROS_MODULE_MARK in collection_path.read_text():
        return True
    return None
