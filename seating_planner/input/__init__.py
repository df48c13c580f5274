"""
What the planner is given: scenario files, their checks and CAD drawings.

:mod:`.scenario` (the YAML format and :class:`~.scenario.Scenario`),
:mod:`.validation` (the whole-part and whole-scenario range checks, once per plan) and
:mod:`.cad` (outlines, mass properties and pins from DXF and SVG drawings).  A
scenario gathers the settings of every stage, so this package may import all of the
stages (base, dynamics, sets, pushing, execution) but none of the front ends.
"""
