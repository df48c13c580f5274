"""
The push-region search (paper §5): classify pieces level by level, split the undecided.

:func:`compute_push_region` starts from scratch or re-certifies a previous subdivision
(warm start); its steps are the functions after it. See doc/theory.md (push_region).
"""

from dataclasses import dataclass, field
import functools
import math
import time
from typing import Optional, Tuple

import numpy as np
import numpy.typing as npt

from seating_planner.checks import as_friction
from seating_planner.errors import InvalidInputError
from seating_planner.geometry import bezier_split, Boundary, pose_matrix
from seating_planner.pushing.push_region.cones import (
    _classify, _IN, _OUT, _PARTIAL, _UNDECIDED, STATUSES, target_cone, TargetCone)
from seating_planner.pushing.push_region.pieces import (
    _piece_levels, _rotate_rays, PushRegionResult, RegionPiece, RegionTree)
from seating_planner.sets.polyhedra import ImpulseSet


#: Deepest subdivision level (the parameter width is then 2^-60).
MAX_LEVEL = 60


#: A search classifies the pieces of a cached level together with their descendants in
#: the next levels, at most this many pieces in one batch (:func:`_classify_ahead`).
LOOKAHEAD_PIECES = 128


def _check_inputs(boundary: Boundary, target: ImpulseSet, pusher_friction: float) -> None:
    if not isinstance(boundary, Boundary):
        raise InvalidInputError('expected a Boundary', field='part.boundary')
    if not isinstance(target, ImpulseSet):
        raise InvalidInputError('expected an ImpulseSet', field='target')
    as_friction(pusher_friction, 'pusher.friction')


def _final_status(rays: np.ndarray, valid: np.ndarray, length: np.ndarray,
                  target: ImpulseSet, cone: TargetCone, res: float) -> np.ndarray:
    """Classify pieces (fixture-frame cone ``rays``): in / out / partial (short) / undecided."""
    status = _classify(rays, valid, target, cone)
    status[(status == _UNDECIDED) & (length < res)] = _PARTIAL
    return status


def compute_push_region(boundary: Boundary, pose: npt.ArrayLike, target: ImpulseSet,
                        pusher_friction: float, resolution: float,
                        max_pieces: int = 1_000_000,
                        deadline: Optional[float] = None,
                        warm_start: Optional[PushRegionResult] = None,
                        cone: Optional[TargetCone] = None) -> PushRegionResult:
    r"""
    Classify the boundary into pushing-region pieces by recursive subdivision (§5).

    Every level is classified in one batch (see the module docstring); the
    undecided pieces of one level are split at their parameter midpoint by de
    Casteljau's algorithm (:func:`seating_planner.geometry.bezier_split` applied
    to the piece's own control points, which keeps their original
    ``(segment, tau0, tau1)``).  Arc lengths are 16-point Gauss-Legendre
    quadratures on each piece (:func:`seating_planner.geometry.gauss_arc_lengths`, exact
    for straight segments).  Pieces are
    split and their cones built in the part frame; the cones are then rotated
    to the fixture frame (:func:`_rotate_rays`).  The part-frame pieces do
    not depend on the pose or the target: they are kept per boundary and
    pusher friction for the levels of up to :data:`MAX_CACHED_LEVEL_PIECES`
    pieces (:class:`_PieceLevels`), and a search only gathers and classifies.

    Warm start: the subdivision is a function of the status of each visited
    piece alone (a piece is visited exactly when all its ancestors were
    undecided).  So when ``warm_start`` holds the tree of an earlier call with
    the same boundary, friction, resolution and ``max_pieces``, all its
    visited pieces are classified again at this pose and target in *one*
    batch; if every split piece is still undecided and every leaf has its
    old status, the subdivision from scratch would visit the same pieces and
    return the same partition, which is returned (``warm_started`` set)
    without the level-by-level loop.  Otherwise the subdivision runs from
    scratch.  The result is the same either way; only the time differs.

    Parameters
    ----------
    boundary : Boundary
        Part boundary (part frame, origin at the centre of mass).
    pose : array_like
        ``(3,)`` current pose ``(x, y, theta)`` of the part in the fixture frame.
    target : ImpulseSet
        The impulses that count as success (the seating set, or the stable
        seating set), 3-D ``(fx, fy, moment about the COM)``.
    pusher_friction : float
        Coulomb friction between pusher and part (>= 0); the push direction is
        anywhere within :math:`\arctan\mu` of the inward normal.
    resolution : float
        Undecided pieces shorter than this arc length [m] are not split further.
    max_pieces : int
        Bound on the number of pieces of one level: when splitting would exceed
        it, the undecided pieces are reported partial.
    deadline : float, optional
        A :func:`time.perf_counter` time: when the next level (at most twice
        the pieces of the last one) is predicted to end after it, the
        undecided pieces are reported partial and ``budget_reached`` is set.
    warm_start : PushRegionResult, optional
        An earlier result (typically of the previous pose) to re-certify first.
    cone : TargetCone, optional
        ``target_cone(target)``, when the caller has it already.

    Returns
    -------
    PushRegionResult

    Raises
    ------
    InvalidInputError
        Bad resolution, friction, target dimension, pose.

    """
    start = time.perf_counter()
    _check_inputs(boundary, target, pusher_friction)
    res = _checked_resolution(resolution, max_pieces)
    rot, _ = pose_matrix(pose)
    cos, sin = float(rot[0, 0]), float(rot[1, 0])
    if cone is None:
        cone = target_cone(target)
    key = (boundary, float(pusher_friction), res, int(max_pieces))
    again, seed = _recertified(warm_start, key, cos, sin, target, cone, res, start)
    if again is not None:
        return again
    # One piece cache for the whole search: the rows it records are rows of this cache.
    levels = _piece_levels(boundary, float(pusher_friction))
    search = _subdivide(levels, boundary.n_segments, cos, sin, target, cone, res,
                        int(max_pieces), deadline, seed)
    pieces, totals = _merged_pieces(levels, search)
    tree = None if search.cut_short else _region_tree(key, levels, search)
    return PushRegionResult(pieces=pieces, cone_tests=search.tests, levels=search.levels,
                            elapsed=time.perf_counter() - start, in_length=totals[0],
                            out_length=totals[1], partial_length=totals[2],
                            budget_reached=search.budget_reached, tree=tree)


def _checked_resolution(resolution, max_pieces) -> float:
    """Return the resolution as a float; refuse a bad resolution or ``max_pieces``."""
    try:
        res = float(resolution)
    except (TypeError, ValueError):
        raise InvalidInputError('must be a number', field='push_region.resolution') from None
    if not math.isfinite(res) or res <= 0:
        raise InvalidInputError(f'must be finite and > 0, got {res}',
                                field='push_region.resolution')
    if int(max_pieces) < 1:
        raise InvalidInputError('must be >= 1', field='max_pieces')
    return res


def _recertified(warm_start: Optional[PushRegionResult], key: tuple, cos: float, sin: float,
                 target: ImpulseSet, cone: TargetCone, res: float,
                 start: float) -> Tuple[Optional[PushRegionResult], Optional[tuple]]:
    """
    Return ``(warm_start re-certified at this pose, None)``, or ``(None, seed)``: search again.

    The seed, ``(rows, statuses)`` of the tree's pieces of the cached levels at this
    pose (or None), spares the search from scratch classifying them a second time: a
    piece's status does not depend on the batch it is classified in.
    """
    tree = None if warm_start is None else warm_start.tree
    if tree is None or tree.key != key:
        return None, None
    status = _final_status(_rotate_rays(tree.rays, cos, sin), tree.valid, tree.length,
                           target, cone, res)
    if not (status == tree.status).all():            # the same shape: one per tree piece
        rows = tree.rows
        return None, None if rows is None else (rows, status[:len(rows)])
    return PushRegionResult(
        pieces=warm_start.pieces, cone_tests=warm_start.cone_tests,
        levels=warm_start.levels, elapsed=time.perf_counter() - start,
        in_length=warm_start.in_length, out_length=warm_start.out_length,
        partial_length=warm_start.partial_length, warm_started=True, tree=tree), None


@dataclass
class _Search:
    """What :func:`_subdivide` found: leaves and visited pieces per level, and counters."""

    # Cached levels: (level, index in the level, row of the flat piece cache
    # ``_PieceLevels.flat``, status) of the visited pieces, per level.
    visited: list = field(default_factory=list)
    # Beyond the cached levels: (seg, tau0, tau1, status, length) of the leaves and
    # (ctrl, rays, valid, length, status) of the visited pieces, per level.
    deep_leaves: list = field(default_factory=list)
    deep_visited: list = field(default_factory=list)
    known: Optional[np.ndarray] = None   # statuses of the flat cache's rows classified so far
    tests: int = 0
    levels: int = 0
    budget_reached: bool = False
    cut_short: bool = False

    def record(self, rows: np.ndarray, status: np.ndarray, size: int) -> None:
        """Store the statuses of rows of the flat piece cache (``size`` rows in all)."""
        if len(rows):                   # a warm start's rows may be of levels not built yet
            size = max(size, int(rows.max()) + 1)
        if self.known is None or len(self.known) < size:
            known = np.full(size, -1)
            if self.known is not None:
                known[:len(self.known)] = self.known
            self.known = known
        self.known[rows] = status

    def statuses(self, rows: np.ndarray) -> Optional[np.ndarray]:
        """Return the statuses of these rows of the flat piece cache (None: one has none)."""
        known = self.known
        if known is None or rows.max() >= len(known):
            return None
        status = known[rows]
        return None if (status < 0).any() else status


def _subdivide(levels, n: int, cos: float, sin: float,
               target: ImpulseSet, cone: TargetCone, res: float, max_pieces: int,
               deadline: Optional[float], seed: Optional[tuple] = None) -> _Search:
    """
    Classify level by level from the ``n`` whole segments, splitting the undecided pieces.

    ``levels``: the piece cache (:func:`_piece_levels`) of the boundary and pusher friction.

    ``seed``: ``(rows, statuses)`` of pieces of the piece cache already classified at
    this pose and target (:func:`_recertified`); a level all of whose pieces are
    among them is not classified again.
    """
    index = np.arange(n)                     # of each piece in its level (segment * 2^level + k)
    body = None                              # beyond the cached levels: the pieces themselves
    seg = t0 = t1 = None                     # and their segments and parameter intervals
    found = _Search()
    if seed is not None:
        found.record(*seed, len(levels.flat()[2]))
    covered = -1                             # deepest level classified ahead
    level = 0
    level_start = time.perf_counter()
    while True:
        if body is None:
            rows = levels.flat()[-1][level] + index
            status = found.known[rows] if level <= covered else found.statuses(rows)
            if status is None:
                covered = _classify_ahead(levels, level, index, cos, sin, target, cone, res,
                                          found)
                status = found.known[rows]
        else:
            rays, valid, length = levels.pieces(body)
            status = _final_status(_rotate_rays(rays, cos, sin), valid, length, target, cone,
                                   res)
        found.tests += status.size
        split = status == _UNDECIDED
        n_split = int(np.count_nonzero(split))
        level += 1
        now = time.perf_counter()
        out_of_time = deadline is not None and n_split > 0 and \
            now + 2.0 * (now - level_start) > deadline
        level_start = now
        if level >= MAX_LEVEL or out_of_time or 2 * n_split > max_pieces:
            found.budget_reached = bool(out_of_time)
            found.cut_short = n_split > 0
            status[split] = _PARTIAL
            split[:] = False
            n_split = 0
        if body is None:                     # the leaves are the visited pieces not split
            found.visited.append((level - 1, index, rows, status))
        else:
            done = ~split
            found.deep_visited.append((body, rays, valid, length, status))
            found.deep_leaves.append((seg[done], t0[done], t1[done], status[done],
                                      length[done]))
        if not n_split:
            break
        if body is None and levels.level(level) is None:   # the first level beyond the cache
            parent = index[split]
            body = levels.flat()[0][rows[split]]
            seg = parent >> (level - 1)
            t0 = np.ldexp((parent - (seg << (level - 1))).astype(float), 1 - level)
            t1 = t0 + 2.0 ** (1 - level)
            split = np.ones(len(parent), dtype=bool)
        if body is None:
            left = 2 * index[split]
            index = np.concatenate([left, left + 1])
        else:                                # split here (all deeper levels are uncached too)
            left, right = bezier_split(body[split], 0.5)
            body = np.concatenate([left, right])
            s, a, b = seg[split], t0[split], t1[split]
            mid = 0.5 * (a + b)
            seg = np.concatenate([s, s])
            t0 = np.concatenate([a, mid])
            t1 = np.concatenate([mid, b])
    found.levels = level
    return found


def _classify_ahead(levels, level: int, index: np.ndarray, cos: float, sin: float,
                    target: ImpulseSet, cone: TargetCone, res: float, found: _Search) -> int:
    """
    Classify the pieces ``index`` of a cached level and their descendants in one batch.

    The descendants down to the deepest cached level ``level + k`` with at most
    :data:`LOOKAHEAD_PIECES` pieces in all are classified with them (one call
    instead of ``k + 1``: a level of a few pieces costs mostly numpy call
    overhead).  The search visits only the children of undecided pieces at
    least ``res`` long (:func:`_final_status` makes the shorter ones partial),
    all of them among these: so ``k`` stops at the first level whose
    descendants are all shorter than ``res``.  A piece's status does not
    depend on the batch it is classified in, so the search and its result are
    the same.  The statuses go to ``found.known`` (rows of the flat piece
    cache, -1 where not classified); returns ``level + k``.
    """
    depth = 0
    while ((depth + 1) < MAX_LEVEL - level
           and len(index) * (2 ** (depth + 2) - 1) <= LOOKAHEAD_PIECES
           and levels.level(level + depth + 1) is not None):
        depth += 1
    _, rays, valid, length, offsets = levels.flat()
    scale, shift = _descendants(offsets, level, depth)
    rows = index[:, None] * scale + shift                       # (pieces, descendants)
    if depth:
        depth = _deepest_split(length[rows] >= res, depth)
        rows = rows[:, :2 ** (depth + 1) - 1]
    rows = rows.ravel()
    found.record(rows, _final_status(_rotate_rays(rays[rows], cos, sin), valid[rows],
                                     length[rows], target, cone, res), len(valid))
    return level + depth


def _deepest_split(long: np.ndarray, depth: int) -> int:
    """
    Return the deepest level (relative) of :func:`_descendants` that the search can reach.

    ``long``: ``(pieces, 2^(depth + 1) - 1)``, whether each descendant is at least the
    resolution long.  Level ``d + 1`` is reached only through a long piece of level ``d``.
    """
    starts = 2 ** np.arange(depth + 1) - 1                     # first column of each level
    reached = np.logical_or.reduceat(long.any(axis=0), starts)
    return int(np.argmin(reached)) if not reached.all() else depth


@functools.lru_cache(maxsize=256)
def _descendants(offsets: tuple, level: int, depth: int) -> Tuple[np.ndarray, np.ndarray]:
    """
    Return ``(scale, shift)`` locating the descendants of pieces in the flat piece cache.

    Piece i of ``level`` and its descendants down to ``depth`` levels deeper are the
    rows ``i * scale + shift`` (the piece, then its descendants level by level).
    """
    d = np.concatenate([np.full(2 ** k, k) for k in range(depth + 1)])
    j = np.concatenate([np.arange(2 ** k) for k in range(depth + 1)])
    shift = np.asarray(offsets)[level + d] + j
    for arr in (d, shift):
        arr.setflags(write=False)
    return (2 ** d)[None, :], shift[None, :]


def _merged_pieces(levels, found: _Search) -> Tuple[Tuple[RegionPiece, ...], list]:
    """Return the leaves as region pieces, neighbours of one status merged, and the totals."""
    index, rows, l_st = (np.concatenate([v[i] for v in found.visited]) for i in (1, 2, 3))
    level = np.repeat([v[0] for v in found.visited], [len(v[1]) for v in found.visited])
    leaf = l_st != _UNDECIDED
    index, rows, l_st, level = index[leaf], rows[leaf], l_st[leaf], level[leaf]
    # Piece k of a level L spans [k 2^-L, (k + 1) 2^-L] of its segment (exact in binary).
    l_seg = index >> level
    k = (index - (l_seg << level)).astype(float)
    l_t0, l_t1 = np.ldexp(k, -level), np.ldexp(k + 1.0, -level)
    l_len = levels.flat()[3][rows]
    if found.deep_leaves:
        deep = [np.concatenate(x) for x in zip(*found.deep_leaves)]
        l_seg, l_t0, l_t1, l_st, l_len = (np.concatenate([a, b]) for a, b in
                                          zip((l_seg, l_t0, l_t1, l_st, l_len), deep))
    order = np.lexsort((l_t0, l_seg))
    l_seg, l_t0, l_t1, l_st, l_len = (x[order] for x in (l_seg, l_t0, l_t1, l_st, l_len))
    first = np.ones(len(l_seg), dtype=bool)
    first[1:] = (l_seg[1:] != l_seg[:-1]) | (l_st[1:] != l_st[:-1])
    begin = np.flatnonzero(first)
    end = np.concatenate([begin[1:], [len(l_seg)]]) - 1
    m_seg, m_t0, m_t1, m_st = l_seg[begin], l_t0[begin], l_t1[end], l_st[begin]
    m_len = np.add.reduceat(l_len, begin)
    pieces = tuple(RegionPiece(s, a, b, STATUSES[c], ell) for s, a, b, c, ell in
                   zip(m_seg.tolist(), m_t0.tolist(), m_t1.tolist(), m_st.tolist(),
                       m_len.tolist()))
    totals = [float(np.sum(m_len[m_st == code])) for code in (_IN, _OUT, _PARTIAL)]
    return pieces, totals


def _region_tree(key: tuple, levels, found: _Search) -> RegionTree:
    """Return the visited pieces of every level as a read-only tree for a later warm start."""
    rows, codes = (np.concatenate([v[i] for v in found.visited]) for i in (2, 3))
    flat = levels.flat()
    ctrl, rays, valid, lengths = (x[rows] for x in flat[:4])
    if found.deep_visited:
        deep = [np.concatenate(x) for x in zip(*found.deep_visited)]
        ctrl, rays, valid, lengths, codes = (np.concatenate([a, b]) for a, b in
                                             zip((ctrl, rays, valid, lengths, codes), deep))
    for arr in (ctrl, rays, valid, lengths, codes, rows):
        arr.setflags(write=False)
    return RegionTree(key=key, ctrl=ctrl, rays=rays, valid=valid, length=lengths, status=codes,
                      rows=rows)
