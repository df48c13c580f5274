"""
Mass properties of a planar region from its exact boundary curves (Green's theorem).

Area, centroid and polar moment about the centroid of the region inside a
counter-clockwise outer contour less its clockwise holes, from the line integrals of
:func:`seating_planner.input.cad.pieces.green_integrals` on the drawn arcs and Bezier curves
(no flattening: exact to rounding).
"""

from dataclasses import dataclass
from typing import Sequence

import numpy as np


@dataclass(frozen=True)
class MassProperties:
    r"""
    Area properties of a region, in the units of the curves given.

    Attributes
    ----------
    area : float
        Net area (holes subtracted).
    centroid : numpy.ndarray
        The area centroid (2,).
    polar_moment : float
        :math:`\iint |p - c|^2 \, dA` about the centroid (units^4); the moment of
        inertia of a uniform part is ``mass / area * polar_moment``.

    """

    area: float
    centroid: np.ndarray
    polar_moment: float

    def inertia(self, mass: float) -> float:
        """Return the moment of inertia of a uniform part of this mass about its centroid."""
        return mass * self.polar_moment / self.area

    def scaled(self, factor: float) -> 'MassProperties':
        """Return the properties with lengths multiplied by ``factor``."""
        return MassProperties(self.area * factor ** 2, self.centroid * factor,
                              self.polar_moment * factor ** 4)


def mass_properties(loops: Sequence, reference=(0.0, 0.0)) -> MassProperties:
    """
    Return the mass properties of the region bounded by closed loops of pieces.

    Parameters
    ----------
    loops : sequence
        Objects with a ``green()`` method (:class:`seating_planner.input.cad.contours.Loop`):
        the outer contour counter-clockwise, the holes clockwise.
    reference : array_like
        A point near the region; the integrals are taken about it (the pieces must
        already be shifted by it) to keep the second moments free of cancellation.

    """
    total = np.sum([loop.green() for loop in loops], axis=0)
    area, sx, sy, sxx, syy = (float(v) for v in total)
    local = np.array([sx / area, sy / area])
    polar = sxx + syy - area * float(local @ local)
    return MassProperties(area, local + np.asarray(reference, dtype=float), polar)
