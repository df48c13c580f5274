"""
Plan pushes that seat a planar part against the fixels of a fixture (Egan, Berard, Trinkle).

The public API is :data:`__all__`; see README.md for an example.  The names are
imported on first use, so ``import seating_planner`` stays cheap (no numpy,
scipy, rclpy or matplotlib until a name is touched).
"""

import importlib

#: Public name -> the module that defines it.
_SOURCES = {
    'Planner': 'planner',
    'plan': 'planner',
    'PlanResult': 'planner',
    'Scenario': 'input.scenario',
    'load_scenario': 'input.scenario',
    'scenario_from_dict': 'input.scenario',
    'Part': 'dynamics.model',
    'Fixel': 'dynamics.model',
    'Contact': 'dynamics.model',
    'Boundary': 'geometry',
    'SeatingPlannerError': 'errors',
    'InvalidInputError': 'errors',
    'ScenarioError': 'errors',
    'GeometryError': 'errors',
    'DegenerateFixtureError': 'errors',
    'SolverError': 'errors',
    'NoPushRegionError': 'errors',
}

__all__ = sorted(_SOURCES)


def __getattr__(name):
    module = _SOURCES.get(name)
    if module is None:
        raise AttributeError(f'module {__name__!r} has no attribute {name!r}')
    value = getattr(importlib.import_module(f'{__name__}.{module}'), name)
    globals()[name] = value  # later look-ups skip __getattr__
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))
