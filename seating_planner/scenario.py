"""
The old home of the scenario format: :mod:`seating_planner.input.scenario` under its old name.

``from seating_planner.scenario import load_scenario`` (and every other name of the
module) keeps working: this module is replaced by that one on import, so both names
are the same module object.
"""

import sys

from seating_planner.input import scenario

sys.modules[__name__] = scenario
