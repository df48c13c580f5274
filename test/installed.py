"""
Where the installed package lives: found the ROS way, with the Makefile's venv as fallback.

Under ``colcon test`` (after ``source install/setup.bash``) the ament index on
``AMENT_PREFIX_PATH`` names the colcon install, whose console scripts are in
``<prefix>/lib/seating_planner``.  Under ``make test`` there is no such index
entry (an editable pip install skips data_files), and pip put the scripts in
the interpreter's scripts folder.
"""

from pathlib import Path
import sysconfig

from ament_index_python.packages import get_package_prefix, PackageNotFoundError

PACKAGE = 'seating_planner'


def package_prefix(name: str = PACKAGE):
    """Return the install prefix of ``name`` from the ament index, or None if not indexed."""
    try:
        return Path(get_package_prefix(name))
    except (PackageNotFoundError, EnvironmentError):  # not indexed, or no AMENT_PREFIX_PATH
        return None


def scripts_dir() -> Path:
    """Return the folder of this package's console scripts (colcon's lib/<pkg>, else the venv)."""
    prefix = package_prefix()
    if prefix is not None and (prefix / 'lib' / PACKAGE).is_dir():
        return prefix / 'lib' / PACKAGE
    return Path(sysconfig.get_path('scripts'))


def script(name: str) -> Path:
    """Return the path of the console script ``name`` (see :func:`scripts_dir`)."""
    return scripts_dir() / name
