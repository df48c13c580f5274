"""
Boundary pieces of the push-region search, the piece cache and the region tree.

A piece is ``(segment, tau0, tau1)``; the part-frame pieces of every subdivision level and
their wrench cones are cached per boundary and pusher friction (:func:`_piece_levels`).
"""

from dataclasses import dataclass, field
import functools
import threading
from typing import Optional, Tuple

import numpy as np
import numpy.typing as npt

from seating_planner.geometry import (
    bezier_derivative_ctrl, bezier_split, Boundary, gauss_arc_lengths)
from seating_planner.pushing.push_region.cones import STATUSES
from seating_planner.sets.wrench_bounds import piece_wrench_cones


@dataclass(frozen=True)
class RegionPiece:
    """
    A maximal run of one status on one segment.

    Attributes
    ----------
    segment : int
        Boundary segment.
    tau0, tau1 : float
        Parameter interval on that segment, ``0 <= tau0 < tau1 <= 1``.
    status : str
        ``'in'`` (every point passes the point test: every push direction of
        its friction cone can seat the part), ``'out'`` (no point passes it)
        or ``'partial'`` (undecided at the resolution).
    arc_length : float
        Arc length of the piece [m].

    """

    segment: int
    tau0: float
    tau1: float
    status: str
    arc_length: float


@dataclass(frozen=True)
class PushRegionResult:
    """
    The classified boundary.

    Attributes
    ----------
    pieces : tuple of RegionPiece
        Sorted by ``(segment, tau0)``; they cover every segment's [0, 1]
        exactly (the end of one piece is the start of the next) and adjacent
        pieces of one segment have different statuses.
    cone_tests : int
        Number of piece cones computed and classified (every piece visited
        counts once, including pieces whose cone was invalid).
    levels : int
        Number of subdivision levels visited (1: only whole segments).
    elapsed : float
        Wall time [s].
    in_length, out_length, partial_length : float
        Total arc length per status [m].
    budget_reached : bool
        The deadline stopped the subdivision while pieces were still undecided.
    warm_started : bool
        The result is the ``warm_start`` result's partition, re-certified at
        this pose and target (see :func:`compute_push_region`).
    tree : RegionTree or None
        Every piece the subdivision visited, for a later warm start (None when
        the subdivision was cut short by the deadline or ``max_pieces``).

    """

    pieces: Tuple[RegionPiece, ...]
    cone_tests: int
    levels: int
    elapsed: float
    in_length: float
    out_length: float
    partial_length: float
    budget_reached: bool = False
    warm_started: bool = False
    tree: Optional['RegionTree'] = field(default=None, repr=False, compare=False)

    def arrays(self) -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """
        Return the pieces as arrays.

        Returns
        -------
        segments : numpy.ndarray
            ``(m,)`` int.
        tau0, tau1 : numpy.ndarray
            ``(m,)``.
        status : numpy.ndarray
            ``(m,)`` int index into :data:`STATUSES`.

        """
        seg = np.array([p.segment for p in self.pieces], dtype=int)
        t0 = np.array([p.tau0 for p in self.pieces], dtype=float)
        t1 = np.array([p.tau1 for p in self.pieces], dtype=float)
        code = np.array([STATUSES.index(p.status) for p in self.pieces], dtype=int)
        return seg, t0, t1, code

    def status_at(self, segments: npt.ArrayLike, taus: npt.ArrayLike) -> np.ndarray:
        """
        Return the status code of the piece containing each ``(segment, tau)``.

        A parameter on the border of two pieces is given to the later one
        (the earlier one for ``tau = 1``).

        Returns
        -------
        numpy.ndarray
            ``(k,)`` int index into :data:`STATUSES`.

        """
        seg, t0, _, code = self.arrays()
        s = np.asarray(segments, dtype=int).ravel()
        t = np.asarray(taus, dtype=float).ravel()
        first = np.searchsorted(seg, np.arange(int(seg.max()) + 2))     # pieces of segment i
        out = np.empty(len(s), dtype=int)
        for i in np.unique(s):
            mask = s == i
            own = t0[first[i]:first[i + 1]]
            local = np.searchsorted(own, np.minimum(t[mask], np.nextafter(1.0, 0.0)),
                                    side='right') - 1
            out[mask] = code[first[i] + np.clip(local, 0, len(own) - 1)]
        return out


#: Levels of the piece cache hold at most this many pieces (all the pieces of the level).
MAX_CACHED_LEVEL_PIECES = 4096


class _PieceLevels:
    """
    The pieces of every subdivision level of one boundary, part frame, built on demand.

    Level ``L`` holds all ``n 2^L`` pieces (piece ``segment * 2^L + k`` spans
    :math:`[k 2^{-L}, (k + 1) 2^{-L}]` of its segment; its children in level
    ``L + 1`` are ``2 i`` and ``2 i + 1``): control points, the four-ray cone
    of :func:`seating_planner.sets.wrench_bounds.piece_wrench_cones` for the
    pusher friction, and the arc length.  None of this depends on the pose or
    the target, so a search from scratch only gathers the pieces it visits
    and classifies them.  Levels beyond :data:`MAX_CACHED_LEVEL_PIECES` are
    not kept: the search builds those pieces itself, with the same functions
    (elementwise per piece, so cached and uncached pieces are equal).
    """

    def __init__(self, boundary: Boundary, pusher_friction: float) -> None:
        self._friction = pusher_friction
        first = (np.asarray(boundary.bezier()),) + self.pieces(boundary.bezier())
        for arr in first[1:]:
            arr.setflags(write=False)
        self._levels = [first]
        self._flat = first + ((0, len(first[0])),)
        self._lock = threading.Lock()       # memoised: planners in several threads share it

    def pieces(self, ctrl: np.ndarray) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """
        Return the part-frame cone rays, validity and lengths of pieces.

        The rays are ``(k, 4, 3)``, the piece cone, without pusher friction;
        with friction ``(k, 8, 3)``: the piece cone, then the ``edge_rays`` of
        :class:`seating_planner.sets.wrench_bounds.PieceCones` (for the edge-family
        certificate of :func:`seating_planner.pushing.push_region.cones._classify`).
        """
        cones = piece_wrench_cones(ctrl, self._friction)
        rays = cones.rays
        if self._friction > 0:
            rays = np.concatenate([rays, cones.edge_rays], axis=1)
        # Arc length from the piece's own control points: the whole of its Bezier curve.
        return rays, cones.valid, gauss_arc_lengths(bezier_derivative_ctrl(ctrl))

    def level(self, level: int) -> Optional[tuple]:
        """Return ``(ctrl, rays, valid, length)`` of the pieces of ``level`` (None: too many)."""
        if level < len(self._levels):
            return self._levels[level]
        with self._lock:
            while len(self._levels) <= level:
                ctrl = self._levels[-1][0]
                if 2 * ctrl.shape[0] > MAX_CACHED_LEVEL_PIECES:
                    return None
                left, right = bezier_split(ctrl, 0.5)
                children = np.stack([left, right], axis=1).reshape((-1,) + ctrl.shape[1:])
                built = (children,) + self.pieces(children)
                for arr in built:
                    arr.setflags(write=False)
                flat = tuple(np.concatenate([old, new]) for old, new in zip(self._flat, built))
                for arr in flat:
                    arr.setflags(write=False)
                # The flat cache first: a reader that finds the level (without the
                # lock) finds its rows in the flat cache too.
                self._flat = flat + (self._flat[-1] + (len(flat[0]),),)
                self._levels.append(built)
            return self._levels[level]

    def flat(self) -> tuple:
        """
        Return ``(ctrl, rays, valid, length, offsets)`` of all the levels built so far.

        The levels one after the other: piece ``i`` of level ``L`` is row
        ``offsets[L] + i`` (rows never move when deeper levels are built).
        """
        return self._flat


@functools.lru_cache(maxsize=8)
def _memoised_piece_levels(boundary: Boundary, pusher_friction: float) -> _PieceLevels:
    return _PieceLevels(boundary, pusher_friction)


_PIECE_LEVELS_LOCK = threading.Lock()


def _piece_levels(boundary: Boundary, pusher_friction: float) -> _PieceLevels:
    """
    Return the (memoised) piece cache of a boundary and pusher friction.

    Under a lock: ``functools.lru_cache`` lets two threads that miss at once build
    and get two caches of one key, and a search holds the rows of the one it got.
    """
    with _PIECE_LEVELS_LOCK:
        return _memoised_piece_levels(boundary, pusher_friction)


_piece_levels.cache_clear = _memoised_piece_levels.cache_clear


@dataclass(frozen=True)
class RegionTree:
    """
    Every piece one subdivision visited, in the part frame (pose-independent).

    Attributes
    ----------
    key : tuple
        ``(boundary, pusher_friction, resolution, max_pieces)`` it was built for.
    ctrl : numpy.ndarray
        ``(k, d + 1, 2)`` Bezier control points of the visited pieces, part
        frame, relative to the centre of mass.
    rays, valid : numpy.ndarray
        ``(k, 4, 3)`` (``(k, 8, 3)`` with pusher friction: the edge rays follow,
        see :meth:`_PieceLevels.pieces`) and ``(k,)``: their wrench cones in the
        part frame (:func:`seating_planner.sets.wrench_bounds.piece_wrench_cones`).
    length : numpy.ndarray
        ``(k,)`` arc lengths [m].
    status : numpy.ndarray
        ``(k,)`` int: the final status code of each leaf (in / out / partial)
        and the undecided code for the pieces that were split.
    rows : numpy.ndarray, optional
        ``(m,)`` rows of the memoised piece cache (:meth:`_PieceLevels.flat`) of
        the first ``m`` pieces (those of the cached levels; the others were
        built beyond them): where a failed warm start's statuses seed the
        search from scratch.

    """

    key: tuple
    ctrl: np.ndarray
    rays: np.ndarray
    valid: np.ndarray
    length: np.ndarray
    status: np.ndarray
    rows: Optional[np.ndarray] = None


def _rotate_rays(rays: np.ndarray, cos: float, sin: float) -> np.ndarray:
    r"""
    Map part-frame wrenches ``(..., 3)`` to the fixture frame.

    A wrench :math:`(d, r \times d)` of the part frame is
    :math:`(R d, r \times d)` in the fixture frame (the moment does not
    change under a rotation), so a cone containing a piece's part-frame
    wrenches maps to one containing its fixture-frame wrenches.  Elementwise
    products (not a matrix product), so that a piece's rotated cone does not
    depend on the batch it is computed in: a warm start reproduces the cold
    subdivision bit for bit.
    """
    x, y = rays[..., 0], rays[..., 1]
    out = np.empty_like(rays)
    out[..., 0] = cos * x - sin * y
    out[..., 1] = sin * x + cos * y
    out[..., 2] = rays[..., 2]
    return out
