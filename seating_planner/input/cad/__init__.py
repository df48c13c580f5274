"""
Parts and fixtures from CAD drawings: DXF and SVG outlines, mass properties, pins.

:func:`read_outline` (the part's boundary, holes, area, centroid and polar moment) and
:func:`read_pins` (fixels from the pins of a fixture drawing) are the interface; the
modules: :mod:`.pieces` (exact arcs and Bezier curves), :mod:`.contours` (chaining,
orientation, nesting), :mod:`.mass` (Green's theorem), :mod:`.dxf` and :mod:`.svg` (the
readers, ezdxf and svgelements, imported only for their kind of file), :mod:`.outline`.
"""

from seating_planner.input.cad.outline import (
    DEFAULT_PIN_RELATIVE_TOLERANCE, DEFAULT_RELATIVE_TOLERANCE, Outline, Pin, read_outline,
    read_pins, UNITS)

__all__ = ['DEFAULT_PIN_RELATIVE_TOLERANCE', 'DEFAULT_RELATIVE_TOLERANCE', 'Outline', 'Pin',
           'read_outline', 'read_pins', 'UNITS']
