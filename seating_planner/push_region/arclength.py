"""
Arc-length positions along a boundary and their inverse (:class:`ArcLengthTable`).

A per-boundary table of the one quadrature, :func:`seating_planner.geometry.gauss_arc_lengths`,
used to place and measure push points by arc length.
"""

from dataclasses import dataclass
import functools

import numpy as np
import numpy.typing as npt

from seating_planner.geometry import (
    bezier_derivative_ctrl, bezier_eval, Boundary, gauss_arc_lengths)


#: Gauss-Legendre points of the arc-length table's quadrature (per table interval).
_TABLE_ORDER = 8


#: Sub-intervals per curved segment of the arc-length table.
_TABLE_INTERVALS = 32


@dataclass(frozen=True)
class ArcLengthTable:
    r"""
    Arc-length positions along a boundary, :math:`s(i, \tau)`, and their inverse.

    The boundary is walked segment by segment from segment 0, :math:`\tau = 0`.
    Curved segments are cut into 32 equal parameter intervals whose lengths are
    tabulated by 8-point Gauss–Legendre quadrature
    (:func:`seating_planner.geometry.gauss_arc_lengths`); a position is the table
    entry below it plus one more quadrature on the rest (about 1e-12 relative
    for a smooth cubic).  Straight segments are exact.

    Attributes
    ----------
    boundary : Boundary
    grid : numpy.ndarray
        ``(q + 1,)`` parameter grid of each segment (``q = 1`` for a polygon).
    cumulative : numpy.ndarray
        ``(n, q + 1)`` arc length from the segment start to each grid point.
    starts : numpy.ndarray
        ``(n + 1,)`` arc length at the start of each segment; the last entry is
        the perimeter.

    """

    boundary: Boundary
    grid: np.ndarray
    cumulative: np.ndarray
    starts: np.ndarray

    @classmethod
    def build(cls, boundary: Boundary) -> 'ArcLengthTable':
        """Tabulate the arc length of ``boundary``."""
        q = 1 if boundary.degree == 1 else _TABLE_INTERVALS
        n = boundary.n_segments
        grid = np.linspace(0.0, 1.0, q + 1)
        hodo = bezier_derivative_ctrl(boundary.bezier())
        seg = np.repeat(np.arange(n), q)
        t0 = np.tile(grid[:-1], n)
        t1 = np.tile(grid[1:], n)
        lengths = gauss_arc_lengths(hodo[seg], t0, t1, order=_TABLE_ORDER).reshape(n, q)
        cumulative = np.concatenate([np.zeros((n, 1)), np.cumsum(lengths, axis=1)], axis=1)
        starts = np.concatenate([[0.0], np.cumsum(cumulative[:, -1])])
        return cls(boundary=boundary, grid=grid, cumulative=cumulative, starts=starts)

    @staticmethod
    @functools.lru_cache(maxsize=16)
    def cached(boundary: Boundary) -> 'ArcLengthTable':
        """Return the table of ``boundary``, memoised on its value (tables are immutable)."""
        return ArcLengthTable.build(boundary)

    @property
    def perimeter(self) -> float:
        """Return the total arc length [m]."""
        return float(self.starts[-1])

    def within(self, segments: npt.ArrayLike, taus: npt.ArrayLike) -> np.ndarray:
        """Return the arc length from the start of each segment to ``tau``, ``(k,)``."""
        seg = np.asarray(segments, dtype=int).ravel()
        tau = np.clip(np.asarray(taus, dtype=float).ravel(), 0.0, 1.0)
        q = len(self.grid) - 1
        j = np.minimum((tau * q).astype(int), q - 1)
        hodo = bezier_derivative_ctrl(self.boundary.bezier()[seg])
        return self.cumulative[seg, j] + gauss_arc_lengths(hodo, self.grid[j], tau,
                                                           order=_TABLE_ORDER)

    def position(self, segments: npt.ArrayLike, taus: npt.ArrayLike) -> np.ndarray:
        r"""Return the arc-length position :math:`s(i, \tau)` along the boundary, ``(k,)``."""
        seg = np.asarray(segments, dtype=int).ravel()
        return self.starts[seg] + self.within(seg, taus)

    def locate(self, segments: npt.ArrayLike, tau0: npt.ArrayLike, tau1: npt.ArrayLike,
               lengths: npt.ArrayLike) -> np.ndarray:
        r"""
        Return the parameter at a given arc length from the start of a piece.

        Solves :math:`s(i, \tau) - s(i, \tau_0) = \ell` on
        :math:`[\tau_0, \tau_1]` by safeguarded Newton steps (the speed
        :math:`|s_i'(\tau)|` as derivative, the result clipped to the piece).

        Parameters
        ----------
        segments : array_like
            ``(k,)`` segments.
        tau0, tau1 : array_like
            ``(k,)`` piece parameters.
        lengths : array_like
            ``(k,)`` arc lengths from the piece start, within the piece.

        Returns
        -------
        numpy.ndarray
            ``(k,)`` parameters.

        """
        seg = np.asarray(segments, dtype=int).ravel()
        t0 = np.asarray(tau0, dtype=float).ravel()
        t1 = np.asarray(tau1, dtype=float).ravel()
        ell = np.asarray(lengths, dtype=float).ravel()
        base = self.within(seg, t0)
        total = self.within(seg, t1) - base
        with np.errstate(divide='ignore', invalid='ignore'):
            frac = np.where(total > 0, ell / total, 0.0)
        tau = t0 + np.clip(frac, 0.0, 1.0) * (t1 - t0)
        if self.boundary.degree == 1:
            return tau
        hodo = bezier_derivative_ctrl(self.boundary.bezier()[seg])
        for _ in range(4):
            err = self.within(seg, tau) - base - ell
            speed = np.linalg.norm(bezier_eval(hodo, tau), axis=-1)
            step = np.where(speed > 0, err / np.where(speed > 0, speed, 1.0), 0.0)
            tau = np.clip(tau - step, t0, t1)
        return tau
