"""
Arc-length positions along a boundary and their inverse (:class:`ArcLengthTable`).

A per-boundary table of the one quadrature, :func:`seating_planner.geometry.gauss_arc_lengths`,
used to place and measure push points by arc length.
"""

from dataclasses import dataclass
import functools
from typing import Optional, Tuple

import numpy as np
import numpy.typing as npt

from seating_planner.geometry import (
    bezier_derivative_ctrl, bezier_eval, Boundary, gauss_arc_lengths)
from seating_planner.geometry.bezier import _gauss_rule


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

    @functools.cached_property
    def hodograph(self) -> np.ndarray:
        """Return the hodograph control vectors of every segment, ``(n, d, 2)`` (read-only)."""
        hodo = bezier_derivative_ctrl(self.boundary.bezier())
        hodo.setflags(write=False)
        return hodo

    def within(self, segments: npt.ArrayLike, taus: npt.ArrayLike) -> np.ndarray:
        """Return the arc length from the start of each segment to ``tau``, ``(k,)``."""
        seg = np.asarray(segments, dtype=int).ravel()
        return self._measure(seg, np.asarray(taus, dtype=float).ravel())[0]

    def _measure(self, seg: np.ndarray, tau: np.ndarray, tangent: bool = False
                 ) -> Tuple[np.ndarray, Optional[np.ndarray], Optional[np.ndarray]]:
        r"""
        Return :meth:`within` of ``tau``, and optionally the tangent there.

        The table entry below :math:`\tau` (clipped to [0, 1]) plus the quadrature
        of :func:`~seating_planner.geometry.gauss_arc_lengths` from it, the
        hodograph evaluated at its nodes in one basis evaluation; with ``tangent``
        the same evaluation also takes :math:`s_i'(\tau)` (``tau`` unclipped), as
        :meth:`Boundary.tangent <seating_planner.geometry.Boundary.tangent>`, and
        its norm.

        Parameters
        ----------
        seg : numpy.ndarray
            ``(k,)`` int segments.
        tau : numpy.ndarray
            ``(k,)`` or ``(m, k)`` float parameters (each row measured on ``seg``).
        tangent : bool
            Also return the tangents and their norms (``(k,)`` ``tau`` only).

        Returns
        -------
        length : numpy.ndarray
            The shape of ``tau``.
        tangents : numpy.ndarray or None
            ``(k, 2)``.
        speed : numpy.ndarray or None
            ``(k,)`` their norms.

        """
        nodes, weights = _table_rule()
        clipped = np.clip(tau, 0.0, 1.0)
        q = len(self.grid) - 1
        j = np.minimum((clipped * q).astype(int), q - 1)
        lo = self.grid[j]
        width = clipped - lo
        at = lo[..., None] + width[..., None] * nodes          # as gauss_arc_lengths
        if tangent:
            at = np.concatenate([at, tau[:, None]], axis=1)
        velocity = bezier_eval(self.hodograph[seg][:, None], at)
        square = velocity * velocity
        speed = np.sqrt(square[..., 0] + square[..., 1])          # as numpy.linalg.norm
        length = self.cumulative[seg, j] + width * (speed[..., :len(nodes)] @ weights)
        if tangent:
            return length, velocity[:, -1], speed[:, -1]
        return length, None, None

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
        return self.place(seg, t0, t1, ell)[0]

    def place(self, seg: np.ndarray, t0: np.ndarray, t1: np.ndarray, ell: np.ndarray
              ) -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        r"""
        Return :meth:`locate` and what its last step measures.

        Parameters
        ----------
        seg : numpy.ndarray
            ``(k,)`` int segments.
        t0, t1, ell : numpy.ndarray
            ``(k,)`` float piece parameters and arc lengths from the piece starts.

        Returns
        -------
        tau : numpy.ndarray
            ``(k,)`` :meth:`locate`.
        base, length : numpy.ndarray
            ``(k,)`` :meth:`within` of ``t0`` and of ``tau``.
        tangent : numpy.ndarray
            ``(k, 2)`` :math:`s_i'(\tau)` (:meth:`Boundary.tangent
            <seating_planner.geometry.Boundary.tangent>`).
        speed : numpy.ndarray
            ``(k,)`` its norm.

        """
        ends = self._measure(seg, np.stack([t0, t1]))[0]         # both ends in one evaluation
        base = ends[0]
        total = ends[1] - base
        with np.errstate(divide='ignore', invalid='ignore'):
            frac = np.where(total > 0, ell / total, 0.0)
        tau = t0 + np.clip(frac, 0.0, 1.0) * (t1 - t0)
        length, tangent, speed = self._measure(seg, tau, tangent=True)
        if self.boundary.degree != 1:
            for _ in range(4):
                err = length - base - ell
                step = np.where(speed > 0, err / np.where(speed > 0, speed, 1.0), 0.0)
                tau = np.clip(tau - step, t0, t1)
                length, tangent, speed = self._measure(seg, tau, tangent=True)
        return tau, base, length, tangent, speed


@functools.lru_cache(maxsize=None)
def _table_rule() -> Tuple[np.ndarray, np.ndarray]:
    """Return the one-panel Gauss-Legendre nodes and weights of the table (read-only)."""
    return _gauss_rule(_TABLE_ORDER, 1)
