"""
Fixture design: where to put the fixels so that one sensorless push seats the part.

A design file is a scenario without ``fixels`` plus a ``design:`` section
(``doc/fixture_design.md``).  The search runs in stages, one module each:

- :mod:`.spec`: the ``design:`` section, validated (each error names its field);
- :mod:`.sites`: the admissible pin sites, pins tangent to the outline at the goal pose;
- :mod:`.enumerate`: the fixel sets on those sites, and the cheap rank test;
- :mod:`.tasks`: the pure worker tasks (one-step plan, MuJoCo screen, full verification);
- :mod:`.engines`: where the tasks run (serial, a process pool, Ray), identical results;
- :mod:`.search`: the stages put together, :func:`design_fixtures`;
- :mod:`.report`: the JSON document and the text summary;
- :mod:`.picture`: a picture per design;
- :mod:`.command`: ``seating-planner design``.

A front end: it may import every layer below (it uses the rest of the library only
through :mod:`seating_planner`, :mod:`seating_planner.planner` and
:mod:`seating_planner.input.scenario`); in the package only the CLI imports it.
"""

import importlib

_SOURCES = {
    'design_fixtures': 'search',
    'load_design': 'search',
    'DesignResult': 'search',
    'DesignSpec': 'spec',
    'parse_design': 'spec',
    'admissible_sites': 'sites',
    'Site': 'sites',
    'make_engine': 'engines',
    'design_to_dict': 'report',
    'plot_design': 'picture',
}

__all__ = sorted(_SOURCES)


def __getattr__(name):
    module = _SOURCES.get(name)
    if module is None:
        raise AttributeError(f'module {__name__!r} has no attribute {name!r}')
    value = getattr(importlib.import_module(f'{__name__}.{module}'), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))
